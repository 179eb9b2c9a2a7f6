"""``on_step`` hooks of :meth:`seasquirt.master.Master.run`: one of several, and progress lines."""

from __future__ import annotations

__all__ = ["chain_hooks", "progress_hook"]


def chain_hooks(*hooks):
    """One ``on_step`` hook of several (None entries left out), called in the given order.

    Every hook is called after every step, even after one of them asked to stop,
    so a progress line still shows the step the run stopped at; the chain asks
    to stop (returns False) when any of them did.

    Parameters
    ----------
    *hooks : callable or None
        ``hook(done, time)`` as :meth:`Master.run` calls ``on_step``.

    Returns
    -------
    callable or None
        None when no hook is left, so the loop skips the call altogether.
    """
    active = tuple(hook for hook in hooks if hook is not None)
    if not active:
        return None
    if len(active) == 1:
        return active[0]

    def on_step(done, time):
        stop = False
        for hook in active:
            stop |= hook(done, time) is False
        return False if stop else None
    return on_step


def progress_hook(progress, total: int):
    """``progress(done, total)``, the terminal's progress callback, as an ``on_step`` hook.

    Returns None without ``progress``; the hook never asks to stop.
    """
    if progress is None:
        return None

    def on_step(done, time):
        progress(done, total)
    return on_step
