"""What the one-line errors say (the corpus in ``bad_inputs/cases.toml`` checks only the field), and the
comparison of two results.json that differ by a whole section."""

import re
from types import SimpleNamespace

import numpy as np
import pytest
from rich.console import Console

from flexdamp.cli import main
from flexdamp.control import CONTROLLERS
from flexdamp.scenario import load_scenario
from flexdamp.study.cases import prepare

from support import SMALL, TINY


def _error(capsys, argv) -> str:
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2 and "Traceback" not in err and len(lines) == 1, (rc, err)
    return lines[0]


@pytest.fixture
def no_frequency_study(monkeypatch):
    import flexdamp.study.frequency as frequency_mod

    def forbidden(*a, **k):
        raise AssertionError("bad input reached frequency_study")

    monkeypatch.setattr(frequency_mod, "frequency_study", forbidden)


@pytest.fixture(scope="module")
def gain_designs(tmp_path_factory):
    """Which registered controllers design a full-state gain ``K``: each one designed on a small plant."""
    path = tmp_path_factory.mktemp("small") / "small.toml"
    path.write_text(SMALL)
    sc = load_scenario(path)
    return {name: hasattr(prepare(sc, "proof_mass", None, controller=name)[1], "K") for name in CONTROLLERS}


def _allowed(line: str) -> set[str]:
    m = re.search(r"must be one of (.+), the full-state controllers \(got '[^']*'\)$", line)
    assert m, line
    return set(m.group(1).split(", "))


@pytest.mark.parametrize("name", ["iff", "lqg", "dvf", "ppf", "pid"])
def test_frequency_names_exactly_the_controllers_with_a_gain(capsys, small_toml, gain_designs, no_frequency_study,
                                                            name):
    line = _error(capsys, ["frequency", "-s", small_toml, "-c", "lqr", "-c", name, "-o", "out", "-q"])
    assert line.startswith("error: controller: ") and line.endswith(f"(got {name!r})")
    assert _allowed(line) == {k for k, has_k in gain_designs.items() if has_k}
    assert gain_designs.get(name) is not True  # what is refused has no K to close A - B K with


def test_study_gives_one_message_for_any_controller_it_cannot_run(capsys, tmp_path, gain_designs, monkeypatch):
    from flexdamp.study import results as results_mod

    monkeypatch.setattr(results_mod, "run_case", lambda *a, **k: pytest.fail("a case ran"))
    lines = {name: _error(capsys, ["study", "--controllers", f"lqr,{name}", "-o", tmp_path / "o", "-q"])
             for name in ("foo", "dvf", "lqg")}
    allowed = {k for k, has_k in gain_designs.items() if has_k}
    for name, line in lines.items():
        assert line.startswith("error: controllers: ")
        assert _allowed(line) == allowed
        assert line.replace(repr(name), "X") == lines["foo"].replace("'foo'", "X")
    from flexdamp.cli.study_cmd import _controllers

    assert _controllers(",".join(sorted(allowed)) + ",lqr") == sorted(allowed)  # every name it lists is accepted


@pytest.mark.parametrize("load", ["force", "moment"])
def test_frequency_refuses_the_clamped_root_and_names_the_nodes_that_move(capsys, small_toml, no_frequency_study,
                                                                          load):
    sc = load_scenario(small_toml)
    n_e = sc.beam().n_elements
    plant, _ = prepare(sc, "proof_mass", None)
    # why: on the clamped beam a load at node 0 does no work (its row of the nodal map is zero); at 1..n_e it does
    assert not np.any(plant.disturbance_input(0, load))
    assert all(np.any(plant.disturbance_input(k, load)) for k in range(1, n_e + 1))
    line = _error(capsys, ["frequency", "-s", small_toml, "--disturbance-node", "0", "--disturbance-load", load,
                           "-o", "out", "-q"])
    assert line.startswith("error: disturbance-node: ")
    assert f"must be a beam node in [1, {n_e}] or 'tip' (got 0)" in line


def test_frequency_at_the_root_of_a_free_beam_runs(tmp_path, capsys):
    toml = tmp_path / "free.toml"
    toml.write_text('[beam]\nn_elements = 2\nboundary = "free"\n[study]\ninitials = ["mode1"]\n'
                    '[[study.cases]]\nactuator = "proof_mass"\nnodes = [1, 2]\n')
    plant, _ = prepare(load_scenario(toml), "proof_mass", None)
    assert np.any(plant.disturbance_input(0, "force"))  # a free root moves: a load there is a real input
    rc = main(["frequency", "-s", str(toml), "--disturbance-node", "0", "-c", "lqr", "--points", "40",
               "-o", str(tmp_path / "o"), "-q"])
    assert rc == 0, capsys.readouterr().err
    assert (tmp_path / "o" / "mode_peaks.csv").exists()


def test_mode_summary_shows_a_dash_where_no_load_reaches_the_beam(small_toml, capsys):
    from flexdamp.cli.frequency_cmd import _mode_summary
    from flexdamp.study.frequency import FrequencySpec, mode_peaks

    plant, design = prepare(load_scenario(small_toml), "proof_mass", None, controller="lqr")
    spec = FrequencySpec(0, "force", "tip", 0.05, 100.0, 40)
    peaks = mode_peaks(plant, {"lqr": design}, spec, "proof_mass")  # at the clamped root: no peak to reduce
    assert len(peaks) and peaks["peak_reduction_dB"].isna().all()
    _mode_summary(SimpleNamespace(peaks=peaks))
    out = capsys.readouterr().out
    assert "PM proof mass" in out  # the short name's legend
    row = next(line for line in out.splitlines() if line.startswith("│ PM "))
    cells = [c.strip() for c in row.strip("│ ").split("│")]
    assert cells[2] == "lqr" and cells[3:] == ["-"] * len(peaks), row


@pytest.mark.parametrize("fmt", [[], ["-f", "json"]])
def test_export_to_a_folder_asks_for_a_file_name(capsys, tmp_path, fmt):
    from flexdamp.plant.export import EXPORT_FORMATS

    folder = tmp_path / "somefolder"
    folder.mkdir()
    line = _error(capsys, ["export", "-a", "proof_mass", "-o", folder, *fmt])
    ends = [f".{e}" for e in EXPORT_FORMATS]
    assert line == f"error: out: {folder} is a folder; give a file name ending {', '.join(ends[:-1])} or {ends[-1]}"
    assert not any(folder.iterdir())


def _changes(old, new) -> list[str]:
    from flexdamp.cli.study_cmd import _print_changes

    con = Console(record=True, width=200)
    _print_changes(con, old, new, 1e-6, "old.json")
    return con.export_text().strip().splitlines()


SENSITIVITY = {f"constant_{i}": {"values": list(np.linspace(0, 1, 50)), "J": [{"id": f"c{j}", "J": j} for j in range(9)]}
               for i in range(12)}
BASE = {"table": [{"id": "a", "J": 1.0}], "findings": []}


@pytest.mark.parametrize("old, new, line", [
    (dict(BASE, sensitivity=SENSITIVITY), dict(BASE, sensitivity=None),
     "sensitivity: only in the old results (a dict of 12 keys)"),  # --no-sensitivity writes null
    (dict(BASE, sensitivity=None), dict(BASE, sensitivity=SENSITIVITY),
     "sensitivity: only in the new results (a dict of 12 keys)"),
    (dict(BASE, sensitivity=SENSITIVITY), BASE, "sensitivity: only in the old results"),  # the key missing
    (BASE, dict(BASE, sensitivity=SENSITIVITY), "sensitivity: only in the new results"),
])
def test_a_section_in_one_results_only_is_one_line(old, new, line):
    lines = _changes(old, new)
    assert lines[0] == line
    assert lines[1].startswith("no change beyond rtol 1e-6 against old.json in what both hold"), lines
    assert len(lines) == 2 and "constant_" not in "\n".join(lines)


def test_a_long_value_is_summarised_in_its_cell():
    old = dict(BASE, v=list(range(500)), note="x" * 300)
    new = dict(BASE, v=3.0, note="y" * 300)
    lines = _changes(old, new)
    text = "\n".join(lines)
    assert "(a list of 500 items)" in text and "499" not in text
    assert max(len(line) for line in lines) <= 200 and "x" * 81 not in text
    assert len(lines) < 12


@pytest.mark.slow
def test_compare_to_a_run_with_sensitivity_end_to_end(capsys, tmp_path):
    import json

    sc = tmp_path / "tiny.toml"
    sc.write_text(TINY.replace('initials = ["mode1", "mode2", "mode3", "all"]', 'initials = ["mode2"]'))
    common = ["-s", sc, "--controllers", "lqr", "--no-figures", "-q"]
    assert main([str(a) for a in ["study", "-o", tmp_path / "st1", *common]]) == 0
    assert "Findings of Sec. 7.1" in capsys.readouterr().out  # -q takes the progress away, not the results
    rc = main([str(a) for a in ["study", "-o", tmp_path / "st3", "--no-sensitivity", *common,
                                "--compare-to", tmp_path / "st1"]])  # the folder: its results.json
    out, err = capsys.readouterr()
    assert rc == 0, err
    old = json.loads((tmp_path / "st1" / "results.json").read_text())
    assert isinstance(old["sensitivity"], dict) and old["sensitivity"]
    lines = [line for line in out.split("wrote ", 1)[1].splitlines() if line.strip()]  # after the findings table
    assert f"sensitivity: only in the old results (a dict of {len(old['sensitivity'])} keys)" in lines
    assert len(lines) <= 5, out  # not the section dumped (hundreds of lines before)


def test_an_error_that_names_no_field_is_a_bug_not_bad_input(monkeypatch, capsys):
    """A ValueError or KeyError without 'field: ' (e.g. a KeyError from a missing dict entry) is said as an
    internal error, status 1, not passed off as the user's mistake; FLEXDAMP_DEBUG=1 re-raises it."""
    import flexdamp.cli.core as core

    def broken(*a, **k):
        raise KeyError("V_max")

    monkeypatch.setattr(core, "_scenario", broken)
    assert main(["params"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: internal: KeyError: 'V_max' (set FLEXDAMP_DEBUG=1") and err.count("\n") == 1
    monkeypatch.setenv("FLEXDAMP_DEBUG", "1")
    with pytest.raises(KeyError):
        main(["params"])
    # one that names its field is bad input, as before
    monkeypatch.delenv("FLEXDAMP_DEBUG")
    monkeypatch.setattr(core, "_scenario", lambda *a: (_ for _ in ()).throw(ValueError("beam.EI: must be > 0")))
    assert main(["params"]) == 2 and capsys.readouterr().err == "error: beam.EI: must be > 0\n"


def test_a_value_of_the_wrong_type_is_said_with_what_was_given_and_the_option_as_typed(capsys):
    assert main(["place", "-e", "abc"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: elements: ") and err.rstrip().endswith("(got 'abc')") and err.count("\n") == 1
    assert main(["simulate", "-a", "proof_mass", "--t-max", "soon"]) == 2  # an alias: named as the user wrote it
    assert capsys.readouterr().err.startswith("error: t-max: ")
    assert main(["simulate", "-a", "proof_mass", "--t-end=soon"]) == 2
    assert "(got 'soon')" in capsys.readouterr().err
    assert main(["place", "-e", "8", "-e", "many"]) == 2  # given twice: click takes the last, and so does the message
    assert "(got 'many')" in capsys.readouterr().err


@pytest.mark.parametrize("argv, line", [
    (["simulate", "-a", "proof_mass", "-n", "-1,2,3"], "error: nodes: must be an integer in [1, 4] on a clamped"),
    (["simulate", "-a", "proof_mass", "-n", "2,,3"], "error: nodes: expected comma-separated integers such as 2,3,4"),
    (["place", "-a", "proof_mass", "-e", "2.5"], "error: elements: must be an integer (got '2.5')"),
    (["simulate", "-a", "proof_mass", "--dt", "abc"], "error: dt: must be a number (got 'abc')"),
])
def test_a_wrong_kind_of_value_says_what_the_field_takes(capsys, argv, line):
    # a negative node reaches the range check (it had read "expected node numbers"), and a value of the wrong
    # type is named in the field's words, not the parser's ("Input should be a valid integer, unable to...")
    assert _error(capsys, argv).startswith(line)


def test_a_scenario_value_is_quoted_as_toml_spells_it(capsys, tmp_path):
    sc = tmp_path / "b.toml"
    sc.write_text("[beam]\nn_elements = true\n")
    assert _error(capsys, ["modes", "-s", sc]).startswith("error: beam.n_elements: must be an integer in [1, 400] "
                                                          "(got true;")
