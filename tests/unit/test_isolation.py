"""The run time limit's child process: answers, times out in seconds, survives crashes."""

import os
import signal
import time

import pytest

from seasquirt.campaign.isolation import (RunnerDied, RunnerError, RunnerProcess, RunTimeout,
                                          call_isolated, timeout_message)


@pytest.fixture
def runner():
    runner = RunnerProcess()
    yield runner
    runner.close()


def test_the_child_answers_and_is_kept_between_calls(runner):
    first = runner.call("os:getpid")
    assert first != os.getpid()  # a separate process
    assert runner.call("os:getpid") == first  # the same child: its loaded FMUs are kept
    assert runner.call("math:hypot", (3.0, 4.0)) == 5.0


def test_a_call_past_the_limit_is_ended_within_the_limit_and_the_next_call_gets_a_new_child(
        runner):
    before = runner.call("os:getpid")
    process = runner.process
    started = time.perf_counter()
    with pytest.raises(RunTimeout, match=r"^run timed out after 0\.5 s$"):
        runner.call("time:sleep", (30.0,), timeout=0.5)
    elapsed = time.perf_counter() - started
    assert 0.5 <= elapsed < 3.0, elapsed  # not the 30 s the call would have taken
    assert process.poll() == -signal.SIGKILL  # the hung child is gone, killed
    after = runner.call("os:getpid")
    assert after != before


def test_a_call_that_answers_in_time_is_not_cut(runner):
    runner.call("os:getpid")  # started and imported, so the limit is the call's alone
    assert runner.call("time:sleep", (0.2,), timeout=5.0) is None


def test_a_crash_in_the_child_is_reported_and_survived(runner):
    with pytest.raises(RunnerDied, match=f"signal {int(signal.SIGABRT)}"):
        runner.call("os:abort")
    assert runner.call("math:sqrt", (16.0,)) == 4.0


def test_an_exception_comes_back_as_its_type_and_message(runner):
    with pytest.raises(RunnerError, match=r"^ValueError: math domain error$"):
        runner.call("math:sqrt", (-1.0,))
    with pytest.raises(RunnerError, match="cannot be sent back"):
        runner.call("threading:Lock")  # a lock does not pickle
    with pytest.raises(RunnerError, match="ModuleNotFoundError"):
        runner.call("no_such_module_here:f")
    assert runner.call("math:sqrt", (9.0,)) == 3.0  # the child is still there


def test_the_child_ignores_ctrl_c_and_leaves_when_its_pipe_closes(runner):
    pid = runner.call("os:getpid")
    os.kill(pid, signal.SIGINT)  # Ctrl-C reaches the whole process group
    assert runner.call("os:getpid") == pid
    process = runner.process
    runner.close()
    assert process.wait(timeout=5) == 0


def test_call_isolated_keeps_one_child_per_thread():
    first = call_isolated("os:getpid", (), 10.0)
    assert call_isolated("os:getpid", (), 10.0) == first
    assert timeout_message(300.0) == "run timed out after 300 s"
