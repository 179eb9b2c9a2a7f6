"""Signal faults: dropout, stuck, bias and noise bursts inside a time window.

A :class:`FaultInjector` sits on one connection (a sensor reading on its way to
the estimator, or a thrust command on its way to the plant) and transforms the
value sampled at sample N, ``x(N)``, into the value passed on, ``y(N)``.
Everything it needs lives in its attributes (the held value, the random
generator), so pickling it captures its complete state.

Notes
-----
With the window ``start_time <= t_N < end_time`` (``t_N = N T`` from the
integer sample counter) and outside it ``y(N) = x(N)``, inside it:

- ``none``:        y(N) = x(N)
- ``dropout``:     y(N) = x(last sample before the window) if ``dropout_hold``,
                   else ``dropout_value`` (a dead sensor reporting 0, a thruster
                   that fails and delivers nothing)
- ``stuck``:       y(N) = ``stuck_value`` if ``stuck_at_value``, else the value
                   frozen at the first sample inside the window
- ``bias``:        y(N) = x(N) + ``bias``
- ``noise_burst``: y(N) = x(N) + ``noise_std`` * n(N), n ~ N(0, 1) from
                   ``numpy.random.default_rng(seed)``; one draw per sample in the
                   window, so the stream is the same whatever the host's step.

With ``wrap`` the output is wrapped to (-180, 180] deg (compass readings).
"""

from dataclasses import dataclass
import math

import numpy as np

from ..common.angles import wrap_deg

__all__ = ["FaultSettings", "FaultInjector", "MODES"]

MODES = ("none", "dropout", "stuck", "bias", "noise_burst")


@dataclass(frozen=True)
class FaultSettings:
    """The fault's parameters (see the module Notes)."""

    mode: str = "none"
    start_time: float = 0.0  # [s] first instant of the window
    end_time: float = 1e9  # [s] first instant after the window
    dropout_hold: bool = True  # dropout: hold the last good value (else report dropout_value)
    dropout_value: float = 0.0  # [signal unit] reported by a dead sensor or a failed thruster
    stuck_at_value: bool = False  # stuck: at stuck_value (else frozen at the window's first sample)
    stuck_value: float = 0.0  # [signal unit]
    bias: float = 0.0  # [signal unit]
    noise_std: float = 0.0  # [signal unit] standard deviation of the burst
    seed: int = 0
    wrap: bool = False  # wrap the output to (-180, 180] deg

    def validate(self):
        """Raise ValueError naming the first bad parameter and its value."""
        if self.mode not in MODES:
            raise ValueError(f"parameter mode = {self.mode!r} is not one of {list(MODES)}")
        for name in ("start_time", "end_time", "dropout_value", "stuck_value", "bias",
                     "noise_std"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"parameter {name} = {value!r} is not finite")
        if self.start_time < 0.0:
            raise ValueError(f"parameter start_time = {self.start_time!r} must be >= 0")
        if self.end_time <= self.start_time:
            raise ValueError(f"parameter end_time = {self.end_time!r} must exceed "
                             f"start_time = {self.start_time!r}")
        if self.noise_std < 0.0:
            raise ValueError(f"parameter noise_std = {self.noise_std!r} must be >= 0")
        if self.seed < 0:
            raise ValueError(f"parameter seed = {self.seed!r} must be >= 0")


class FaultInjector:
    """Apply one :class:`FaultSettings` fault to a sampled signal."""

    def __init__(self, settings: FaultSettings):
        settings.validate()
        self.settings = settings
        self.rng = np.random.default_rng(settings.seed)
        self.last_good = 0.0  # [signal unit] last value passed on before the window
        self.frozen = None  # stuck: value frozen at the window's first sample
        self.seen_sample = False

    def active(self, time: float) -> bool:
        """Whether the sample instant ``time`` [s] lies in the fault window."""
        s = self.settings
        return s.mode != "none" and s.start_time <= time < s.end_time

    def apply(self, time: float, value: float) -> float:
        """The value passed on for input ``value`` sampled at ``time`` [s]."""
        s = self.settings
        if not self.seen_sample:
            self.last_good = value  # a dropout from t = 0 holds the first reading
            self.seen_sample = True
        if not self.active(time):
            self.last_good = value
            self.frozen = None
            output = value
        elif s.mode == "dropout":
            output = self.last_good if s.dropout_hold else s.dropout_value
        elif s.mode == "stuck":
            if self.frozen is None:
                self.frozen = s.stuck_value if s.stuck_at_value else value
            output = self.frozen
        elif s.mode == "bias":
            output = value + s.bias
        else:  # noise_burst
            output = value + s.noise_std * float(self.rng.standard_normal())
        return wrap_deg(output) if s.wrap else output
