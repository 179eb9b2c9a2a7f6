"""The supervisor's rare overwrites of the estimates: the corruption test and an FBI correction.

Functions of :class:`.supervisor.EstimatorSupervisor`, kept out of its sample,
which calls them only when one happens (once per run, a few times per mission).
"""

import numpy as np

__all__ = ["corrupt_estimates", "apply_buoyancy_correction"]


def corrupt_estimates(supervisor, n: int) -> None:
    """Section 6.2.2: overwrite the estimates (and reset P to P0) at corruption_time."""
    before = supervisor.parameters
    supervisor.identifier.set_parameters(np.asarray(supervisor.config.corruption_parameters), n)
    supervisor.identifier.reset_covariance(n, "estimates corrupted (corruption_time)")
    supervisor.corruptions += 1
    # the corrupted b2 is the new reference of the b2 floor
    supervisor._b2_window_start = supervisor.parameters[3]
    if supervisor.config.corruption_restarts_fbi:
        supervisor.fbi.clear()
    supervisor.messages.append(("info", f"t = {n * supervisor.T:.1f} s: estimates corrupted "
                                        f"{tuple(round(v, 5) for v in before)} -> "
                                        f"{supervisor.parameters} (corruption_time), "
                                        "P reset to P0"))


def apply_buoyancy_correction(supervisor, n: int, adapting: bool, c_new: float) -> None:
    """Make c say the FBI window's ``c_new`` at sample ``n``, restart the average, log it."""
    identifier, fbi, gate, config = (supervisor.identifier, supervisor.fbi, supervisor.gate,
                                     supervisor.config)
    c_old = float(identifier.theta[4])
    e_old = identifier.forward_error
    identifier.set_buoyancy(c_new, n, forward=fbi.last_regime == 1)
    supervisor.fbi_times.append(n * supervisor.T)
    # The controller's -c feedforward steps with c: a transient like a
    # command step's, so the residual average restarts (settle rule).
    gate.restart_average(n)
    restart = ""
    if config.fbi_restarts_adaptation:
        gate.force_adaptation(n + 1)
        restart = f"; adaptation (re)started for {config.hold_time:g} s"
    supervisor.messages.append(
        ("info", f"fast buoyancy identification at t = {n * supervisor.T:.1f} s: "
                 f"c {c_old:.3f} -> {float(identifier.theta[4]):.3f} lbf"
                 + (f", e_f {e_old:.3f} -> {identifier.forward_error:.3f} lbf"
                    if identifier.forward_error != e_old else "")
                 + f" (delivered-thrust average {fbi.last_average:.3f} lbf, "
                 f"{'adapting' if adapting else 'parameters frozen'}){restart}"))
