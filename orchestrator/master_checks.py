"""What the master checks about the FMUs it steps, where it costs nothing per step.

At wiring: the contract inputs a wildcard connection would feed but the
target's FMU lacks (a foreign controller that does not declare
``state_estimate`` flies blind, silently, otherwise), and the connections of a
base scenario the wiring left out because the FMU lacks their input. At a failure: the
connections that brought the failing instance a non-finite value, and the
non-finite outputs read in the failing step, which no recorded row holds. The
step loop itself never calls this module until an FMU has failed.
"""

from __future__ import annotations

import numpy as np

from .contract import wildcard_gaps

__all__ = ["contract_warnings", "non_finite_inputs", "unrecorded_non_finite"]

# The calls the step loop makes; a failure in any other came from outside a step.
STEP_CALLS = frozenset({"fmi2DoStep"} | {f"fmi2{verb}{type_}" for verb in ("Set", "Get")
                                         for type_ in ("Real", "Integer", "Boolean")})
_INPUT_CALLS = ("fmi2SetReal", "fmi2DoStep")  # an input value can be what the FMU refused


def contract_warnings(scenario, instances: dict, unfed=()) -> list:
    """Per component, the inputs its connections would feed but its FMU lacks.

    Parameters
    ----------
    scenario : Scenario
        Its wildcard connections ``a.* -> b.*``.
    instances : dict
        ``{component name: Instance}`` with their ports.
    unfed : sequence of Connection
        Explicit connections of a base scenario the wiring left out because
        the target's FMU lacks their input (:func:`seasquirt.wiring.wire`).

    Returns
    -------
    list of tuple
        ``(component, message)``: first one per component with a wildcard gap,
        in the order of the scenario's connections, e.g. ``controller_depth
        (PD.fmu) has no input for 2 of the contract inputs estimator_depth.*
        feeds: b1, a1; its law does not see them``; then one per component
        with left-out connections, e.g. ``controller_depth (PD.fmu) has no
        input for the connection plant.depth_measured ->
        controller_depth.measurement of autonomous.toml; it is left out and
        its law does not see it``.
    """
    gaps: dict = {}  # target component -> {source wildcard: [port names]}
    for connection in scenario.connections:
        if not connection.source.endswith(".*"):
            continue
        source = instances[connection.source_component]
        target = instances[connection.target_component]
        missing = [port.name for port in wildcard_gaps(source.ports, target.ports)]
        if missing:
            gaps.setdefault(target.name, {})[connection.source] = missing
    warnings = []
    for component, by_source in gaps.items():
        names = [name for missing in by_source.values() for name in missing]
        warnings.append((component, f"{component} ({instances[component].path.name}) has no "
                                    f"input for {len(names)} of the contract inputs "
                                    f"{' and '.join(by_source)} feeds: {', '.join(names)}; "
                                    "its law does not see them"))
    left_out: dict = {}  # target component -> [connections]
    for connection in unfed:
        left_out.setdefault(connection.target_component, []).append(connection)
    for component, connections in left_out.items():
        listed = "; ".join(f"{c.source} -> {c.target} of {c.origin}" for c in connections)
        plural = len(connections) > 1
        warnings.append((component, f"{component} ({instances[component].path.name}) has no "
                                    f"input for the connection{'s' * plural} {listed}; "
                                    f"{'they are' if plural else 'it is'} left out and its "
                                    f"law does not see {'them' if plural else 'it'}"))
    return warnings


def non_finite_inputs(instance, call: str, t: float) -> tuple:
    """Each connection whose value in ``instance``'s Real input buffer is not finite.

    Called when ``call`` failed: after an ``fmi2SetReal`` or ``fmi2DoStep`` of
    the step loop the buffer holds the values this step handed the instance.

    Returns
    -------
    tuple of str
        ``"controller_depth.control -> plant.thrust_vertical carried nan at t = 12.4 s"``
        per non-finite entry, in buffer order; empty for any other call.
    """
    if call not in _INPUT_CALLS or "Real" not in instance.inputs:
        return ()
    buffer = instance.inputs["Real"][1]
    connections = instance.input_connections["Real"]
    return tuple(f"{connections[k]} carried {float(buffer[k])} at t = {t:g} s"
                 for k in np.flatnonzero(~np.isfinite(buffer)))


def unrecorded_non_finite(failure, plan: list, jacobi: bool) -> int:
    """The non-finite outputs read in the step ``failure`` stopped, which no row records.

    In Gauss-Seidel order the instances before the failing one have stepped and
    read their outputs when it fails, and the step's row is never recorded; in
    Jacobi mode the outputs are read only after every doStep, so only a failure
    among the reads leaves any. The failing instance's own outputs are not
    counted (its call failed, they are undefined).

    Parameters
    ----------
    failure : SimulationError
        Raised by the step loop; ``instance``, ``call`` say where.
    plan : list
        The step plan (:meth:`seasquirt.master.Master._step_plan`), in step order.
    jacobi : bool
        The communication mode of the run.
    """
    if failure.call not in STEP_CALLS or (jacobi and not failure.call.startswith("fmi2Get")):
        return 0
    count = 0
    for instance, *_ in plan:
        if instance.name == failure.instance:
            break
        if "Real" in instance.outputs:
            count += int(np.count_nonzero(~np.isfinite(instance.outputs["Real"][1])))
    return count
