"""``flexdamp place``, ``sweep``, ``export``, and the one progress display every command uses."""

import re

import numpy as np
import pandas as pd
import pytest

from flexdamp.cli import main
from flexdamp.cli.progress import progress_bars
from flexdamp.plant import read_export

SWEEP = ('[defaults]\nactuator = "proof_mass"\nnodes = [1, 2]\n"beam.n_elements" = 2\n'
         '"simulation.t_max" = 0.2\n[grid]\n"motor.R_a" = [1.0, 2.0]\n')


def test_export_cli(tmp_path):
    out = tmp_path / "p.json"
    assert main(["export", "-a", "proof_mass", "--format", "json", "--out", str(out), "-c", "energy_lqr"]) == 0
    assert "gain" in read_export(out)
    assert main(["export", "-a", "proof_mass", "--format", "xls", "--out", str(out)]) == 2


def test_place_cli(tmp_path):
    out = tmp_path / "pl"
    assert main(["place", "-a", "proof_mass", "-k", "2", "-e", "4", "-q", "--out", str(out)]) == 0
    df = pd.read_csv(out / "placement.csv")
    assert len(df) == 6 and (out / "pareto.png").exists() and df["pareto"].any()
    units = pd.read_csv(out / "placement_columns.csv", keep_default_na=False)  # every column said, none a guess
    assert list(units["column"]) == list(df.columns)
    assert not units["description"].str.contains("a scenario parameter").any()
    assert units.set_index("column").loc["V_command_0", "unit"] == "V"
    assert main(["place", "-a", "planar_truss", "-q", "--out", str(out)]) == 0
    assert main(["place", "--rank-by", "Z"]) == 2
    assert main(["place", "-a", "planar_truss", "--nodes", "0,9", "-q", "--out", str(out)]) == 2


def test_place_runs_on_the_default_processes_and_says_so(tmp_path, capsys):
    # -j as compare and study have it: by default 2 local processes on 2 cores or more (28 placements);
    # the rows are those of one process
    from flexdamp.study.parallel import default_jobs

    out = tmp_path / "pl"
    assert main(["place", "-a", "proof_mass", "-k", "2", "-e", "8", "-q", "--out", str(out)]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "28 evaluated in" in text and f"with {default_jobs()} worker(s)" in text
    assert main(["place", "-a", "proof_mass", "-k", "2", "-e", "8", "-q", "--jobs", "1", "--out", str(tmp_path / "one")]) == 0
    assert "with 1 worker(s)" in " ".join(capsys.readouterr().out.split())
    cols = ["nodes", "J", "J_P_net", "J_D", "J_R", "zeta_min", "zeta_1"]
    pd.testing.assert_frame_equal(pd.read_csv(out / "placement.csv")[cols], pd.read_csv(tmp_path / "one" / "placement.csv")[cols])


def test_sweep_cli(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SWEEP)
    out = tmp_path / "sw"
    assert main(["sweep", str(spec), "--out", str(out), "-q"]) == 0
    assert len(pd.read_csv(out / "results.csv")) == 2
    assert main(["sweep", str(spec), "--out", str(out), "-q"]) == 0  # resume: nothing to do
    assert len(list((out / "parts").glob("*.json"))) == 2


def test_place_says_what_it_ranks_by_and_verifies_top_k(tmp_path, capsys):
    import json

    out = tmp_path / "pl"
    assert main(["place", "-a", "proof_mass", "-k", "1", "-e", "4", "-r", "J_P", "--verify", "2",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "ranked by J_P_abs, minimised, of the unsaturated loop (no voltage limit)" in " ".join(text.split())
    assert "re-run with the voltage limit" in text and "rank sat." in text
    meta = json.loads((out / "placement.json").read_text())
    assert meta["ranked_by"].startswith("J_P_abs") and len(meta["verify"]) == 2
    # the start it ranks from: 'all' on 4 elements is 8 locked modes of 20 J strain energy each
    assert meta["initial"] == "all" and meta["elements"] == 4 and meta["E0"] == pytest.approx(8 * 20.0, rel=1e-9)
    assert "from all, E0 = 160 J" in text
    # the commanded voltage at t = 0: the first voltage of an unlimited run of that placement (the study's own
    # path: the scenario's plant and SciPy's LQR, not the search's solver)
    from flexdamp.scenario import load_scenario
    from flexdamp.study import run_case

    sc = load_scenario(None, {"study": {"cases": []}, "beam": {"n_elements": 4}})
    df = pd.read_csv(out / "placement.csv")
    for _, r in df.iterrows():
        res = run_case(sc, "proof_mass", [int(r["nodes"])], "all", V_max=float("inf"), t_max=0.01).result
        assert r["V_command_0"] == pytest.approx(np.abs(res.V[0]).max(), rel=1e-6)
    over = int((df["V_command_0"] > 100.0).sum())
    assert (f"{over} of {len(df)} command more than V_max = 100 V at t = 0" in " ".join(text.split())) == (over > 0)
    assert {"rank_unsaturated", "rank_saturated", "score_saturated", "saturated_time"} <= set(meta["verify"][0])
    # the verified values are saturated runs of those placements: the study's own run at the scenario's V_max
    for v in meta["verify"]:
        res = run_case(sc, "proof_mass", [int(v["nodes"])], "all")
        assert res.result.saturated_time_any > 0 and v["saturated_time"] == pytest.approx(res.result.saturated_time_any)
        for k in ("J", "J_P_abs", "J_D"):
            assert v[k] == pytest.approx(getattr(res.result.indices, k), rel=1e-6), k
        assert v["score_saturated"] == v["J_P_abs"]
    assert [v["rank_saturated"] for v in meta["verify"]] == [1, 2]
    assert meta["verify"][0]["J_P_abs"] <= meta["verify"][1]["J_P_abs"]
    df = pd.read_csv(out / "placement.csv")
    assert list(df["J_P_abs"]) == sorted(df["J_P_abs"]) and "J_P" not in df
    assert main(["place", "--verify", "-1"]) == 2 and main(["place", "--jp", "J_P_drawn"]) == 2


@pytest.mark.parametrize("width", [80, 100])
@pytest.mark.parametrize("args", [
    ["simulate", "-a", "proof_mass", "--t-end", "0.5"],
    ["place", "-a", "proof_mass", "-k", "1", "-e", "4", "-r", "J_P", "--verify", "2", "-q"],
    ["place", "-a", "proof_mass", "-k", "3", "-e", "8", "-q"],
    ["compare", "-a", "reaction_wheel", "-i", "mode1", "-q"],
    ["params"], ["modes"], ["frequency", "-a", "proof_mass", "-q"],
    ["rates", "-a", "proof_mass", "--rates", "1000,100", "-q"],
])
def test_terminal_tables_fit_without_cutting_a_cell(args, width, tmp_path, capsys, monkeypatch):
    # 100 columns: everything; 80 (a terminal's default): drawn compact or fewer columns, said in the caption,
    # never a cut cell
    monkeypatch.setenv("COLUMNS", str(width))
    assert main(args + ["--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert ("┃" in out or "──" in out) and max(len(line) for line in out.splitlines()) <= width
    assert "…" not in out
    # a box table's line ends on its border: one cropped at the terminal's edge would not
    box = "┃│┏┓┡┩└┘┗┛┣┫"
    cropped = [ln for ln in out.splitlines() if ln.strip() and ln.strip()[0] in box and ln.rstrip()[-1] not in box]
    assert not cropped, cropped[:3]
    # each number whole on one line, as the CSV has it (a folded 0.8603 shows as 0.860 over 3)
    tokens = set(re.findall(r"[-\w.*,]+", out))
    if args[0] == "modes":
        freqs = pd.read_csv(tmp_path / "o" / "natural_frequencies.csv")["natural_frequency_hz"]
        shown = {f"{f:#.4g}" for f in freqs}
        assert len(shown) > 20 and shown <= tokens, sorted(shown - tokens)[:5]
    if args[0] == "frequency":
        peaks = pd.read_csv(tmp_path / "o" / "mode_peaks.csv")
        gone = re.search(r"left out at this width: modes (\d+)-", " ".join(out.split()))
        last = int(gone.group(1)) - 1 if gone else peaks["mode"].max()
        cells = {f"{v:.1f}" for v, m in zip(peaks["peak_reduction_dB"], peaks["mode"]) if m <= last}
        shown = {"0.0" if c == "-0.0" else c for c in cells}
        assert len(shown) > 5 and shown <= {t.rstrip("*") for t in tokens}, sorted(shown - tokens)[:5]



@pytest.mark.parametrize("width", [80, 100])
def test_the_findings_table_cuts_no_word_at_80_or_100_columns(width, small_toml, tmp_path, capsys, monkeypatch):
    """Rich alone shrinks the widest columns below their longest word (``J_P_dr…``); the study's summary
    is laid out so that each word and verdict shows whole, compact at 80 columns."""
    import json

    from flexdamp.study.report import short_name

    monkeypatch.setenv("COLUMNS", str(width))
    out = tmp_path / "st"
    assert main(["study", "-s", str(small_toml), "-o", str(out), "-q", "--no-sensitivity", "--no-figures",
                 "--controllers", "lqr"]) == 0
    text = capsys.readouterr().out.split("wrote ")[0]
    assert "Findings of Sec. 7.1" in text and "…" not in text
    assert max(len(line) for line in text.splitlines()) <= width
    words = set(re.findall(r"[\w|]+", text))
    assert {"J_P_abs", "J_P_drawn", "|J_P_net|"} <= words
    for f in json.loads((out / "results.json").read_text())["findings"]:
        assert short_name(f["id"]) in text  # a finding's name on one line


@pytest.mark.parametrize("command, words", [(["params"], ["free-floating", "Mini-Mast"]),
                                            (["modes"], ["PM proof mass", "RW reaction wheel"])])
def test_a_100_column_table_splits_no_word(command, words, capsys, monkeypatch):
    """The parameter notes wrap at spaces (each section's name heads its rows), the actuators' headers are
    their short names with a legend: no word is folded across lines."""
    monkeypatch.setenv("COLUMNS", "100")
    assert main(command) == 0
    text = " ".join(capsys.readouterr().out.split())
    for w in words:
        assert w in text, w


def test_help_and_hints_show_their_brackets(capsys):
    assert main(["sweep", "--help"]) == 0
    assert "[grid] and/or [[cases]]" in " ".join(capsys.readouterr().out.split())
    from flexdamp.cli._app import _console

    _console().print("pip install 'flexdamp[parquet]'")
    assert "flexdamp[parquet]" in capsys.readouterr().out


def test_quiet_progress_has_no_callbacks():
    with progress_bars(quiet=True) as bars:
        assert bars.task("cases") is None


@pytest.fixture
def terminal(monkeypatch):
    """Pretend stdout and stderr are terminals (pytest captures them)."""
    import flexdamp.cli.progress as progress

    monkeypatch.setattr(progress, "on_terminal", lambda: True)


def test_progress_bars_off_a_terminal_print_nothing(capsys):
    with progress_bars() as bars:
        assert bars.task("cases") is None
    assert capsys.readouterr() == ("", "")


def test_progress_bars_draw_each_task_on_stderr(capsys, terminal):
    with progress_bars() as bars:
        cases, sens = bars.task("cases"), bars.task("sensitivity")
        for i in (1, 2):
            cases(f"proof_mass lqr mode{i}", i, 2)
        sens("R_a = 1 Ohm: proof_mass mode1", 1, None)  # total unknown
    out, err = capsys.readouterr()
    assert out == ""
    cases_line = next(line for line in err.splitlines() if line.startswith("cases:"))
    assert "2/2" in cases_line and cases_line.rstrip().endswith("proof_mass lqr mode2")
    assert "R_a = 1 Ohm: proof_mass mode1" in next(line for line in err.splitlines() if line.startswith("sensitivity:"))


def test_simulate_progress_shows_simulated_seconds(capsys, terminal, monkeypatch):
    import flexdamp.simulate.api as api

    monkeypatch.setattr(api._Every.__init__, "__defaults__", (0.0,))
    assert main(["simulate", "-a", "proof_mass", "--t-end", "0.5"]) == 0
    out, err = capsys.readouterr()
    line = next(line for line in err.splitlines() if line.startswith("simulate:"))
    # the bar ends where the run ended, saying why (the runs before: "t of 0.5 s simulated")
    assert "0.5 s simulated, ended by time_limit" in line and "simulate:" not in out


def test_simulate_off_a_terminal_prints_only_results(capsys):
    assert main(["simulate", "-a", "proof_mass", "--t-end", "0.5"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "simulate:" not in out


def test_notes_on_how_a_run_runs_go_to_stderr(capsys):
    # a pipe of stdout carries the results only: the note that a step runs on radau is not one
    assert main(["simulate", "-a", "proof_mass", "--disturbance", "step", "--t-end", "0.2"]) == 0
    out, err = capsys.readouterr()
    assert "note: a step or noise disturbance runs on radau" in err and "note:" not in out
    assert "J_P_net" in out


def test_sweep_progress_shows_parameter_values(tmp_path, capsys, terminal):
    spec = tmp_path / "s.toml"
    spec.write_text(SWEEP)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "sw")]) == 0
    err = capsys.readouterr().err
    line = next(line for line in err.splitlines() if line.startswith("sweep:"))
    assert "2/2" in line and "R_a=" in line
    for cid in pd.read_csv(tmp_path / "sw" / "results.csv")["case_id"]:
        assert cid not in err  # values, not hash ids


def test_more_jobs_than_cores_are_said_and_a_search_starts_no_idle_processes(tmp_path, capsys, monkeypatch):
    import contextlib
    import os

    import flexdamp.explore.pool as pool

    many = 4 * (os.cpu_count() or 1)
    assert main(["place", "-a", "proof_mass", "-k", "1", "-e", "4", "-q", "-j", str(many), "-o", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    assert f"note: jobs: {many} processes share this machine's" in " ".join(err.split())
    text = " ".join(out.split())
    assert "J_D in J s" in text  # the table's units
    assert "with 1 worker(s)" in text  # 4 placements: not worth a process each, and said so
    # a pool starts no more processes than it has tasks
    asked = []

    @contextlib.contextmanager
    def fake_pool(workers, context=None):
        asked.append(workers)
        yield SimpleNamespace(map=lambda fn, items, chunksize=1: map(fn, items))

    from types import SimpleNamespace

    monkeypatch.setattr(pool, "local_pool", fake_pool)
    assert list(pool.map_local(abs, [-1, -2, -3], workers=many)) == [1, 2, 3] and asked == [3]
