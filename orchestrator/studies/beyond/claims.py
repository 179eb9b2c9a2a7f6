"""How the beyond study's tables write a number and judge a claim."""

from __future__ import annotations

import math

from ..learning_report import format_number, format_percent
from .settings import SHARE_MARGIN

__all__ = ["format_number", "format_percent", "share_error", "verdict", "share_verdict",
           "steps_cell", "claim_rows", "table_lines", "VERDICTS"]

VERDICTS = ("yes", "no change", "no: worse", "no")


def share_error(share: float, count: int) -> str:
    """The binomial sampling error of a share, in percentage points."""
    if not count or not math.isfinite(share):
        return ""
    return f" (+-{100.0 * math.sqrt(share * (1.0 - share) / count):.1f})"


def verdict(better: bool, worse: bool) -> str:
    """"yes" when the claim holds, else whether the measure moved the other way."""
    return "yes" if better else ("no: worse" if worse else "no change")


def share_verdict(before: float, after: float, lower_is_better: bool = False) -> str:
    """:func:`verdict` of a Monte Carlo share that moved by more than SHARE_MARGIN."""
    if lower_is_better:
        return verdict(after < before - SHARE_MARGIN, after > before + SHARE_MARGIN)
    return verdict(after > before + SHARE_MARGIN, after < before - SHARE_MARGIN)


def steps_cell(channel: dict) -> str:
    """'met/steps (share)' of one channel of a campaign row."""
    return (f"{channel['steps_in_spec']}/{channel['steps']} "
            f"({format_percent(channel['step_share'])})")


def claim_rows(claims) -> str:
    """The markdown rows of a claims table from (claim, measured, verdict)."""
    return "\n".join(f"| {claim} | {measured} | {judged} |" for claim, measured, judged in claims)


def table_lines(header, rows) -> list:
    """A markdown table's lines: the ``header`` cells, the rule, one line per row of cells."""
    return (["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            + ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows])
