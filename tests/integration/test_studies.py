"""Vehicle studies through the FMUs: one end to end, its table backed by its CSV; every
study in its short mode (the smoke runs that catch a broken study before `make studies`)."""

import re
from pathlib import Path

import numpy as np
import pytest

from seasquirt.results import read_csv
from seasquirt.studies import STUDIES, run_study, write_replication
from seasquirt.studies.safety_net_limits import TABLE_6_1
from seasquirt.studies.common import HOLDS, read_columns

pytestmark = pytest.mark.integration


def test_safety_net_limits_study_rows_are_backed_by_its_csv(built_fmus, tmp_path):
    fmu_dir = Path(next(iter(built_fmus.values()))).parent
    out, docs = tmp_path / "out", tmp_path / "docs"
    name, wall, holds = run_study("safety-net-limits", out, docs, fmu_dir=fmu_dir)
    data = out / name
    claims = read_columns(data / f"{name}-claims.csv")
    values = dict(zip(claims["key"], claims["value"]))
    table = read_columns(data / f"{name}-table-6-1.csv")
    assert table["limit [deg]"] == [row[2] for row in TABLE_6_1] + [18.0]
    for limit, share, error in zip(table["limit [deg]"], table["robust_share"],
                                   table["mean_abs_error [deg]"]):
        # recompute from the segment's own time series
        result = read_csv(data / f"{name}-limit-{limit:g}.csv")
        robust = result["controller_heading.robust_active"] > 0.5
        heading_error = np.mod(result["plant.heading"] - result["mission.heading_command"]
                               + 180.0, 360.0) - 180.0
        assert share == pytest.approx(np.mean(robust))
        assert error == pytest.approx(np.mean(np.abs(heading_error)))
        assert values[f"share_{str(limit).replace('.', '_')}"] == pytest.approx(share)
    robust_only = read_csv(data / f"{name}-robust-only.csv")
    steady = (robust_only.time >= 25.0 - 1e-9) & (robust_only.time < 35.0 - 1e-9)
    assert values["robust_error"] == pytest.approx(np.mean(
        robust_only["plant.heading"][steady] - robust_only["mission.heading_command"][steady]))
    # a 0.05 deg envelope is never kept by the fixed-gain law: the robust law acts throughout
    assert values["share_0_05"] > 0.9
    # the document shows exactly the measured text of the claims CSV, with its verdict
    text = write_replication(out, docs).read_text()
    for measured, verdict in zip(claims["measured"], claims["holds"]):
        assert f"{measured.replace('|', chr(92) + '|')} | **{verdict}** |" in text
    assert (docs / "figures" / f"{name}-fig6-13.png").exists()
    assert len(holds) == 4


# -- every study's short mode ---------------------------------------------------------------
REPLICATION = Path(__file__).resolve().parents[2] / "docs" / "replication.md"
SHORT_STOP = 60.0  # [s] the longest run of any study's short mode


def _documented(name):
    """Figures, data files and claim count of study ``name`` in docs/replication.md."""
    text = REPLICATION.read_text().split(f'<a id="{name}"></a>', 1)[1].split("<a id=", 1)[0]
    figures = re.findall(r"!\[[^\]]*\]\(figures/([^)]+\.png)\)", text)
    data = re.findall(r"`([^`]+\.csv)`", text.split("Data (in ", 1)[1].split("\n", 1)[0])
    claims = [line for line in text.splitlines() if line.startswith("| ") and "| **" in line]
    return figures, data, len(claims)


@pytest.mark.parametrize("name", list(STUDIES))
def test_short_mode_writes_the_documented_table_data_and_figures(name, built_fmus, tmp_path):
    """A smoke run: the study completes in its short mode and writes every figure and data
    file, and as many claims, as its section of docs/replication.md shows for the full run.
    The numbers of a short run mean nothing and are not checked."""
    fmu_dir = Path(next(iter(built_fmus.values()))).parent
    out, docs = tmp_path / "out", tmp_path / "docs"
    _, _, holds = run_study(name, out, docs, fmu_dir=fmu_dir, quick=True)
    figures, data, claim_count = _documented(name)
    assert len(holds) == claim_count and set(holds) <= set(HOLDS)
    for figure in figures:
        assert (docs / "figures" / figure).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", figure
    written = {p.name for p in (out / name).glob("*.csv")}
    # every documented file, but of the seed replicates only the first (one seed when short)
    assert {d for d in data if not re.search(r"seed[2-9]", d)} <= written <= set(data)
    for path in (out / name).glob("*.csv"):
        columns = read_columns(path)
        assert columns and all(len(column) >= 1 for column in columns.values()), path.name
        if any(key.startswith("plant.") for key in columns):
            # a run's time series (a result CSV): short, as the mode promises
            assert columns["time [s]"][-1] < SHORT_STOP, path.name
    section = (out / name / f"{name}-section.md").read_text()
    assert section.count("| **") == claim_count
