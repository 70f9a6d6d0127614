"""``flexdamp study``: input checked before any case runs, determinism, --compare-to."""

import pytest

from flexdamp.cli import main
from flexdamp.study import results as results_mod
from flexdamp.study.results import diff_results

from support import TINY


def run(capsys, *args):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


def test_broken_scenario_fails_before_any_case(capsys, tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(results_mod, "run_case", lambda *a, **k: calls.append(a))
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY + "\n[motor]\nR_a = -1.0\n")
    rc, out, err = run(capsys, "study", "--scenario", bad, "--out", tmp_path / "out", "--quiet")
    assert rc == 2 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: motor.R_a: must be a finite number > 0"), err
    assert not calls and not (tmp_path / "out").exists()


@pytest.mark.parametrize("args, field", [
    (["--controllers", "lqr,pid"], "controllers:"),
    (["--integrator", "euler"], "integrator:"),
    (["--integrator", "rk2"], "dt: the rk2 integrator needs"),
    (["--compare-to", "/nonexistent/results.json"], "compare-to:"),
])
def test_bad_options_fail_before_any_case(capsys, tmp_path, monkeypatch, args, field):
    calls = []
    monkeypatch.setattr(results_mod, "run_case", lambda *a, **k: calls.append(a))
    sc = tmp_path / "tiny.toml"
    sc.write_text(TINY)
    rc, out, err = run(capsys, "study", "--scenario", sc, "--out", tmp_path / "out", "--quiet", *args)
    assert rc == 2 and err.strip().startswith(f"error: {field}"), err
    assert len(err.strip().splitlines()) == 1 and not calls


def test_deterministic_and_compare_to(capsys, tmp_path):
    sc = tmp_path / "tiny.toml"
    sc.write_text(TINY.replace('initials = ["mode1", "mode2", "mode3", "all"]', 'initials = ["mode2", "all"]'))
    common = ["--quiet", "--no-sensitivity", "--controllers", "lqr", "--no-figures"]
    for name in ("a", "b"):
        rc, _, err = run(capsys, "study", "--scenario", sc, "--out", tmp_path / name, *common)
        assert rc == 0, err
    for f in ("results.json", "table1.csv", "frequency.csv"):  # (the curves' table with --no-figures too)
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f
    rc, out, _ = run(capsys, "study", "--scenario", sc, "--out", tmp_path / "c", *common,
                     "--compare-to", tmp_path / "a" / "results.json")
    assert rc == 0 and "no change beyond" in out
    sc2 = tmp_path / "tiny2.toml"
    sc2.write_text(sc.read_text() + "\n[motor]\nR_a = 3.0\n")
    rc, out, _ = run(capsys, "study", "--scenario", sc2, "--out", tmp_path / "d", *common,
                     "--compare-to", tmp_path / "a" / "results.json")
    assert rc == 0
    assert "Changed against" in out and "motor.R_a" in out
    assert "number(s) differ beyond rtol 1e-6; largest" in out


def test_compare_to_summary_ignores_round_off_and_timing():
    from rich.console import Console

    from flexdamp.cli.study_cmd import _print_changes

    old = {"table": [{"id": "a", "J": 1.0, "J_D": 2.0, "wall_time": 0.5}], "software": {"numpy": "1"}, "v": 2.0}
    same = {"table": [{"id": "a", "J": 1.0 + 1e-9, "J_D": 2.0, "wall_time": 0.7}], "software": {"numpy": "2"},
            "v": 2.0}
    con = Console(record=True, width=100)
    _print_changes(con, old, same, 1e-6, "old.json")
    assert con.export_text().splitlines()[0].startswith("no change beyond rtol 1e-6 against old.json")
    moved = dict(same, v=3.0, table=[{"id": "a", "J": 1.1, "J_D": 2.0, "wall_time": 0.1}])
    con = Console(record=True, width=100)
    _print_changes(con, old, moved, 1e-6, "old.json")
    text = con.export_text()
    assert text.splitlines()[0].startswith("2 number(s) differ beyond rtol 1e-6; largest 0.333 (relative) at v")
    assert "wall_time" not in text and "numpy" not in text
    # round-off diagnostics move by their own size on another BLAS or thread count: changed beyond 1e-8 only
    diag = {"table": [{"id": "a", "J": 1.0, "energy_audit": -2.8e-10}], "diagnostics": {"riccati_residual_max": 1e-12}}
    noise = {"table": [{"id": "a", "J": 1.0, "energy_audit": 2.9e-10}], "diagnostics": {"riccati_residual_max": 3e-12}}
    con = Console(record=True, width=200)
    _print_changes(con, diag, noise, 1e-6, "old.json")
    assert con.export_text().startswith("no change beyond rtol 1e-6")
    bad = {"table": [{"id": "a", "J": 1.0, "energy_audit": 1e-6}], "diagnostics": {"riccati_residual_max": 1e-12}}
    con = Console(record=True, width=200)
    _print_changes(con, diag, bad, 1e-6, "old.json")
    assert con.export_text().startswith("1 number(s) differ beyond rtol 1e-6; largest 1 (relative) at table.a.energy_audit")


def test_compare_to_shows_the_numbers_first_and_a_long_text_where_it_changed():
    from rich.console import Console

    from flexdamp.cli.study_cmd import _print_changes

    words = "the proof mass draws the least energy of the inertial actuators at every initial condition " * 2
    old = {"f": {"text": words + "J_P_abs 1.234 J"}, "table": [{"id": "a", "J": 1.0}], "scenario": {"R_a": "2.3"}}
    new = {"f": {"text": words + "J_P_abs 1.301 J"}, "table": [{"id": "a", "J": 1.2}], "scenario": {"R_a": "2.31"}}
    con = Console(record=True, width=100)
    _print_changes(con, old, new, 1e-6, "old.json")
    lines = con.export_text().splitlines()
    assert lines[0] == "1 number(s) differ beyond rtol 1e-6; largest 0.167 (relative) at table.a.J; 2 other value(s) changed"
    rows = [ln.split("│")[1].strip() for ln in lines if ln.startswith("│") and ln.split("│")[1].strip()]
    assert rows == ["scenario.R_a", "table.a.J", "f.text"]  # the input first, then the numbers, then the texts
    body = "".join(lines)
    assert "1.234 J" in body and "1.301 J" in body  # the change itself, not two equal beginnings cut off


def test_diff_results():
    old = {"table": [{"id": "a", "J": 1.0, "x": "s"}], "v": 2.0}
    new = {"table": [{"id": "a", "J": 1.0 + 1e-9, "x": "t"}], "v": 3.0}
    assert diff_results(old, new) == [("table.a.x", "s", "t"), ("v", 2.0, 3.0)]


def test_rk2_states_the_difference(capsys, tmp_path):
    sc = tmp_path / "tiny.toml"
    sc.write_text(TINY.replace('initials = ["mode1", "mode2", "mode3", "all"]', 'initials = ["mode1"]'))
    rc, _, err = run(capsys, "study", "--scenario", sc, "--out", tmp_path / "o", "--quiet", "--no-sensitivity",
                     "--controllers", "lqr", "--integrator", "rk2", "--dt", "1e-4", "--no-figures")
    assert rc == 0, err
    md = (tmp_path / "o" / "report.md").read_text()
    assert "Integrator: rk2 against exact" in md


def test_unstable_rk2_step_fails_before_the_runs(capsys, tmp_path, monkeypatch):
    sc = tmp_path / "tiny.toml"
    sc.write_text(TINY)
    real = results_mod.run_case
    long_runs = []

    def spy(*a, **k):
        if k.get("t_max", 1.0) > 0.05:  # the probe runs 2 dt
            long_runs.append(a)
        return real(*a, **k)

    monkeypatch.setattr(results_mod, "run_case", spy)
    rc, _, err = run(capsys, "study", "--scenario", sc, "--out", tmp_path / "o", "--quiet", "--no-sensitivity",
                     "--controllers", "lqr", "--integrator", "rk2", "--dt", "1e-2", "--no-figures")
    assert rc == 2 and err.startswith("error: dt: RK2 is unstable"), err
    assert not long_runs
