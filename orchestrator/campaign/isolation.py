"""A wall-clock limit on a campaign run: the run goes to a child process that can be killed.

A user's FMU can hang inside ``fmi2DoStep``, in C code where no Python signal
reaches, so a run cannot time itself out. Each dask worker process (each of
its threads) therefore keeps one persistent child, ``python -m
seasquirt.campaign.child``, and sends it each run; it waits for the answer with
a timeout and, past it, kills the child and starts a new one for the next run.
The child keeps its loaded FMUs and extractions between runs, so isolation
costs one interpreter start per worker (and per timed-out run), not one per
run.

Why a ``subprocess.Popen`` child and not :mod:`multiprocessing`: a dask worker
is a daemonic process, and daemonic processes may not have multiprocessing
children. The two talk over a pair of pipes handed to the child with
``pass_fds`` (pickled messages, :class:`multiprocessing.connection.Connection`),
never over stdout or stderr, which the child inherits, because FMUs print.

The child runs what it is sent in its main thread, exactly as the worker would
have: same code, same inputs, so a run's row is bit-identical with and without
the child (tests/integration/test_run_timeout.py).
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from multiprocessing.connection import Connection

__all__ = ["DEFAULT_RUN_TIMEOUT", "RunTimeout", "RunnerDied", "RunnerError", "RunnerProcess",
           "call_isolated", "timeout_message"]

# [s] A run's default wall-clock limit. The longest built-in campaign run, the
# 1920 s mission of learning-speeds-* (autonomous-speeds), takes about 7 s on
# one core, a 600 s learning run about 2 s; 600 s is some 90 times the longest,
# room for a slow or heavily shared machine and for longer missions of one's
# own, while a hung FMU holds a worker for at most ten minutes. 0 means no
# limit (and no child process).
DEFAULT_RUN_TIMEOUT = 600.0
CHILD_MODULE = "seasquirt.campaign.child"


class RunTimeout(Exception):
    """The call outlived its wall-clock limit; the child running it was killed."""


class RunnerDied(Exception):
    """The child ended (a crash inside an FMU, a kill) before it answered."""


class RunnerError(Exception):
    """The called function raised in the child; the message is ``Type: message``."""


def timeout_message(seconds: float) -> str:
    """The ``error`` a timed-out run records: ``run timed out after 300 s``."""
    return f"run timed out after {seconds:g} s"


class RunnerProcess:
    """One child process that runs calls ``module:function(*arguments)`` and answers.

    Parameters
    ----------
    executable : str, optional
        The Python interpreter of the child (default: this one).
    """

    def __init__(self, executable: str | None = None):
        self.executable = executable or sys.executable
        self.process = None
        self._requests = self._responses = None

    def start(self) -> None:
        """Start the child (it imports nothing heavy until the first call)."""
        request_read, request_write = os.pipe()
        response_read, response_write = os.pipe()
        try:
            self.process = subprocess.Popen(
                [self.executable, "-m", CHILD_MODULE, str(request_read), str(response_write)],
                pass_fds=(request_read, response_write), stdin=subprocess.DEVNULL,
                close_fds=True)
        except BaseException:
            for fd in (request_read, request_write, response_read, response_write):
                os.close(fd)
            raise
        os.close(request_read)
        os.close(response_write)
        self._requests = Connection(request_write, readable=False)
        self._responses = Connection(response_read, writable=False)

    @property
    def alive(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def call(self, target: str, arguments: tuple = (), timeout: float | None = None):
        """Run ``target`` ("package.module:function") with ``arguments`` in the child.

        Parameters
        ----------
        target : str
            What to call, importable by the child.
        arguments : tuple
            Positional arguments (pickled to the child).
        timeout : float, optional
            [s] Wall-clock limit of the call; None waits for ever.

        Returns
        -------
        object
            What the function returned (pickled back).

        Raises
        ------
        RunTimeout
            No answer within ``timeout``: the child is killed (the next call starts
            a new one).
        RunnerDied
            The child ended without answering.
        RunnerError
            The function raised; its type and message.
        """
        if not self.alive:
            self.close()
            self.start()
        try:
            self._requests.send((target, tuple(arguments)))
            if not self._responses.poll(timeout):
                self.kill()
                raise RunTimeout(timeout_message(timeout))
            status, value = self._responses.recv()
        except (EOFError, OSError):
            code = self.kill()
            raise RunnerDied(_death(code)) from None
        if status == "error":
            raise RunnerError(value)
        return value

    def kill(self) -> int | None:
        """End the child now (SIGKILL: a hung FMU ignores anything gentler); its exit code."""
        code = None
        if self.process is not None:
            if self.process.poll() is None:
                self.process.kill()
            code = self.process.wait()
        self._close_pipes()
        self.process = None
        return code

    def close(self) -> None:
        """Let the child end by itself (it leaves when its request pipe closes)."""
        self._close_pipes()
        if self.process is not None:
            try:
                self.process.wait(timeout=5.0)  # [s] an idle child leaves at once
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
            self.process = None

    def _close_pipes(self) -> None:
        for connection in (self._requests, self._responses):
            if connection is not None:
                connection.close()
        self._requests = self._responses = None


def _death(code) -> str:
    if code is not None and code < 0:
        return f"the run's process died of signal {-code} (a crash inside an FMU?)"
    return f"the run's process ended with exit code {code} before it answered"


_LOCAL = threading.local()  # one child per thread of a worker process


def call_isolated(target: str, arguments: tuple, timeout: float):
    """:meth:`RunnerProcess.call` on this thread's persistent child (started on first use)."""
    runner = getattr(_LOCAL, "runner", None)
    if runner is None:
        runner = _LOCAL.runner = RunnerProcess()
    return runner.call(target, arguments, timeout)
