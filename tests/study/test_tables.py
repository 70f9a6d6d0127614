"""Terminal tables: a number is never cut short, whatever the terminal's width."""

import io

import pandas as pd
import pytest
from rich.console import Console

from flexdamp.study.tables import compare_table, fmt


def _rows() -> pd.DataFrame:
    # the widest numbers of the default study (the wheel's J from mode 1), a saturated time of 0.11 ms
    rows = []
    for kind in ("proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass"):
        rows.append({"actuator": kind, "controller": "lqr", "initial": "mode1", "J": 1020022.4, "J_table1": 530000.0,
                     "J_ratio": 1.9245, "J_P_abs": 168.2, "J_P_table1": 95.0, "J_P_abs_ratio": 1.77,
                     "J_D": 12738.1, "J_D_table1": 2630.0, "J_D_ratio": 4.84, "saturated_time": 1.1e-4})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("width", [56, 72, 80, 100])
def test_compare_table_fits_without_cutting_a_number(width):
    buf = io.StringIO()
    Console(file=buf, width=width).print(compare_table(_rows(), width=width))
    text = buf.getvalue()
    words = " ".join(text.split())
    assert "…" not in text and max(len(line) for line in text.splitlines()) <= width
    table1 = "T1's values" not in words  # left out only below the ratios, and said
    for v in (1020022.4, 168.2, 12738.1) + ((530000.0, 95.0, 2630.0) if table1 else ()):
        assert fmt(v) in text
    assert table1 == (width >= 72)
    assert fmt(1020022.4) in text and "1.10e-04" in text  # not '0.00': it did saturate
    ratios = "1.9" in text
    assert ratios == (width >= 100)  # the ratios go first when the table does not fit, and the caption says so
    assert ("left out at this width: the ratios to T1" in words) == (not ratios)


def test_the_run_tables_units_are_the_columns_files(small_toml):
    # every row of simulate's table carries the unit study.cases.COLUMNS gives its column (one definition)
    from flexdamp.cli.core import run_row
    from flexdamp.scenario import load_scenario
    from flexdamp.study.cases import COLUMNS, run_case
    from flexdamp.study.tables import run_table

    res = run_case(load_scenario(small_toml), "proof_mass", [1, 2], "mode1", t_max=0.2)
    console = Console(width=200, record=True)
    console.print(run_table(run_row(res), "run"))
    units = {}
    for line in console.export_text().splitlines():
        cells = [c.strip() for c in line.strip("│ ").split("│")]
        if len(cells) == 3:
            units[cells[0]] = cells[2]
    assert units["J_D (integral of system energy)"] == COLUMNS["J_D"][0] == "J s"
    assert units["peak current (any motor)"] == COLUMNS["peak_current"][0] == "A"
    assert units["J (LQR cost, applied voltages)"] == COLUMNS["J"][0]
    assert units["Riccati residual (relative)"] == COLUMNS["riccati_residual"][0] == "-"
