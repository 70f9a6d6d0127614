"""The README's Python example runs as printed, and what it prints is checked against a second method.

The example is read from README.md (its one ``python`` block), not copied here: a change of the API
that breaks it fails this test. Its names are then checked: the exact run's energy audit closes,
its J is not below the unsaturated optimum ``x0' S x0 / 2`` (the saturated loop cannot beat the
LQR's cost), and the RK2 run it makes agrees with an exact run over the same second.
"""

import re
from pathlib import Path

import numpy as np
import pandas as pd

from flexdamp.simulate import simulate

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```$", README.read_text(encoding="utf-8"), re.S | re.M)


def test_readme_python_example_runs_and_its_numbers_hold(tmp_path, monkeypatch, capsys):
    blocks = _python_blocks()
    assert len(blocks) == 1, "the README has one Python example; test each one if it gains more"
    monkeypatch.chdir(tmp_path)  # it writes run.csv
    ns: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), ns)
    printed = capsys.readouterr().out
    assert "Indices(" in printed and "energy_tolerance" in printed

    plant, design, run, rk2 = ns["plant"], ns["design"], ns["run"], ns["rk2"]
    x0 = ns["modal_initial_state"](plant, "mode1")
    assert abs(run.energy_audit) < 1e-8
    assert design.residual < 1e-8
    assert run.indices.J >= 0.5 * x0 @ design.S @ x0 * (1 - 1e-9)
    assert run.saturated_time_any > 0  # the example shows the voltage limit at work

    table = pd.read_csv(tmp_path / "run.csv")
    assert len(table) == len(run.t) and np.isclose(table["t"].iloc[-1], run.t_end)

    # RK2 at 50 us against the exact engine, both to t_max = 1 s (measured: 1e-8, 2e-11, 3e-7 apart)
    exact = simulate(plant, design, x0, t_max=1.0)
    for name in ("J", "J_D", "J_P_net"):
        a, b = getattr(rk2.indices, name), getattr(exact.indices, name)
        assert abs(a - b) <= 1e-5 * abs(b), (name, a, b)
