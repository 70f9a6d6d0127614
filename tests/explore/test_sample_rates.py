"""The sample-rate table (``flexdamp rates``): the sampled loop's margin against the analytic scalar loop and
the continuous limit, the lowest-safe-rate rule, and the command end to end."""

import math

import numpy as np
import pandas as pd
import pytest

from flexdamp.cli import main
from flexdamp.explore.sampling import lowest_safe_rate, sample_rate_table
from flexdamp.scenario import load_scenario
from flexdamp.simulate.sampled import sampled_margin


@pytest.mark.parametrize("delay", [False, True])
def test_sampled_margin_of_a_scalar_loop_is_the_analytic_one(delay):
    a, b, k, f = 0.7, 2.0, 3.0, 40.0  # x' = a x + b V, V = -k x: stable continuous (a - b k = -5.3)
    h = 1 / f
    phi, gam = math.exp(a * h), (math.exp(a * h) - 1) * b / a
    if delay:  # z = [x; V]: x+ = phi x + gam V, V+ = -k x
        rho = max(abs(np.roots([1.0, -phi, gam * k])))
    else:
        rho = abs(phi - gam * k)
    got = sampled_margin(np.array([[a]]), np.array([[b]]), np.array([[k]]), f, delay)
    assert got == pytest.approx(-math.log(rho) * f, rel=1e-12)


def test_sampled_margin_tends_to_the_continuous_one():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((4, 4)) - 3 * np.eye(4)
    B = rng.standard_normal((4, 1))
    K = rng.standard_normal((1, 4))
    cont = -np.max(np.linalg.eigvals(A - B @ K).real)
    assert sampled_margin(A, B, K, 1e5) == pytest.approx(cont, rel=1e-4)
    assert abs(sampled_margin(A, B, K, 1e5) - cont) < abs(sampled_margin(A, B, K, 1e3) - cont)


def test_lowest_safe_rate_is_the_lowest_of_an_unbroken_run_from_the_top():
    t = pd.DataFrame({"actuator": ["a"] * 5 + ["b"] * 3,
                      "rate_hz": [np.inf, 1000.0, 100.0, 50.0, 20.0, np.inf, 1000.0, 100.0],
                      "J_D_vs_continuous": [1.0, 1.01, 1.2, 1.05, 1.5, 1.0, 1.3, 1.0]})
    # a: 100 Hz breaks the run, so 50 Hz (back within 10 %) does not count; b: not even the highest rate
    assert lowest_safe_rate(t, 0.10) == {"a": 1000.0, "b": None}
    assert lowest_safe_rate(t, 0.25) == {"a": 50.0, "b": None}


@pytest.mark.slow
def test_rates_command_end_to_end(tmp_path, capsys, small_toml):
    rc = main(["rates", "-s", str(small_toml), "-a", "proof_mass", "--rates", "2000,20", "-o", str(tmp_path), "-q"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    df = pd.read_csv(tmp_path / "rates.csv")
    assert {"actuator", "rate_hz", "J", "J_P_abs", "J_D", "J_vs_continuous", "J_P_abs_vs_continuous", "J_D_vs_continuous", "stability_margin",
            "complete", "notes"} <= set(df.columns)
    fast = df[df["rate_hz"] == 2000].iloc[0]
    assert bool(fast["complete"]) and abs(fast["J_D_vs_continuous"] - 1) < 1e-3  # fast sampling -> the continuous loop
    cont = df[np.isinf(df["rate_hz"])].iloc[0]
    assert fast["stability_margin"] == pytest.approx(cont["stability_margin"], rel=1e-2)
    slow = df[df["rate_hz"] == 20].iloc[0]
    assert slow["stability_margin"] < 0 and "unstable" in slow["notes"]  # the proof mass's loop at 20 Hz (small model)
    assert df["J_P_abs_complete"].dtype == bool and not slow["J_P_abs_complete"]  # no indices: not exact (was NaN)
    assert "2000 Hz" in out and (tmp_path / "rates.png").read_bytes()[:4] == b"\x89PNG"
    cols = pd.read_csv(tmp_path / "rates_columns.csv", keep_default_na=False).set_index("column")
    assert list(cols.index) == list(df.columns)  # every column described, in the CSV's order
    assert "a scenario parameter" not in " ".join(cols["description"])  # none fell through to the catch-all
    assert cols.loc["stability_margin", "unit"] == "1/s" and cols.loc["rate_hz", "unit"] == "Hz"
    assert "continuous" in cols.loc["J_D_vs_continuous", "description"]


def test_rates_when_every_rate_is_unstable(tmp_path, capsys, small_toml):
    # no line to draw: the table says so, the figure still has its axes (was: "Data cannot be log-scaled")
    rc = main(["rates", "-s", str(small_toml), "-a", "proof_mass", "--rates", "20", "-o", str(tmp_path), "-q",
               "--t-max", "0.5"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "unstable" in out and (tmp_path / "rates.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, field", [(["--rates", "0"], "rates:"), (["--rates", "x"], "rates:"),
                                         (["--tolerance", "1.5"], "tolerance:"), (["-a", "magnet"], "actuator:"),
                                         (["--initial", "mode9"], "initial:")])
def test_rates_bad_input_is_one_line(tmp_path, capsys, args, field):
    rc = main(["rates", "-o", str(tmp_path), "-q", *args])
    _, err = capsys.readouterr()
    assert rc == 2 and err.strip().count("\n") == 0 and field in err


def test_a_rate_rows_absolute_energy_is_marked_a_lower_bound_where_the_run_left_energy():
    """The wheel from mode 1 keeps most of E0 after 5 s: J and J_D exact (the tail), J_P_abs a one-sided lower
    bound, said so; the proof mass settles inside 600 s: complete. Against the whole run: below it."""
    from flexdamp.explore.sampling import sample_rate_table
    from flexdamp.scenario import load_scenario
    from flexdamp.study import run_case

    sc = load_scenario(None)
    t = sample_rate_table(sc, rates=[1000.0], kinds=["reaction_wheel"], t_max=5.0).set_index("rate_hz")
    assert bool(t.loc[np.inf, "complete"]) and not bool(t.loc[np.inf, "J_P_abs_complete"])
    assert "J_P_abs a lower bound" in t.loc[np.inf, "notes"]
    whole = run_case(sc, "reaction_wheel", None, "mode1").result.indices
    assert t.loc[np.inf, "J_P_abs"] < whole.J_P_abs and t.loc[np.inf, "J_D"] == pytest.approx(whole.J_D, rel=1e-6)
    pm = sample_rate_table(sc, rates=[], kinds=["proof_mass"], t_max=600.0).set_index("rate_hz")
    assert bool(pm.loc[np.inf, "J_P_abs_complete"]) and pm.loc[np.inf, "notes"] == ""


def test_a_long_time_limit_is_no_reason_to_refuse_the_rates():
    # the rows are indices, exact whatever the output grid: t_max = 1e9 s once asked for 1e11 samples of the
    # state ("out_dt: ... above the limit", an option rates does not have); the runs settle long before
    sc = load_scenario(None)
    short = sample_rate_table(sc, [1000.0], kinds=["proof_mass"], t_max=60.0)
    long = sample_rate_table(sc, [1000.0], kinds=["proof_mass"], t_max=1e9)
    for col in ("J", "J_D"):  # exact either way: the remainder after t_max comes from Lyapunov equations
        assert long[col].to_numpy() == pytest.approx(short[col].to_numpy(), rel=1e-9), col
    # J_P_abs at 60 s is a lower bound (its remainder one-sided, the rows say so); run to the end it is larger
    assert (long["J_P_abs"].to_numpy() >= short["J_P_abs"].to_numpy()).all()
    assert long["J_P_abs_complete"].all() and not short["J_P_abs_complete"].any()
    # each row keyed as the results tables are (compare.csv's actuator, nodes, controller), to join on
    case = next(c for c in sc.cases() if c.actuator == "proof_mass")
    assert list(long.columns[:3]) == ["actuator", "nodes", "controller"]
    assert set(long["nodes"]) == {",".join(map(str, case.nodes))} and set(long["controller"]) == {"lqr"}
