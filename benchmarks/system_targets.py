"""The speed targets: each a ratio of two measurements of the same bench_system run.

Absolute speeds are not targets: this machine's speed varies twofold between days.
A ratio of CPU work is given twice: from callgrind's instruction counts (the same on
any load; the judge) and from CPU time (interleaved rounds, best kept) beside it.
The campaign's efficiency is a ratio of wall-clock throughputs, so the load it was
measured under is part of the result.
"""

from __future__ import annotations

PLANT_COMPILED_OVER_PYTHON = 0.25  # [-] plant doStep, compiled core over Python core, at most
SIX_FMUS_OVER_FLOOR = 2.5  # [-] six FMUs over the do-nothing FMUs under plain fmpy, at most
MASTER_SPEEDUP = 1.8  # [-] default mission, Python core over compiled core, at least
CAMPAIGN_EFFICIENCY = 0.85  # [-] 2 workers' throughput over twice one worker's, at least
NOT_BUILT = "compiled core not built (the plant FMU has no compiled_core parameter)"


def _ratio(instructions: dict | None, key: str):
    if not instructions or "ratios" not in instructions:
        return None
    return instructions["ratios"].get(key)


def _row(target: float, at_most: bool, instructions, cpu_time, note: str = "") -> dict:
    """One target: its bound, both measurements, and whether each meets it (None: not
    measured); ``met`` when every measurement there is meets it."""
    def meets(value):
        return None if value is None else (value <= target if at_most else value >= target)

    met = {"instructions": meets(instructions), "cpu_time": meets(cpu_time)}
    measured = [m for m in met.values() if m is not None]
    return {"target": target, "bound": "at most" if at_most else "at least",
            "instructions": instructions, "cpu_time": cpu_time,
            "met_by": met, "met": all(measured) if measured else None, "note": note}


def _ceiling_note(ratios: dict, compiled: bool) -> str:
    """The CPU-time ceiling of the mission's speed-up: a plant that cost nothing."""
    if not compiled:
        return NOT_BUILT
    ceiling = ratios.get("master_python_core_over_free_plant")
    return "" if ceiling is None else (
        f"CPU-time ceiling with a plant of no cost at all: {ceiling:.2f} (the estimators, "
        "the laws and the FMI calls stay)")


def speed_targets(measured: dict) -> dict:
    """The targets from bench_system's measurements (``measure``'s dict).

    Returns
    -------
    dict
        name -> :func:`_row`'s dict; ``missions_per_minute`` and
        ``learning_1000_minutes`` are reported, not targets (``target`` None).
    """
    ratios, instructions = measured["ratios"], measured["instructions"]
    why_no_count = "" if instructions is None or "ratios" in instructions else \
        f"no instruction counts: {instructions.get('unavailable') or instructions.get('failed')}"
    compiled = measured["compiled_core"]
    plant = measured["plant_cores"]
    targets = {
        "plant doStep: compiled core over Python core": _row(
            PLANT_COMPILED_OVER_PYTHON, True,
            _ratio(instructions, "plant_doStep_compiled_over_python"),
            plant["compiled_over_python"] if plant else None,
            "" if compiled else NOT_BUILT),
        "six FMUs over the do-nothing FMUs, plain fmpy master": _row(
            SIX_FMUS_OVER_FLOOR, True, _ratio(instructions, "fmpy_master_over_its_floor"),
            ratios["fmpy_master_over_its_floor"],
            "the plant's default core" + ("" if compiled else f"; {NOT_BUILT}")),
        "default mission, project master: Python core over compiled core": _row(
            MASTER_SPEEDUP, False, _ratio(instructions, "master_python_core_over_compiled"),
            ratios.get("master_python_core_over_compiled"), _ceiling_note(ratios, compiled)),
    }
    campaign = measured.get("campaign")
    if campaign:
        share = campaign["breakdown_2_workers"]["other processes on the machine"]
        targets[f"campaign of {campaign['missions']} missions: 2 workers over twice 1"] = {
            **_row(CAMPAIGN_EFFICIENCY, False, None, None,
                   f"wall-clock throughput; other processes took {share:.0%} of the cores "
                   "while 2 workers flew"),
            "wall": campaign["parallel_efficiency"],
            "met_by": {"wall": campaign["parallel_efficiency"] >= CAMPAIGN_EFFICIENCY},
            "met": campaign["parallel_efficiency"] >= CAMPAIGN_EFFICIENCY}
        targets["learning missions per minute, 2 workers (reported)"] = {
            "target": None, "wall": campaign["missions_per_minute_2_workers"],
            "note": f"1000 learning missions: {campaign['learning_1000_estimate_min']:.1f} min, "
                    f"estimated from the {campaign['missions']}-mission campaign"}
    if why_no_count:
        for row in targets.values():
            if "instructions" in row:
                row["note"] = "; ".join(n for n in (row["note"], why_no_count) if n)
    return targets
