"""Learned parameters across runs (Section 5.1, footnote 2): round trip and corrupt files."""

import json
import math
import os

import pytest

from seasquirt_fmus.estimator.persistence import FORMAT, load_parameters, save_parameters
from seasquirt_fmus.estimator.supervisor import EstimatorConfig, EstimatorSupervisor

LEARNED = (0.0021, 0.899, -0.21, 0.0198, -0.52)


def test_round_trip_through_the_supervisor(tmp_path):
    path = str(tmp_path / "depth.json")
    first = EstimatorSupervisor(EstimatorConfig(parameter_file=path))
    assert not first.loaded_from_file  # missing file: the first run creates it
    first.set_parameters(LEARNED)
    first.save()
    assert os.listdir(tmp_path) == ["depth.json"]  # no temporary file left behind
    second = EstimatorSupervisor(EstimatorConfig(parameter_file=path, method="rls"))
    assert second.loaded_from_file
    assert second.parameters == pytest.approx(LEARNED, rel=1e-12)
    assert (second.b1, second.a1, second.a2, second.b2, second.c) == pytest.approx(LEARNED)
    data = json.loads((tmp_path / "depth.json").read_text())
    assert data["format"] == FORMAT and data["channel"] == "depth" and data["method"] == "ekf"


def test_atomic_write_replaces_and_never_leaves_a_partial_file(tmp_path):
    path = tmp_path / "p.json"
    save_parameters(str(path), "depth", "ekf", LEARNED)
    before = path.read_text()
    with pytest.raises(ValueError, match="non-finite"):
        save_parameters(str(path), "depth", "ekf", (0, math.nan, 0, 0, 0))
    assert path.read_text() == before
    assert sorted(os.listdir(tmp_path)) == ["p.json"]


@pytest.mark.parametrize("content, match", [
    ("{not json", "cannot be read"),
    (json.dumps({"format": "other"}), "is not a"),
    (json.dumps({"format": FORMAT, "version": 2}), "version"),
    (json.dumps({"format": FORMAT, "version": 1, "channel": "heading",
                 "parameters": dict(zip(("b1", "a1", "a2", "b2", "c"), LEARNED))}), "channel"),
    (json.dumps({"format": FORMAT, "version": 1, "channel": "depth",
                 "parameters": {"b1": 0.0, "a1": 0.5}}), "must hold parameters"),
    ('{"format": "%s", "version": 1, "channel": "depth", "parameters": '
     '{"b1": 0, "a1": NaN, "a2": 0, "b2": 0, "c": 0}}' % FORMAT, "a1 = nan"),
    (json.dumps({"format": FORMAT, "version": 1, "channel": "depth",
                 "parameters": {"b1": 0, "a1": "0.5", "a2": 0, "b2": 0, "c": 0}}), "a1"),
])
def test_corrupt_or_incompatible_file_is_an_error_naming_it(tmp_path, content, match):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(ValueError, match=match) as error:
        load_parameters(str(path), "depth")
    assert str(path) in str(error.value)
    with pytest.raises(ValueError, match="bad.json"):
        EstimatorSupervisor(EstimatorConfig(parameter_file=str(path)))


def test_the_identified_thrust_map_travels_with_the_parameters(tmp_path):
    # c is the buoyancy only together with the e_f it was learned with: a file
    # without e_f would restart the map at 0 and misplace the hold by e_f.
    path = str(tmp_path / "depth.json")
    first = EstimatorSupervisor(EstimatorConfig(parameter_file=path,
                                                forward_setpoint_error_initial=1.8))
    first.set_parameters((0.003, 0.98, -0.3, 0.05, -0.18))
    first.save()
    data = json.loads((tmp_path / "depth.json").read_text())
    assert data["parameters"]["forward_setpoint_error"] == pytest.approx(1.8)
    second = EstimatorSupervisor(EstimatorConfig(parameter_file=path))
    assert second.loaded_from_file
    assert second.forward_setpoint_error == pytest.approx(1.8)
    assert second.c == pytest.approx(-0.18)
    # an older file without the key still loads (e_f from forward_setpoint_error_initial)
    old = tmp_path / "old.json"
    del data["parameters"]["forward_setpoint_error"]
    old.write_text(json.dumps(data))
    assert load_parameters(str(old), "depth") == pytest.approx((0.003, 0.98, -0.3, 0.05, -0.18))
    third = EstimatorSupervisor(EstimatorConfig(parameter_file=str(old)))
    assert third.forward_setpoint_error == 0.0
