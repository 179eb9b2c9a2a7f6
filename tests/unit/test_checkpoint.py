"""Checkpoint file format, scenario hash and atomic writes (no FMUs needed)."""

import os
import pickle

import numpy as np
import pytest

from seasquirt import checkpoint as ck
from seasquirt import results
from seasquirt.scenario import Component, Connection, Experiment, Scenario
from seasquirt_fmus.common import files


def _checkpoint(step=3):
    return ck.Checkpoint("s", "ab" * 32, step, 10, {"plant": b"\x80state"}, ["p.x", "p.y"],
                         np.arange(2.0 * step).reshape(step, 2))


def _scenario(value=1.0, source="a.toml"):
    return Scenario("s", "", Experiment(stop_time=10.0),
                    {"p": Component("p", "Plant", {"k": value})},
                    (Connection("p.y", "p.u"),), ("p",), None, source)


def test_round_trip_is_exact():
    original = _checkpoint()
    copy = ck.Checkpoint.from_bytes(original.to_bytes())
    assert copy.states == original.states and copy.step == 3 and copy.names == original.names
    assert copy.rows.tobytes() == original.rows.tobytes()


@pytest.mark.parametrize("data, message", [
    (b"garbage", "not a readable checkpoint"),
    (pickle.dumps({"format": "other"}), "not a seasquirt-checkpoint file"),
    (pickle.dumps({"format": ck.FORMAT, "version": 99}), "version 99"),
])
def test_bad_files_are_named_errors(data, message):
    with pytest.raises(ck.CheckpointError, match=message):
        ck.Checkpoint.from_bytes(data, "x.checkpoint")


def test_hash_follows_the_system_and_the_build_not_the_file_location(tmp_path):
    fmu = tmp_path / "Plant.fmu"
    fmu.write_bytes(b"one build")
    base = ck.scenario_hash(_scenario(), {"p": fmu})
    assert ck.scenario_hash(_scenario(source="elsewhere/a.toml"), {"p": fmu}) == base
    assert ck.scenario_hash(_scenario(value=2.0), {"p": fmu}) != base
    assert ck.scenario_hash(_scenario().with_experiment(stop_time=11.0), {"p": fmu}) != base
    fmu.write_bytes(b"another build")
    assert ck.scenario_hash(_scenario(), {"p": fmu}) != base


def test_atomic_write_never_leaves_half_a_file(tmp_path, monkeypatch):
    path = tmp_path / "run.checkpoint"
    results.atomic_write_bytes(path, _checkpoint(3).to_bytes())

    def failing_replace(src, dst):
        raise OSError("disk full (simulated)")
    monkeypatch.setattr(files.os, "replace", failing_replace)
    with pytest.raises(OSError, match="disk full"):
        results.atomic_write_bytes(path, _checkpoint(5).to_bytes())
    monkeypatch.undo()
    assert ck.load_checkpoint(path).step == 3  # the old checkpoint is intact
    assert sorted(os.listdir(tmp_path)) == ["run.checkpoint"]  # no temporary left


def test_chained_hooks_all_run_and_any_of_them_stops_the_loop():
    from seasquirt.master import chain_hooks, progress_hook

    calls = []

    def stop_at_two(done, time):
        calls.append(("a", done))
        return False if done == 2 else None

    def progress(done, total):
        calls.append(("p", done, total))

    assert chain_hooks(None, None) is None  # the loop then skips the call
    assert chain_hooks(None, stop_at_two) is stop_at_two
    hooks = chain_hooks(stop_at_two, progress_hook(progress, 5))
    assert hooks(1, 0.2) is None
    assert hooks(2, 0.4) is False  # the first hook asked to stop ...
    assert calls == [("a", 1), ("p", 1, 5), ("a", 2), ("p", 2, 5)]  # ... the second still ran
    assert progress_hook(None, 5) is None
