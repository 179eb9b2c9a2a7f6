"""A vehicle study end to end through the FMUs: its table rows are backed by its CSV."""

from pathlib import Path

import numpy as np
import pytest

from seasquirt.results import read_csv
from seasquirt.studies import run_study, write_replication
from seasquirt.studies.chapter6 import TABLE_6_1
from seasquirt.studies.common import read_columns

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
