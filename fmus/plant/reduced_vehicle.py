"""The reduced-order plant: eq. 2.2.2 (depth, T_v) and eq. 6.2.1 (heading, T_p - T_s).

Notes
-----
One call of :meth:`ReducedVehicle.sample_step` advances both channels from
sample k to k+1 with the thrusts held over [k T, (k+1) T):

.. math::

    d(k+1) = d(k) + T w(k) + b_1 (T_v + c),\\quad
    w(k+1) = a_1 w(k) + a_2 w(k)|w(k)| + b_2 (T_v + c)

and the same for yaw [deg] and yaw rate [deg/s] with ``T_p - T_s + hc``. The
thrusts are the ACTUAL ones (static thruster characteristic, no lag: the lag is
continuous-time and has no place in a discrete model); the vertical one carries
the sinusoidal disturbance sampled at k T. Buoyancy events change the depth
bias: ``c_eff = c - dB`` (c = W - B, so more buoyancy lowers c); the cross-flow
torque adds ``torque / Y_T`` lbf of equivalent differential thrust to hc.
Currents and the coupling between the channels are not represented. The
surface is a wall: a negative depth is set to 0 and an upward rate to 0.

References
----------
Clauberg (1991), eqs. 2.2.2, 6.2.1, A3.27.
"""

from ..common.angles import wrap_deg
from ..common.reduced_model import ReducedParameters, reduced_step
from .disturbances import (DisturbanceParameters, buoyancy_change_at,
                           thrust_disturbance_at)
from .thrusters import ThrusterParameters, static_thrust

__all__ = ["ReducedVehicle"]

THRUSTER_LEVER = 0.56  # [ft] Y_T, half the horizontal thrusters' spacing (Table A2.1)


class ReducedVehicle:
    """Both reduced channels; plain Python, usable without FMI.

    Parameters
    ----------
    depth, heading : ReducedParameters
        Eq. 2.2.2 and eq. 6.2.1 parameters (heading in deg units).
    sample_time : float
        [s] T of the model.
    initial_depth, initial_heading : float
        [ft], [deg].
    vertical, port, starboard : ThrusterParameters
    disturbances : DisturbanceParameters
    """

    def __init__(self, depth: ReducedParameters, heading: ReducedParameters,
                 sample_time: float, initial_depth: float = 0.0,
                 initial_heading: float = 0.0,
                 vertical: ThrusterParameters = ThrusterParameters(),
                 port: ThrusterParameters = ThrusterParameters(),
                 starboard: ThrusterParameters = ThrusterParameters(),
                 disturbances: DisturbanceParameters = DisturbanceParameters()):
        self.depth_parameters = depth
        self.heading_parameters = heading
        self.sample_time = sample_time
        self.thrusters = (vertical, port, starboard)
        self.disturbances = disturbances
        self.depth = initial_depth  # [ft]
        self.depth_rate = 0.0  # [ft/s]
        self.yaw = initial_heading  # [deg], unwrapped
        self.yaw_rate = 0.0  # [deg/s]
        self.thrust_actual = (0.0, 0.0, 0.0)  # [lbf] vertical, port, starboard

    def sample_step(self, time: float, thrust_vertical: float, thrust_port: float,
                    thrust_starboard: float) -> None:
        """Advance from sample time ``time`` [s] to time + T with the commands [lbf] held."""
        vertical, port, starboard = self.thrusters
        t_v = static_thrust(thrust_vertical, vertical)
        t_p = static_thrust(thrust_port, port)
        t_s = static_thrust(thrust_starboard, starboard)
        self.thrust_actual = (t_v, t_p, t_s)
        dist = self.disturbances
        depth_bias = -buoyancy_change_at(dist.buoyancy_events, time)
        vertical_force = t_v + thrust_disturbance_at(dist, time) + depth_bias
        self.depth, self.depth_rate = reduced_step(
            self.depth, self.depth_rate, vertical_force, self.depth_parameters,
            self.sample_time)
        if self.depth < 0.0:
            self.depth = 0.0
            self.depth_rate = max(self.depth_rate, 0.0)
        yaw_force = t_p - t_s + dist.yaw_torque / THRUSTER_LEVER
        self.yaw, self.yaw_rate = reduced_step(
            self.yaw, self.yaw_rate, yaw_force, self.heading_parameters, self.sample_time)

    @property
    def heading(self) -> float:
        """[deg] yaw wrapped to (-180, 180]."""
        return wrap_deg(self.yaw)

    def true_outputs(self) -> tuple:
        """As :meth:`SixDofVehicle.true_outputs`: this model is level, still and at
        the origin, so pitch, roll, surge speed, north and east are 0."""
        return (self.depth, self.depth_rate, wrap_deg(self.yaw), self.yaw_rate,
                0.0, 0.0, 0.0, 0.0, 0.0)
