"""Short soak: 30 simulated minutes of the autonomous vehicle on a random (seeded) mission.

The long version is benchmarks/bench_soak.py (24 simulated hours, RSS slope
reported). Bounds asserted here:

- no Real or Integer output is ever NaN or inf (checked after every step);
- the estimators' parameter estimates never leave their projection boxes, the
  depth state estimate stays within 3 ft of the true depth and the heading
  estimate within 30 deg of the true heading (the 24 h run's worst: ~0.3 ft,
  ~7 deg, so these bounds only trip on a real divergence);
- no FMU reports an error;
- RSS grows by less than 2 MB between minute 10 and minute 30 (6000 steps), with
  the master's log list drained (it is the one container meant to grow): a leak
  of one small Python object per step (a ~350 byte log record, a 7-element
  float64 array with its header) would add more than that, while allocator
  noise measured here is ~0.1 MB.
"""

import pytest

from benchmarks.bench_soak import soak

pytestmark = pytest.mark.integration


def test_thirty_minutes_of_random_missions(built_fmus):
    result = soak(hours=0.5, seed=11, rss_interval=60.0, warmup=600.0,
                  depth_error_bound=3.0, heading_error_bound=30.0)
    print({k: v for k, v in result.items() if k != "rss_samples"})
    assert result["steps"] == 9000
    assert result["nonfinite_steps"] == 0, result["first_nonfinite"]
    assert result["box_violations"] == 0, result["first_box_violation"]
    assert result["depth_error_exceed_steps"] == 0, result["max_depth_error"]
    assert result["heading_error_exceed_steps"] == 0, result["max_heading_error"]
    assert result["fmu_errors"] == 0
    assert result["rss_growth_after_warmup_mb"] < 2.0, result["rss_samples"]


def _rss_mb():
    with open("/proc/self/statm") as stream:
        return int(stream.read().split()[1]) * 4096 / 2**20


def _injector_master(built_fmus):
    """A Master holding one SignalFaultInjector instance, for the memory tests."""
    from seasquirt.master import Master
    from seasquirt.scenario import Component, Experiment, Scenario
    return Master(Scenario("leak", "", Experiment(stop_time=1e6),
                           {"x": Component("x", str(built_fmus["SignalFaultInjector"]), {})},
                           (), ("x",), None, "test"))


def test_quiet_steps_allocate_nothing_that_stays(built_fmus):
    """20 000 steps of the fault injector without log messages: RSS flat (< 0.5 MB)."""
    with _injector_master(built_fmus) as master:
        master.initialize()
        fmu = master.instances["x"].fmu
        step = fmu._functions["fmi2DoStep"]
        for n in range(2000):  # warm-up
            step(fmu.component, 0.2 * n, 0.2, 1)
        before = _rss_mb()
        for n in range(2000, 22000):
            step(fmu.component, 0.2 * n, 0.2, 1)
        assert _rss_mb() - before < 0.5


@pytest.mark.xfail(strict=False, reason=(
    "pythonfmu 0.7 (upstream; lead to patch or pin): every message an FMU logs stays "
    "referenced after pythonfmu's C wrapper forwards it (tracemalloc: the message str from "
    "common/fmi.py and the category str from pythonfmu/fmi2slave.py:325 are never freed), "
    "~190 B per message; the 24 h soak's 17 492 estimator/controller messages account for its "
    "residual 3.6 MB. Workarounds: fewer messages (the estimator's 'clipped to its bound' "
    "warnings are 15 374 of them)"))
def test_log_messages_do_not_leak(built_fmus):
    import math
    with _injector_master(built_fmus) as master:
        master.initialize()
        fmu = master.instances["x"].fmu
        vr = [master.instances["x"].ports["signal_in"].value_reference]
        step = fmu._functions["fmi2DoStep"]
        before = _rss_mb()
        for n in range(20000):  # two logged errors per step: the setter's and the Discard's
            fmu.setReal(vr, [math.nan])
            step(fmu.component, 0.2 * n, 0.2, 1)
            if n % 1000 == 0:
                master.log.clear()  # the master's own list is not the leak
        master.log.clear()
        assert _rss_mb() - before < 1.0
