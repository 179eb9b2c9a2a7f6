"""SlaveBase's batched get/set: same values and same guards as pythonfmu's per-variable path."""

import math

import pytest
from pythonfmu import Fmi2Slave
from pythonfmu.variables import Boolean, Integer, Real

from seasquirt_fmus.common.fmi import SlaveBase
from seasquirt_fmus.common.parameters import Parameter


class _Slave(SlaveBase):
    parameters = (Parameter("gain", 2.0, "Gain", bounds=(0.0, None)),)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_parameters()
        self.add_input("u", 0.0, "ft", "Input", bounds=(-10.0, 10.0))
        self.add_input("free", 0.0, "ft", "Unbounded input")
        self.add_input("flag", False, "", "Flag", type_="Boolean")
        self.add_input("count", 0, "", "Count", type_="Integer")
        self.add_output("y", 0.0, "ft", "Output")
        self.add_output("on", False, "", "On", type_="Boolean")
        self.add_output("n", 0, "", "N", type_="Integer")

    def step(self, current_time, step_size):
        self.y = self.gain * self.u + self.free
        self.on = self.flag
        self.n = self.count


def _vrs(slave, kind, causality):
    return [vr for vr, v in slave.vars.items()
            if isinstance(v, kind) and v.causality.name == causality]


def test_batched_values_equal_pythonfmus():
    slave = _Slave(instance_name="s")
    inputs = _vrs(slave, Real, "input")
    slave.set_real(inputs, [3.0, -1e300])
    slave.set_boolean(_vrs(slave, Boolean, "input"), [True])
    slave.set_integer(_vrs(slave, Integer, "input"), [7])
    assert slave.do_step(0.0, 0.2)
    for kind, getter, base in ((Real, slave.get_real, Fmi2Slave.get_real),
                               (Boolean, slave.get_boolean, Fmi2Slave.get_boolean),
                               (Integer, slave.get_integer, Fmi2Slave.get_integer)):
        every = list(slave.vars)
        vrs = [vr for vr in every if isinstance(slave.vars[vr], kind)]
        assert getter(vrs) == base(slave, vrs)
        assert type(getter(vrs)) is list  # pythonfmu's C side indexes a list
        assert getter(vrs[:1]) == base(slave, vrs[:1])  # one variable: not unpacked
    assert slave.get_real(_vrs(slave, Real, "output")) == [6.0 - 1e300]


@pytest.mark.parametrize("value, problem", [(11.0, "outside [-10.0, 10.0]"),
                                            (math.nan, "not finite"),
                                            (math.inf, "not finite"),
                                            (-math.inf, "not finite")])
def test_bad_values_are_logged_kept_and_discard_the_next_step(value, problem):
    slave = _Slave(instance_name="s")
    u = _vrs(slave, Real, "input")[0]
    slave.set_real([u], [4.0])
    slave.set_real([u], [value])
    assert slave.u == 4.0  # the last good value is kept
    assert problem in slave._pending_error and "input u" in slave._pending_error
    assert slave.do_step(0.0, 0.2) is False  # fmi2Discard
    assert slave.do_step(0.2, 0.2) is True


def test_unbounded_input_still_rejects_infinity_and_bounds_are_inclusive():
    slave = _Slave(instance_name="s")
    free, u = _vrs(slave, Real, "input")[1], _vrs(slave, Real, "input")[0]
    slave.set_real([free], [math.inf])
    assert "not finite" in slave._pending_error and slave.free == 0.0
    slave._pending_error = None
    slave.set_real([u], [10.0])
    slave.set_real([u], [-10.0])
    assert slave._pending_error is None and slave.u == -10.0


def test_wrong_type_raises_like_pythonfmu():
    slave = _Slave(instance_name="s")
    flag = _vrs(slave, Boolean, "input")[0]
    with pytest.raises(TypeError, match="not of type Real"):
        slave.get_real([flag])
    with pytest.raises(TypeError, match="not of type Real"):
        slave.set_real([flag], [1.0])


def test_the_plans_are_not_part_of_the_saved_state():
    slave = _Slave(instance_name="s")
    slave.get_real(_vrs(slave, Real, "output"))
    assert slave._access_plans
    assert b"_access_plans" not in slave._get_fmu_state()
