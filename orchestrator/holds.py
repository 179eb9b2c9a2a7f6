"""A signal's spread in the holds: the parts of a run where the command has settled.

The depth laws' thrust smoothness is judged in the holds, leaving out the
transient after each command change (:data:`HOLD_SETTLE` s of it), so a
standard deviation over the whole late run, step transients included, is not
the measure the design target (delivered thrust std in the holds < 0.3 lbf)
speaks of. :func:`holds_std` is that measure; :mod:`seasquirt.metrics` puts it
in the learning study's columns.
"""

from __future__ import annotations

import math

import numpy as np

from .step_response import command_steps

__all__ = ["HOLD_SETTLE", "holds_std"]

HOLD_SETTLE = 10.0  # [s] after each command change left out of the holds
_TIME_TOLERANCE = 1e-9  # [s] sample times are multiples of T: 200.0 + 10.0 read as 209.99...


def holds_std(time, signal, command, *, after, settle=HOLD_SETTLE):
    r"""Standard deviation of ``signal`` within the holds, pooled over them.

    A hold is the stretch between two changes of ``command``. Its counted
    samples are those at ``time >= after`` more than ``settle`` s after the
    hold's start: the last command change, or the first sample of the run
    before any change (the loop's own start is a transient too).

    Parameters
    ----------
    time, signal, command : array_like
        Samples at the communication points: e.g. the delivered vertical
        thrust [lbf] and the depth command [ft].
    after : float
        Start [s] of the late part of the run; samples before it never count.
    settle : float
        [s] after each command change that is left out.

    Returns
    -------
    float
        The pooled standard deviation (see Notes), in the signal's unit; NaN
        if no sample counts.

    Notes
    -----
    Each hold's deviations are taken around that hold's own mean, so the
    different trims of holds at different depths do not count as spread:
    with holds :math:`h = 1..H`, counted samples :math:`x_{h,k}`,
    :math:`k = 1..n_h`, hold means :math:`\bar x_h` and
    :math:`N = \sum_h n_h`,

    .. math::

        \sigma_{holds} = \sqrt{\frac{1}{N} \sum_{h=1}^{H} \sum_{k=1}^{n_h}
        (x_{h,k} - \bar x_h)^2}

    the root of the mean squared deviation from the hold's mean (population,
    as :func:`seasquirt.metrics.late_std`). A sinusoid of amplitude A in
    every hold gives A / sqrt(2) whatever the hold's trim.
    """
    time = np.asarray(time, dtype=float)
    values = np.asarray(signal, dtype=float)
    if not time.size:
        return math.nan
    changes = [index for index, _, _ in command_steps(time, command)]
    starts = np.array([0] + changes)
    # Per sample, the hold it belongs to: the index of the last change at or before it.
    hold = np.searchsorted(starts, np.arange(time.size), side="right") - 1
    since_change = time - time[starts[hold]]
    counted = (time >= after) & (since_change > settle + _TIME_TOLERANCE)
    if not np.any(counted):
        return math.nan
    squares = 0.0
    for label in np.unique(hold[counted]):
        samples = values[counted & (hold == label)]
        squares += float(np.sum((samples - np.mean(samples)) ** 2))
    return math.sqrt(squares / np.count_nonzero(counted))
