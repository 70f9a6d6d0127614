"""What several test modules share (plain helpers, not tests): the study's proof-mass plant,
a small four-actuator scenario text, and a registry that forgets test-only actuator types."""

import json
from contextlib import contextmanager

from flexdamp.actuators import Actuator, DCMotor, ProofMass
from flexdamp.control import lqr
from flexdamp.plant import assemble, modal_initial_state
from flexdamp.structure import Beam

MOTOR = DCMotor(0.4237, 0.4237, 2.3)  # the study's K_T, K_B and the assumed R_a (default.toml)


def study_proof_masses(n_elements=4):
    """Three proof masses at nodes 2-4 of the 4-element Mini-Mast, the study's LQR, modes 1-8 start."""
    p = assemble(Beam(20.16, 1.339e7, 34.3, n_elements), [ProofMass(k, MOTOR) for k in (2, 3, 4)])
    return p, lqr(p.A, p.B, 1e4, 1.0), modal_initial_state(p, "1,2,3,4,5,6,7,8")


def scenario_text(t_max: float, initials: list[str]) -> str:
    """A 2-element scenario with all four actuators (fast runs)."""
    return f"""
[beam]
n_elements = 2
[simulation]
t_max = {t_max}
out_dt = 0.05
[study]
initials = {json.dumps(initials)}
[[study.cases]]
actuator = "proof_mass"
nodes = [1, 2]
[[study.cases]]
actuator = "reaction_wheel"
nodes = [1, 2]
[[study.cases]]
actuator = "planar_truss"
[[study.cases]]
actuator = "planar_truss_proof_mass"
"""


SMALL = scenario_text(0.5, ["mode1", "all"])
TINY = scenario_text(0.3, ["mode1", "mode2", "mode3", "all"])


@contextmanager
def restored_registry():
    """Actuator types defined inside the block are registered only until it ends."""
    saved = dict(Actuator.registry)
    try:
        yield
    finally:
        Actuator.registry.clear()
        Actuator.registry.update(saved)


def assert_columns_file(csv):
    """The convention every CSV a command writes keeps: ``<stem>_columns.csv`` beside it lists exactly its
    columns, in its order, each described (none left to ``columns_frame``'s catch-all) with its unit, which
    is empty only for a text or true/false column (``-``: dimensionless). Returns the columns file by column."""
    from pathlib import Path

    import pandas as pd

    csv = Path(csv)
    table = pd.read_csv(csv)
    cols = pd.read_csv(csv.with_name(f"{csv.stem}_columns.csv"), keep_default_na=False)
    assert list(cols.columns) == ["column", "unit", "description"], csv.name
    assert list(cols["column"]) == list(table.columns), csv.name
    assert cols["description"].str.len().all(), csv.name
    assert not cols["description"].str.startswith("a scenario parameter").any(), csv.name
    from flexdamp.study.cases import COLUMNS

    for c, unit in zip(cols["column"], cols["unit"]):
        assert c not in COLUMNS or unit == COLUMNS[c][0], (csv.name, c, unit)  # a shared name keeps its unit
        if table[c].notna().any():  # an empty column's type says nothing
            text = pd.api.types.is_bool_dtype(table[c]) or not pd.api.types.is_numeric_dtype(table[c])
            assert (unit == "") == text, (csv.name, c, repr(unit), table[c].dtype)
    return cols.set_index("column")
