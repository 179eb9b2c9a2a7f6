"""Exact resume: full FMU state saved mid-mission, restored in a fresh process, bit-identical.

The checkpoint (orchestrator/checkpoint.py) holds every instance's serialized
fmi2FMUstate (pythonfmu: SlaveBase pickles the slave's __dict__ minus
pythonfmu's plumbing), the rows so far and the step counter. A fresh Python
process (no module, no FMU instance, no RNG shared with the first) loads it,
instantiates fresh FMUs, restores and continues; its result must equal the
uninterrupted run's bit for bit, and the CSV written by ``seasquirt run
--resume`` must be byte-identical to the uninterrupted run's CSV.
"""

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from seasquirt.checkpoint import load_checkpoint
from seasquirt.master import Master
from seasquirt.results import read_csv
from seasquirt.run import run_scenario
from seasquirt.scenario import Component, load_scenario
from tests.support import copy_built_fmus

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
SEASQUIRT = [sys.executable, "-c", "import sys; from seasquirt.cli import main; sys.exit(main())"]

RESUME_CHILD = """
import sys, pickle
from pathlib import Path
from dataclasses import replace
from seasquirt.scenario import load_scenario, Component
from seasquirt.run import run_scenario
name, stop, controller, checkpoint, out, fmu_dir, mode, h = sys.argv[1:9]
scenario = load_scenario(name).with_experiment(stop_time=float(stop), mode=mode,
                                               communication_step=float(h))
if controller != "-":
    components = dict(scenario.components)
    for key in ("controller_depth", "controller_heading"):
        c = components[key]
        components[key] = Component(c.name, controller, c.parameters)
    scenario = replace(scenario, components=components)
output = run_scenario(scenario, plot=False, resume_from=Path(checkpoint), fmu_dir=Path(fmu_dir))
assert output.error is None, output.error
Path(out).write_bytes(pickle.dumps((output.result.time, output.result.data,
                                    output.summary["resumed_at_step"])))
"""


@pytest.fixture(scope="module")
def fmu_dir(built_fmus, tmp_path_factory):
    """A private copy of the built FMUs: other sessions may rebuild build/fmus mid-test,
    and a checkpoint rightly refuses to resume into a different build."""
    return copy_built_fmus(built_fmus, tmp_path_factory.mktemp("fmus"))


def _scenario(name, stop, controller=None, mode="gauss-seidel", h=0.2):
    scenario = load_scenario(name).with_experiment(stop_time=stop, mode=mode,
                                                   communication_step=h)
    if controller:
        components = dict(scenario.components)
        for key in ("controller_depth", "controller_heading"):
            c = components[key]
            components[key] = Component(c.name, controller, c.parameters)
        scenario = replace(scenario, components=components)
    return scenario


def _resume_in_fresh_process(tmp_path, name, stop, controller, checkpoint, fmu_dir, mode, h):
    import pickle
    out = tmp_path / "resumed.pickle"
    subprocess.run([sys.executable, "-c", RESUME_CHILD, name, str(stop), controller or "-",
                    str(checkpoint), str(out), str(fmu_dir), mode, str(h)], check=True,
                   cwd=tmp_path,
                   capture_output=True, text=True)
    return pickle.loads(out.read_bytes())


@pytest.mark.parametrize("name, stop, every, controller, mode, h", [
    ("autonomous", 60.0, 150, None, "gauss-seidel", 0.2),  # mid-mission, PP on both channels
    ("fault-compass-noise", 90.0, 350, None, "gauss-seidel", 0.2),  # mid-burst: injector RNG
    ("autonomous", 40.0, 101, "LQGController", "gauss-seidel", 0.2),
    ("autonomous", 40.0, 101, "SlidingModeController", "gauss-seidel", 0.2),
    ("autonomous", 40.0, 101, "RobustController", "gauss-seidel", 0.2),
    ("autonomous", 40.0, 101, None, "jacobi", 0.2),        # snapshot data flow
    ("autonomous", 30.0, 151, None, "gauss-seidel", 0.1),  # h = T/2, cut between samples
])
def test_resume_in_a_fresh_process_is_bit_identical(fmu_dir, tmp_path, name, stop, every,
                                                    controller, mode, h):
    scenario = _scenario(name, stop, controller, mode, h)
    reference = run_scenario(scenario, plot=False, fmu_dir=fmu_dir)  # Master.run
    checkpoint = tmp_path / "run.checkpoint"
    checkpointed = run_scenario(scenario, plot=False, checkpoint_every=every,
                                checkpoint_path=checkpoint, fmu_dir=fmu_dir)
    assert reference.error is None and checkpointed.error is None
    # The checkpointing loop is Master.run's: same bits.
    np.testing.assert_array_equal(checkpointed.result.data, reference.result.data)
    saved = load_checkpoint(checkpoint)
    steps = scenario.experiment.steps
    assert saved.step == (steps - 1) // every * every  # the last one before the end
    assert set(saved.states) == set(scenario.components)
    assert all(isinstance(s, bytes) and len(s) > 100 for s in saved.states.values())
    time_, data, resumed_at = _resume_in_fresh_process(tmp_path, name, stop, controller,
                                                       checkpoint, fmu_dir, mode, h)
    assert resumed_at == saved.step
    np.testing.assert_array_equal(time_, reference.result.time)
    # Bit-identical, NaN-free: compare the raw bytes, not the values.
    assert np.isfinite(reference.result.data).all()
    assert data.tobytes() == reference.result.data.tobytes()


def test_every_fmu_state_round_trips_into_a_fresh_instance(fmu_dir):
    """getFMUstate -> serialize -> deserialize -> setFMUstate on each FMU in the system."""
    scenario = _scenario("fault-compass-noise", 40.0)
    half = 100
    with Master(scenario, fmu_dir=fmu_dir) as first:
        first.initialize()
        from seasquirt.checkpoint import run_steps
        from seasquirt.results import Recorder
        recorder = Recorder(first)
        # Steps 0..99, then the state; the reference continues to the end.
        experiment = replace(first.experiment, stop_time=half * 0.2)
        first.experiment = experiment
        run_steps(first, recorder, 0)
        states = first.get_state()
        values = {t: v.copy() for t, v in first.values.items()}
    for name, data in states.items():
        assert data, f"{name}: empty fmi2FMUstate"
    with Master(scenario, fmu_dir=fmu_dir) as second:
        second.initialize()
        second.set_state(states)
        for type_, array in values.items():
            assert second.values[type_].tobytes() == array.tobytes(), \
                f"{type_} outputs differ after restoring the state"


def _cli(args, cwd, fmu_dir):
    return subprocess.run(SEASQUIRT + ["--fmu-dir", str(fmu_dir)] + args, cwd=cwd,
                          capture_output=True, text=True)


def test_cli_checkpoint_and_resume_write_the_same_csv(fmu_dir, tmp_path):
    common = ["run", "autonomous", "--stop-time", "40", "--no-plot", "--quiet"]
    plain = _cli(common + ["--out", "plain"], tmp_path, fmu_dir)
    assert plain.returncode == 0, plain.stderr
    ckpt = _cli(common + ["--out", "ckpt", "--checkpoint-every", "75"], tmp_path, fmu_dir)
    assert ckpt.returncode == 0, ckpt.stderr
    checkpoint = tmp_path / "ckpt" / "autonomous.checkpoint"
    assert load_checkpoint(checkpoint).step == 150
    resumed = _cli(common + ["--out", "resumed", "--resume", str(checkpoint)], tmp_path,
                   fmu_dir)
    assert resumed.returncode == 0, resumed.stderr
    reference = (tmp_path / "plain" / "autonomous.csv").read_bytes()
    assert (tmp_path / "ckpt" / "autonomous.csv").read_bytes() == reference
    assert (tmp_path / "resumed" / "autonomous.csv").read_bytes() == reference
    # A checkpoint of another experiment is refused, naming the mismatch.
    other = _cli(["run", "autonomous", "--stop-time", "41", "--no-plot", "--quiet", "--out",
                  "other", "--resume", str(checkpoint)], tmp_path, fmu_dir)
    assert other.returncode == 2 and "does not match" in other.stderr


def _sigint_as_at_a_terminal():
    """The child's SIGINT at its default, as a terminal's Ctrl-C finds it: a test run
    started from a shell's background job (``make test &``) inherits SIGINT ignored,
    and the run then rightly leaves it so (run.py installs its handler only over
    Python's default one)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigint_keeps_finished_rows_and_resume_completes_the_run(fmu_dir, tmp_path):
    common = ["run", "autonomous", "--stop-time", "240", "--no-plot", "--quiet"]

    def learned(name):  # the depth estimator's parameter file, written at terminate
        return ["--set", f'estimator_depth.parameter_file="{tmp_path / name}"']
    plain = _cli(common + ["--out", "plain"] + learned("plain.json"), tmp_path, fmu_dir)
    assert plain.returncode == 0, plain.stderr
    reference = read_csv(tmp_path / "plain" / "autonomous.csv")
    checkpoint = tmp_path / "cut" / "autonomous.checkpoint"
    process = subprocess.Popen(SEASQUIRT + ["--fmu-dir", str(fmu_dir)] + common + ["--out", "cut", "--checkpoint-every", "250"]
                               + learned("cut.json"),
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, preexec_fn=_sigint_as_at_a_terminal)
    deadline = time.monotonic() + 60.0
    while not checkpoint.exists() and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.02)
    assert checkpoint.exists(), "no checkpoint appeared"
    os.kill(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 1, stderr  # the run reports its error "interrupted"
    cut = read_csv(tmp_path / "cut" / "autonomous.csv")
    rows = len(cut.time)
    assert 250 <= rows < len(reference.time), f"{rows} rows after SIGINT"
    assert cut.names == reference.names
    assert cut.data.tobytes() == reference.data[:rows].tobytes()
    summary = (tmp_path / "cut" / "autonomous.json").read_text()
    assert '"error": "interrupted"' in summary
    # SIGINT stops between steps, so the run writes a checkpoint at the very row it
    # stopped at; the file is whole (atomic): it loads, and resuming finishes the run.
    saved = load_checkpoint(checkpoint)
    assert saved.step == rows
    # The interrupted run still terminated its FMUs: the learned parameters are a whole file.
    import json
    learned_after_cut = json.loads((tmp_path / "cut.json").read_text())
    assert learned_after_cut
    # Resuming reads cut.json at initialization, then the restored state overrides it.
    resumed = _cli(common + ["--out", "resumed", "--resume", str(checkpoint)]
                   + learned("cut.json"), tmp_path, fmu_dir)
    assert resumed.returncode == 0, resumed.stderr
    assert (tmp_path / "resumed" / "autonomous.csv").read_bytes() == \
        (tmp_path / "plain" / "autonomous.csv").read_bytes()
    assert json.loads((tmp_path / "cut.json").read_text()) == \
        json.loads((tmp_path / "plain.json").read_text())
    for folder in (tmp_path / "cut", tmp_path / "resumed", tmp_path):
        leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".")]
        assert not leftovers, f"temporary files left behind in {folder}: {leftovers}"
