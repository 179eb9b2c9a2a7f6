"""The child of :mod:`seasquirt.campaign.isolation`: runs the calls it is sent, one at a time.

    python -m seasquirt.campaign.child REQUEST_FD RESPONSE_FD

Reads ``(target, arguments)`` from the request pipe, calls
``module:function(*arguments)`` in the main thread and writes ``("ok",
value)`` or ``("error", "Type: message")`` to the response pipe. It leaves
when the request pipe closes (its parent closed it or died) and, so that a
child never outlives its worker, when it finds it has been re-parented.
Ctrl-C is the parent's to handle: the child ignores SIGINT, so an
interrupted campaign never records a half-flown run as finished.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
import threading
from multiprocessing.connection import Connection

PARENT_CHECK_INTERVAL = 1.0  # [s] how often the child looks whether its parent is alive


def _watch_parent(parent: int) -> None:
    """Leave at once if the parent process has gone, even while a call hangs."""
    while True:
        threading.Event().wait(PARENT_CHECK_INTERVAL)
        if os.getppid() != parent:
            os._exit(0)


def call_target(target: str, arguments: tuple):
    """``module:function(*arguments)`` in this process: what the child does with a request."""
    module_name, _, function_name = target.partition(":")
    function = getattr(importlib.import_module(module_name), function_name)
    return function(*arguments)


def serve(requests: Connection, responses: Connection) -> None:
    """Answer requests until the request pipe closes."""
    while True:
        try:
            target, arguments = requests.recv()
        except EOFError:
            return
        try:
            answer = ("ok", call_target(target, arguments))
        except Exception as error:  # noqa: BLE001 - every failure goes back to the parent
            answer = ("error", f"{type(error).__name__}: {error}")
        try:
            responses.send(answer)
        except OSError:  # the parent has gone
            return
        except Exception as error:  # noqa: BLE001 - pickling fails before a byte is sent
            responses.send(("error", f"{type(error).__name__}: the result of {target} "
                                     f"cannot be sent back: {error}"))


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    serve(Connection(int(argv[0]), writable=False), Connection(int(argv[1]), readable=False))
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # Without finalization, as seasquirt.cli.entry ends: pythonfmu 0.7's binary can
    # corrupt the heap during interpreter teardown after its FMUs have run.
    os._exit(code)
