"""The identified thrust map: commanded thrust -> delivered thrust, and its inverse.

The Sea Squirt's thruster driver jumps over the propeller's dead zone to an
experimentally found set point (Fig. 2.3). When that set point is off by e
(Section 6.1.1: 1.8 lbf on the vertical thruster) the thruster delivers

.. math::

    F(u) = \\begin{cases} \\max(u - e_f, 0) & u > 0 \\\\
                         0 & u = 0 \\\\
                         \\min(u + e_r, 0) & u < 0 \\end{cases}

for a command u [lbf]: a positive error is a deficit that also acts as a
command dead band [0, e_f] (the plant's ``thrusters.static_thrust`` is this
map before saturation and battery scaling). The estimator identifies e_f from
commands and measurements only and models the vehicle with F(u) in place of
u (eq. 2.2.2 with the thruster in the identified model, as Section 7.2
suggests); every controller computes the thrust its law wants and commands
:func:`thrust_command` of it, so the delivered thrust follows the law instead
of dithering across the dead band. Both FMUs call these functions, so the map
and its inverse cannot drift apart.
"""

__all__ = ["delivered_thrust", "thrust_command", "forward_active", "SETPOINT_ERROR_LIMIT"]

SETPOINT_ERROR_LIMIT = 20.0  # [lbf] largest set-point error magnitude a port accepts (the plant's range)


def delivered_thrust(command: float, forward_error: float, reverse_error: float) -> float:
    """Thrust [lbf] delivered for ``command`` [lbf] by a thruster with these set-point errors.

    Examples
    --------
    >>> delivered_thrust(2.05, 1.8, 0.0)   # the hold of Section 6.1.1
    0.25
    >>> delivered_thrust(1.0, 1.8, 0.0)    # inside the dead band
    0.0
    >>> delivered_thrust(-0.5, 1.8, 0.0)
    -0.5
    """
    if command > 0.0:
        thrust = command - forward_error
        return thrust if thrust > 0.0 else 0.0
    if command < 0.0:
        thrust = command + reverse_error
        return thrust if thrust < 0.0 else 0.0
    return 0.0


def forward_active(command: float, forward_error: float) -> bool:
    """True when ``command`` is past the forward dead band: dF/de_f = -1 there, else 0."""
    return command > 0.0 and command > forward_error


def thrust_command(thrust: float, forward_error: float, reverse_error: float) -> float:
    """The command [lbf] that delivers ``thrust`` [lbf]: the inverse of :func:`delivered_thrust`.

    A thrust the thruster cannot deliver with a command of the same sign
    (smaller than the jump a negative error gives) is commanded as 0.

    Examples
    --------
    >>> round(thrust_command(0.25, 1.8, 0.0), 12)
    2.05
    >>> thrust_command(-0.5, 1.8, 0.0)
    -0.5
    >>> thrust_command(0.0, 1.8, 0.0)
    0.0
    """
    if thrust > 0.0:
        command = thrust + forward_error
        return command if command > 0.0 else 0.0
    if thrust < 0.0:
        command = thrust - reverse_error
        return command if command < 0.0 else 0.0
    return 0.0
