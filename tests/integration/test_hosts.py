"""The autonomous mission in third-party hosts, compared with our master.

Hosts: libcosim (libcosimpy) from the SSP and from the OSP-IS file, Ecos (ecospy)
from the SSP, fmpy's SSP runner, and the Gauss-Seidel container FMU through
fmpy's simulate_fmu. A 60 s
mission (depth step 5 -> 6 ft at 20 s, heading step 0 -> 45 deg at 50 s) at
h = T = 0.2 s and at h = T/4 = 0.05 s.

What is compared, on the plant's true depth and heading at common instants t_n:

* container vs our Gauss-Seidel run: the same FMUs in the same order, so the
  runs must agree to rounding; 1e-9 ft / deg allows the container's runtime
  (a binary of fmu-manipulation-toolbox) to form its internal t_n differently
  from t0 + n h, which the FMUs' 1e-6 T sample tolerance keeps from changing any
  sample decision. Measured: no difference at all.
* libcosim, Ecos and fmpy vs our Jacobi run: the same algorithm (every FMU stepped with
  the previous step's outputs, the first step with the outputs after
  initialization), so they must agree to rounding too; libcosim's clock is
  integer nanoseconds, so its t_n differ from n*h by < 1e-15 s and the plant's
  integration by that much; allowed: 1e-9.
* every Jacobi host vs our Gauss-Seidel run: the degradation of one step of delay
  per connection (RMS and max difference, IAE per command step), at T and at
  T/4, where the discrete FMUs still act every T but the delay shrinks to T/4.

libcosim and Ecos run in a child process each (tests/host_process.py): their C++
ends the process when an FMU fails inside it, which must fail one test, not the
session.

Measurements are printed (run with -s) for the issue note.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from seasquirt.container import write_container
from seasquirt.export import build_plan
from seasquirt.metrics import step_metrics, wrap_deg_array
from seasquirt.osp import write_osp
from seasquirt.scenario import load_scenario
from seasquirt.ssp import write_ssp
from tests.host_process import HOSTS_EXTRA, run_host
from tests.support import T, fly

pytestmark = pytest.mark.integration

STOP = 60.0  # [s]
QUARTER = T / 4  # [s]
RECORD = ["plant.depth", "plant.heading", "controller_depth.control",
          "controller_heading.control", "mission.depth_command", "mission.heading_command"]
EXACT = 1e-9  # [ft], [deg], [lbf]: agreement "to rounding" (see the module docstring)


def _scenario(h=T, mode="gauss-seidel"):
    return load_scenario("autonomous").with_experiment(stop_time=STOP, communication_step=h,
                                                       mode=mode)


class Run:
    """Plant depth and heading at t_n = n h (n >= 1) plus the discrete outputs of sample n."""

    def __init__(self, label, h, plant_index, plant, discrete_index, discrete):
        self.label = label
        self.h = h
        self.plant = {k: dict(zip(plant_index, v)) for k, v in plant.items()}
        self.discrete = {k: dict(zip(discrete_index, v)) for k, v in discrete.items()}

    def on_grid(self, key, period):
        """Values at the multiples of ``period`` [s] that this run has, as {k: value}."""
        table = self.plant.get(key) or self.discrete[key]
        ratio = int(round(period / self.h))
        return {n // ratio: v for n, v in table.items() if n % ratio == 0}


def _from_master(result, label, h):
    n = np.arange(len(result.time))
    plant = {k: result[k] for k in RECORD if k.startswith("plant.")}
    discrete = {k: result[k] for k in RECORD if not k.startswith("plant.")}
    return Run(label, h, n, plant, n, discrete)


def _from_after_step(label, h, values):
    """Hosts whose sample i holds the state after step i+1 (libcosim, fmpy's runner)."""
    count = len(next(iter(values.values())))
    plant = {k: values[k] for k in RECORD if k.startswith("plant.")}
    discrete = {k: values[k] for k in RECORD if not k.startswith("plant.")}
    return Run(label, h, np.arange(1, count + 1), plant, np.arange(count), discrete)


def _difference(a: Run, b: Run, key, period=T):
    x, y = a.on_grid(key, period), b.on_grid(key, period)
    common = sorted(set(x) & set(y))
    d = np.array([x[k] - y[k] for k in common])
    if key.endswith("heading"):
        d = wrap_deg_array(d)
    return d


def _iae_per_step(run: Run, reference: Run, channel):
    """IAE [ft s] or [deg s] per command step of ``run``, on the T grid."""
    output = run.on_grid(f"plant.{channel}", T)
    command = reference.on_grid(f"mission.{channel}_command", T)
    common = sorted(set(output) & set(command))
    time = np.array(common) * T
    metrics = step_metrics(time, np.array([output[k] for k in common]),
                           np.array([command[k] for k in common]), angle=channel == "heading")
    return [round(m.iae, 4) for m in metrics]


FMPY_SCRIPT = textwrap.dedent("""
    # fmpy's runner frees each instance with freeInstance (dlclose): a fresh process.
    import json, sys
    import numpy as np
    from seasquirt.ssp import run_fmpy_ssp
    jobs = json.loads(sys.argv[1])
    out = {}
    for label, (ssp, h, fixes) in jobs.items():
        r = run_fmpy_ssp(ssp, %(stop)r, h, initial_inputs=fixes, exact_time=fixes)
        for key in %(keys)r:
            out[f"{label}|{key}"] = np.asarray(r[key], dtype=float)
        out[f"{label}|time"] = r["time"]
    np.savez(sys.argv[2], **out)
""") % {"stop": STOP, "keys": RECORD}


def need_hosts_extra() -> None:
    """Skip, saying why and what to install, when a host of the ``[hosts]`` extra is missing."""
    for module, host in (("libcosimpy", "libcosim"),
                         ("fmu_manipulation_toolbox", "the container FMU's toolbox")):
        pytest.importorskip(module, reason=f"{host} ({module}) is in the hosts extra: "
                                           f"{HOSTS_EXTRA}")


@pytest.fixture(scope="module")
def runs(built_fmus, tmp_path_factory):
    need_hosts_extra()
    folder = tmp_path_factory.mktemp("hosts")
    plan_t, plan_q = build_plan(_scenario(T)), build_plan(_scenario(QUARTER))
    ssp_t, ssp_q = write_ssp(plan_t, folder / "t.ssp"), write_ssp(plan_q, folder / "q.ssp")
    osp_t = write_osp(plan_t, folder / "osp_t")
    container = write_container(plan_t, folder / "autonomous_container.fmu")

    jobs = {"fmpy": (str(ssp_t), T, True), "fmpy/4": (str(ssp_q), QUARTER, True),
            "fmpy raw": (str(ssp_t), T, False)}
    npz = folder / "fmpy.npz"
    completed = subprocess.run([sys.executable, "-c", FMPY_SCRIPT, json.dumps(jobs), str(npz)],
                               capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr[-3000:]
    fmpy_data = np.load(npz)

    found = {
        "gs": _from_master(fly(_scenario(T)), "gs", T),
        "jacobi": _from_master(fly(_scenario(T, "jacobi")), "jacobi", T),
        "jacobi/4": _from_master(fly(_scenario(QUARTER, "jacobi")), "jacobi/4", QUARTER),
    }
    # libcosim in a child process each: an FMU failing in it ends that process.
    for label, config, h in (("libcosim ssp", ssp_t, T), ("libcosim osp", osp_t.parent, T),
                             ("libcosim ssp/4", ssp_q, QUARTER)):
        _, values = run_host("libcosim", config, STOP, RECORD,
                             out=folder / f"{label.replace(' ', '_').replace('/', '_')}.npz")
        found[label] = _from_after_step(label, h, values)
    for label, (_, h, _) in jobs.items():
        found[label] = _from_after_step(label, h, {k: fmpy_data[f"{label}|{k}"] for k in RECORD})

    from fmpy import simulate_fmu
    result = simulate_fmu(str(container), stop_time=STOP, step_size=T, output_interval=T,
                          output=RECORD)
    # simulate_fmu's row j is t_j: the plant's state at t_j and, for a discrete
    # FMU, its output after doStep(t_{j-1}), i.e. sample j-1.
    rows = len(result)
    found["container"] = Run(
        "container", T, np.arange(rows), {k: result[k] for k in RECORD if k.startswith("plant.")},
        np.arange(-1, rows - 1), {k: result[k] for k in RECORD if not k.startswith("plant.")})
    found["_files"] = {"ssp": ssp_t, "ssp/4": ssp_q, "osp": osp_t, "container": container}
    return found


def test_libcosim_matches_our_jacobi_master(runs):
    for label in ("libcosim ssp", "libcosim osp"):
        for key in ("plant.depth", "plant.heading", "controller_depth.control",
                    "controller_heading.control"):
            d = _difference(runs[label], runs["jacobi"], key)
            print(f"{label} vs our jacobi, {key}: max |diff| = {np.max(np.abs(d)):.3g}")
            assert len(d) >= STOP / T - 1
            assert np.max(np.abs(d)) <= EXACT, (label, key)


def test_ecos_applies_every_parameter_set_and_matches_our_jacobi_master(runs, tmp_path):
    """Ecos (ecospy) applies the component sets named after the scenario (init(parameter_set=))."""
    # In a child process (it skips without ecospy, which run_ecos imports after TBB).
    temp = tmp_path / "tmp"
    temp.mkdir()
    _, values = run_host("ecos", runs["_files"]["ssp"], STOP, RECORD, out=tmp_path / "ecos.npz",
                         temp_dir=temp)
    # Ecos unpacks the .ssp into TMPDIR/ecos_ssp_<uuid> and leaves it; run_ecos removes it
    assert list(temp.iterdir()) == []
    ecos = _from_after_step("ecos", T, values)
    for key in ("plant.depth", "plant.heading", "controller_depth.control",
                "controller_heading.control"):
        d = _difference(ecos, runs["jacobi"], key)
        print(f"ecos vs our jacobi, {key}: max |diff| = {np.max(np.abs(d)):.3g}")
        assert len(d) >= STOP / T - 1
        assert np.max(np.abs(d)) <= EXACT, key
    # Run without the set, the heading estimator and controller would stay on
    # channel "depth": the heading step would not be followed at all. At 60 s the
    # 45 deg step of 50 s is 10 s old, still settling (12.5 s allowed): most of it done.
    assert 35.0 < values["plant.heading"][-1] < 50.0


def test_libcosim_quarter_step_matches_our_jacobi_master(runs):
    for key in ("plant.depth", "plant.heading", "controller_depth.control"):
        d = _difference(runs["libcosim ssp/4"], runs["jacobi/4"], key, QUARTER)
        print(f"libcosim T/4 vs our jacobi T/4, {key}: max |diff| = {np.max(np.abs(d)):.3g}")
        assert len(d) >= STOP / QUARTER - 1
        assert np.max(np.abs(d)) <= EXACT, key


def test_fmpy_runner_with_fixes_matches_our_jacobi_master(runs):
    for label, reference, period in (("fmpy", "jacobi", T), ("fmpy/4", "jacobi/4", QUARTER)):
        for key in ("plant.depth", "plant.heading", "controller_depth.control"):
            d = _difference(runs[label], runs[reference], key, period)
            print(f"{label} vs our {reference}, {key}: max |diff| = {np.max(np.abs(d)):.3g}")
            assert np.max(np.abs(d)) <= EXACT, (label, key)


def test_container_matches_our_gauss_seidel_master(runs):
    for key in RECORD:
        d = _difference(runs["container"], runs["gs"], key)
        print(f"container vs our gauss-seidel, {key}: max |diff| = {np.max(np.abs(d)):.3g}")
        assert len(d) >= STOP / T - 1
        assert np.max(np.abs(d)) <= EXACT, key


def test_discrete_fmus_act_every_T_at_a_quarter_step(runs):
    # At h = T/4 a controller output may change only at a sample instant k T.
    for label in ("libcosim ssp/4", "fmpy/4", "jacobi/4"):
        control = runs[label].discrete["controller_depth.control"]
        steps = sorted(control)
        changes = [n for n in steps[1:] if control[n] != control[n - 1]]
        assert changes, label
        assert all(n % 4 == 0 for n in changes), (label, [n for n in changes if n % 4][:5])


def test_jacobi_degradation_is_bounded_and_shrinks_at_a_quarter_step(runs):
    """One step of delay per connection costs this much against Gauss-Seidel."""
    table = {}
    for label in ("jacobi", "libcosim ssp", "libcosim osp", "fmpy", "fmpy raw",
                  "jacobi/4", "libcosim ssp/4", "fmpy/4"):
        row = {}
        for channel, unit in (("depth", "ft"), ("heading", "deg")):
            d = _difference(runs[label], runs["gs"], f"plant.{channel}")
            row[f"{channel} rms [{unit}]"] = float(np.sqrt(np.mean(d ** 2)))
            row[f"{channel} max [{unit}]"] = float(np.max(np.abs(d)))
            row[f"{channel} IAE per step"] = _iae_per_step(runs[label], runs["gs"], channel)
        table[label] = row
    table["gs"] = {f"{c} IAE per step": _iae_per_step(runs["gs"], runs["gs"], c)
                   for c in ("depth", "heading")}
    print("\nJacobi hosts against our Gauss-Seidel run (60 s autonomous mission):")
    print(json.dumps(table, indent=1))
    for label, row in table.items():
        if label == "gs":
            continue
        # Stable and close: the delay degrades, it does not destabilise. The bounds
        # are the commanded steps: the depth difference stays below the 1 ft step,
        # the heading difference (peaking in the 45 deg turn at 50 s, where the
        # delayed loop lags while hb2 is still being learned) below the 45 deg
        # step. Measured Jacobi - Gauss-Seidel heading maximum: 13.9 deg with the
        # thesis's heading law, 28.9 deg with the reference-model feedforward and
        # the robust law's bias term (24.7 with the bias term alone): a feedforward
        # computed from the estimator's previous-step outputs reaches the plant
        # two steps after the reference model moved.
        assert row["depth max [ft]"] < 1.0 and row["heading max [deg]"] < 45.0, label
        assert np.all(np.isfinite([row["depth rms [ft]"], row["heading rms [deg]"]])), label
    gs_iae = {c: table["gs"][f"{c} IAE per step"][0] for c in ("depth", "heading")}
    for fine, coarse in (("jacobi/4", "jacobi"), ("libcosim ssp/4", "libcosim ssp"),
                         ("fmpy/4", "fmpy")):
        # A quarter step shrinks the delay's cost: the depth step's IAE excess over
        # Gauss-Seidel and the heading's RMS difference. (The depth RMS difference
        # is not monotone, the adaptive estimates take another path; the heading
        # step's IAE excess moves by less than 0.1 deg s, too little to assert on.)
        excess_fine = table[fine]["depth IAE per step"][0] - gs_iae["depth"]
        excess_coarse = table[coarse]["depth IAE per step"][0] - gs_iae["depth"]
        assert 0 < excess_fine < excess_coarse, fine
        assert table[fine]["heading rms [deg]"] < table[coarse]["heading rms [deg]"], fine
        for channel in ("depth", "heading"):
            assert table[fine][f"{channel} IAE per step"][0] > gs_iae[channel], (fine, channel)
    # The vehicle ends the mission on its commands in every host: 6 ft, 45 deg heading.
    for label in ("gs", "jacobi", "libcosim ssp", "libcosim ssp/4", "fmpy", "fmpy raw",
                  "container"):
        depth = runs[label].on_grid("plant.depth", T)
        last = [depth[k] for k in sorted(depth)[-25:]]  # the last 5 s
        assert np.max(np.abs(np.array(last) - 6.0)) < 0.5, label


def test_fmpy_runner_raw_first_step_zeros_cost(runs):
    """fmpy as shipped: 0.0 on every input at the first step, float time."""
    d = _difference(runs["fmpy raw"], runs["jacobi"], "plant.depth")
    print(f"fmpy raw vs our jacobi, plant.depth: rms {np.sqrt(np.mean(d ** 2)):.3g} ft, "
          f"max {np.max(np.abs(d)):.3g} ft")
    # The estimators see a 0 ft measurement at t = 0: the runs differ from the first steps.
    assert np.max(np.abs(d[:25])) > 1e-3


def test_mission_command_under_float_time(runs):
    """fmpy's accumulated 19.999999999999996 s still issues the 20 s command at step 100."""
    command = runs["fmpy raw"].discrete["mission.depth_command"]
    assert command[100] == 6.0  # t_100 = 20 s, as fmpy sums it


def test_libcosim_in_process_runs_on_this_interpreter(built_fmus, runs):
    """libcosim's C++ loads the pythonfmu binaries; their Python code runs on *our* interpreter.

    Proof in a fresh process: no vendored FMU package before, the plant's after,
    same process id, and a module the FMU imported is the very object this
    interpreter holds.
    """
    script = textwrap.dedent(f"""
        import os, sys
        before = [m for m in sys.modules if m.startswith("ssq_")]
        from seasquirt.ssp import run_libcosim
        pid = os.getpid()
        run_libcosim({str(runs['_files']['ssp'])!r}, 1.0, ["plant.depth"])
        after = sorted({{m.split(".")[0] for m in sys.modules if m.startswith("ssq_")}})
        assert os.getpid() == pid
        print(len(before), after)
    """)
    completed = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                               timeout=120)
    assert completed.returncode == 0, completed.stderr[-2000:]
    count, _, packages = completed.stdout.strip().partition(" ")
    assert count == "0"
    assert "ssq_seasquirtplant_" in packages and "ssq_seasquirtestimator_" in packages


def test_depth_step_scenario_in_libcosim_and_the_container(built_fmus, tmp_path):
    """The 3-FMU scenario (reduced model, robust law): the same agreement."""
    from fmpy import simulate_fmu

    need_hosts_extra()
    scenario = load_scenario("depth-step").with_experiment(stop_time=30.0)
    plan = build_plan(scenario)
    keys = ["plant.depth", "controller.control"]
    _, values = run_host("libcosim", write_ssp(plan, tmp_path / "d.ssp"), 30.0, keys,
                         out=tmp_path / "libcosim.npz")
    jacobi = fly(scenario, mode="jacobi")
    np.testing.assert_allclose(values["plant.depth"][:-1], jacobi["plant.depth"][1:],
                               rtol=0, atol=EXACT)
    np.testing.assert_allclose(values["controller.control"], jacobi["controller.control"],
                               rtol=0, atol=EXACT)
    gauss_seidel = fly(scenario)
    result = simulate_fmu(str(write_container(plan, tmp_path / "d.fmu")), stop_time=30.0,
                          step_size=T, output_interval=T, output=keys)
    np.testing.assert_allclose(result["plant.depth"][:-1], gauss_seidel["plant.depth"],
                               rtol=0, atol=EXACT)
    np.testing.assert_allclose(result["controller.control"][1:], gauss_seidel["controller.control"],
                               rtol=0, atol=EXACT)
    # The mission's 5 -> 6 ft step at 10 s is tracked in both.
    assert abs(gauss_seidel["plant.depth"][-1] - 6.0) < 0.2
