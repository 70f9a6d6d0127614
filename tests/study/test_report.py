"""The study report: every printed number is in results.json; findings are computed, and flip."""

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from support import TINY
from flexdamp.cli import main
from flexdamp.study import load_scenario, table1
from flexdamp.study.findings import FINDINGS, findings, paragraph
from flexdamp.study.results import run_study
from flexdamp.study.sensitivity import Variation, run_sensitivity


NUM = re.compile(r"(?<![\w.])[-+]?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?:e[-+]?\d+)?(?![\w])", re.I)
# the wall-clock run time, mid-paragraph in the simulation settings: deliberately not in the JSON
RUN_TIME = re.compile(r"Run time: [\d.]+ s \([^)]*\)\.?")
REF = re.compile(r"\b(?:Sec|Secs|Fig|Figs|Table|Eq|Eqs)\.? ?\d+(?:\.\d+)?(?:-\d+)?", re.I)


def numbers_in(text: str) -> list[float]:
    return [float(m.group(0).replace(",", "")) for m in NUM.finditer(text)]


def printed_numbers(text: str) -> list[tuple[float, float]]:
    """Numbers as printed, each with half a unit in its last printed digit (the formatting tolerance)."""
    out = []
    for m in NUM.finditer(text):
        tok = m.group(0).replace(",", "").lower()
        mant, _, exp = tok.partition("e")
        decimals = len(mant.split(".")[1]) if "." in mant else 0
        half = 0.5 * 10.0 ** (-decimals) * 10.0 ** (int(exp) if exp else 0)
        out.append((float(tok), half))
    return out


def json_numbers(obj) -> list[float]:
    out = []
    if isinstance(obj, dict):
        for v in obj.values():
            out += json_numbers(v)
    elif isinstance(obj, list):
        for v in obj:
            out += json_numbers(v)
    elif isinstance(obj, bool) or obj is None:
        pass
    elif isinstance(obj, (int, float)):
        out.append(float(obj))
    elif isinstance(obj, str) and len(obj) <= PROSE:
        out += numbers_in(obj)  # labels such as nodes "2,3,4"; not sentences, whose numbers would match themselves
    return out


#: Longest JSON string read for numbers: the report's sentences kept in results.json are longer.
PROSE = 40


def printed(v: float, half: float, pool: list[float]) -> bool:
    """``v`` as printed (to half a unit in its last digit) matches a JSON number."""
    return any(abs(p - v) <= half * (1 + 1e-9) for p in pool)


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("study")
    sc = d / "tiny.toml"
    sc.write_text(TINY)
    rc = main(["study", "--scenario", str(sc), "--out", str(d / "out"), "--quiet", "--no-sensitivity",
               "--controllers", "lqr"])
    assert rc == 0
    return d / "out"


def test_report_files(study_dir):
    for name in ("report.md", "report.html", "results.json", "table1.csv", "fig10_initial_shape.png",
                 "fig11_proof_mass.png", "fig13_planar_truss_5s.png", "fig15_truss_coordinates.png",
                 "indices.png", "damping.png", "frequency.png", "frequency.csv", "frequency_columns.csv",
                 "voltages.png"):
        assert (study_dir / name).is_file(), name
    md = (study_dir / "report.md").read_text()
    # the frequency figure (drawn with the others) in its own section, not in the figure list
    assert md.count("(frequency.png)") == 1 and md.index("(frequency.png)") < md.index("## Figures")
    html = (study_dir / "report.html").read_text()
    assert "data:image/png;base64," in html and "src='fig" not in html  # self-contained
    res = json.loads((study_dir / "results.json").read_text())
    assert len(res["table"]) == 16 and len(res["findings"]) == 5
    assert "wall_time" not in (study_dir / "table1.csv").read_text()


def test_report_md_contents_links_resolve_in_a_markdown_renderer(study_dir):
    # the links worked in report.html only: ``#findings-of-sec-7-1`` against Python-Markdown's ``findings-of-sec-71``
    markdown = pytest.importorskip("markdown")
    import re as _re

    md = (study_dir / "report.md").read_text()
    rendered = markdown.markdown(md, extensions=["toc", "tables"])
    ids = set(_re.findall(r'id="([^"]+)"', rendered))
    contents = next(line for line in md.splitlines() if line.startswith("**Contents:**"))
    links = _re.findall(r"\]\(#([^)]+)\)", contents)
    assert len(links) > 5 and not [a for a in links if a not in ids], sorted(ids)
    html = (study_dir / "report.html").read_text()
    assert all(f"id='{a}'" in html for a in links)  # the same anchors in the HTML


def test_every_reported_number_is_in_results_json(study_dir):
    res = json.loads((study_dir / "results.json").read_text())
    pool = json_numbers(res)
    md = (study_dir / "report.md").read_text()
    missing = []
    section = ""
    for line in md.splitlines():
        if line.startswith("## "):
            section = line
        if line.startswith("Run time:") or line.startswith("!["):
            continue  # the run time is deliberately not in the JSON; image links are file names
        if section.startswith("## Parameters and provenance") and line.startswith("| "):
            line = line.rsplit("|", 2)[0]  # the scenario's notes are its words, quoted: their numbers are not results
        line = REF.sub("", RUN_TIME.sub("", line))
        line = re.sub(r"\(#[^)]*\)", "", line)  # a contents link's anchor (#findings-of-sec-71) is no number
        for v, half in printed_numbers(line):
            if abs(v) <= 10 and v == int(v) and half == 0.5:
                continue  # labels: mode numbers, node numbers, "1 %"
            if not printed(v, half, pool):
                missing.append((v, line[:80]))
    assert not missing, missing[:10]


def test_table1_cells_are_their_own_rows_numbers(study_dir):
    """Keyed, not pooled: each cell of the report's regenerated Table 1 is its own row's number in
    results.json (actuator, initial condition, column), to half a unit in its last printed digit."""
    res = json.loads((study_dir / "results.json").read_text())
    from flexdamp.actuators import actuator_class

    rows = {(r["actuator"], r["initial"]): r for r in res["table"] if r["controller"] == res["primary_controller"]}
    names = {actuator_class(kind).display_name: kind for kind, _ in rows}  # the report names them so
    md = (study_dir / "report.md").read_text().split("## Table 1 regenerated", 1)[1].split("\n## ", 1)[0]
    lines = [ln for ln in md.splitlines() if ln.startswith("|")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    keys = {"J": "J", "J T1": "J_table1", "J ratio": "J_ratio", "J_P_abs (J)": "J_P_abs", "J_P T1 (J)": "J_P_table1",
            "J_P_abs ratio": "J_P_abs_ratio", "J_D (J s)": "J_D", "J_D T1 (J s)": "J_D_table1", "J_D ratio": "J_D_ratio"}
    assert set(keys) <= set(head), head
    checked = 0
    for ln in lines[2:]:
        cells = dict(zip(head, (c.strip() for c in ln.strip("|").split("|"))))
        row = rows[names[cells["actuator"]], cells["initial"]]
        for col, key in keys.items():
            (v, half), = printed_numbers(cells[col])
            assert abs(v - row[key]) <= half * (1 + 1e-9), (cells["actuator"], cells["initial"], col, v, row[key])
            checked += 1
    assert checked == len(keys) * len(rows) == 9 * 16


@pytest.mark.parametrize("fn", FINDINGS, ids=lambda f: f.__name__)
def test_findings_flip(fn):
    study = table1()
    before = fn(study, "J_P")
    assert before.holds is not None
    t = study.copy()
    idx = lambda k, i: (t["actuator"] == k) & (t["initial"] == i)  # noqa: E731
    name = fn.__name__
    if name == "truss_most_damping":  # holds in Table 1; a very good proof mass breaks it
        t.loc[idx("proof_mass", "all"), "J_D"] = 1.0
    elif name == "planar_truss_mode1":
        t.loc[idx("planar_truss", "mode1"), "J_D"] = 300.0
    elif name == "inertial_similar_energy":
        t.loc[idx("reaction_wheel", "mode2"), "J_P"] = 1000.0
    elif name == "planar_truss_most_energy":  # fails in Table 1 (mode 2); a cheaper truss proof mass fixes it
        t.loc[idx("planar_truss_proof_mass", "mode2"), "J_P"] = 100.0
    elif name == "higher_modes_better":  # fails in Table 1 (planar truss, truss proof mass); make it hold
        t.loc[idx("planar_truss", "mode1"), "J_D"] = 100.0
        t.loc[idx("planar_truss_proof_mass", "mode1"), "J_D"] = 300.0
    after = fn(t, "J_P")
    assert after.holds is (not before.holds)
    text = paragraph(after, before)
    assert ("Our numbers support it" in text) is after.holds
    assert ("Our numbers do not support it" in text) is (not after.holds)
    assert "disagree" in text


def test_study_table1_verdicts():
    # what the study's own Table 1 says about its Sec. 7.1 claims, with our tests
    got = {f["id"]: f["study"]["holds"] for f in findings(table1(), table1(), "J_P")}
    assert got == {"truss_most_damping": True, "planar_truss_mode1": True, "inertial_similar_energy": True,
                   "planar_truss_most_energy": False, "higher_modes_better": False}


def test_findings_flip_in_the_report_with_a_scenario(tmp_path):
    # on a real (tiny) run, each finding's paragraph says the verdict computed from the run's table (the
    # verdicts themselves flip with the numbers: test_findings_flip above)
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    sc = load_scenario(p)
    run = run_study(sc, ["lqr"])
    fs = findings(run.table, table1(), "J_P_abs")
    for f in fs:
        verdict = "support it" if f["ours"]["holds"] else "do not support it"
        assert f"Our numbers {verdict}" in f["paragraph"]


def test_sensitivity_tiny(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    sc = load_scenario(p)
    run = run_study(sc, ["lqr"])
    var = [Variation("motor.R_a", "R_a = 5 Ohm", {"motor": {"R_a": 5.0}}, ("proof_mass",))]
    sens = run_sensitivity(p, sc, run.table, var, initials=["all"])
    assert list(sens["variation"]) == ["default"] * 4 + ["R_a = 5 Ohm"]  # the default re-run for every system
    assert (sens["J_change"].iloc[:4] == 0.0).all()
    changed = sens.iloc[4]
    assert changed["actuator"] == "proof_mass" and changed["J_change"] != 0.0 and abs(changed["J_change"]) < 10
    # the rows are the runs their labels name: the user's scenario, and it at R_a = 5 Ohm, run here directly
    from flexdamp.study.cases import run_case

    for row, scenario in ((changed, load_scenario(p, {"motor": {"R_a": 5.0}})), (sens.iloc[0], sc)):
        ind = run_case(scenario, row["actuator"], None, "all").result.indices
        for k in ("J", "J_P_net", "J_D"):
            assert row[k] == pytest.approx(getattr(ind, k), rel=1e-12), (row["variation"], k)
    # one signed definition for every index: (value - default) / |default|, so a regenerating motor
    # (J_P_net < 0) that returns more moves J_P_net down, and its change is negative
    default = sens[(sens["variation"] == "default") & (sens["actuator"] == "proof_mass")].iloc[0]
    for k in ("J", "J_P_net", "J_D"):
        assert changed[f"{k}_change"] == pytest.approx((changed[k] - default[k]) / abs(default[k]), rel=1e-12)
        assert np.sign(changed[f"{k}_change"]) == np.sign(changed[k] - default[k])


def test_display_names_come_from_the_actuator_classes(monkeypatch):
    from flexdamp.actuators import ProofMass

    monkeypatch.setattr(ProofMass, "display_name", "linear proof mass")
    text = " ".join(f["ours"]["text"] for f in findings(table1(), None, "J_P"))
    assert "linear proof mass" in text and "reaction wheel" in text


def test_html_paragraphs_render_the_markdown_code_and_emphasis():
    from flexdamp.study.report import to_html

    page = to_html([("p", "**Opt-in:** `flexdamp study --realism` & <more>")], Path("."))
    assert "<p><strong>Opt-in:</strong> <code>flexdamp study --realism</code> &amp; &lt;more&gt;</p>" in page
    assert "`" not in page


def _ours_from_table1():
    # a table of ours that is Table 1 itself: |J_P_net| = J_P_abs = Table 1's J_P (the motors regenerating)
    t = table1().assign(controller="lqr")
    return t.assign(J_P_net=-t["J_P"], J_P_abs=t["J_P"]).drop(columns="J_P")


def test_energy_findings_are_judged_on_both_variants_and_say_when_the_verdict_depends_on_it():
    from flexdamp.study.findings import JP_FINDINGS
    from flexdamp.study.report import variant_sentence

    ours = _ours_from_table1()
    same = {f["id"]: f for f in findings(ours, table1())}
    assert {k for k, f in same.items() if f["ours_also"]} == set(JP_FINDINGS)
    assert all(f["ours_also"]["holds"] == f["ours"]["holds"] for f in same.values() if f["ours_also"])
    assert variant_sentence({"findings": list(same.values())}) == ""
    # the wheel's absolute energy from mode 1 twice the proof mass's: fails on J_P_abs, holds on |J_P_net|
    t = ours.copy()
    t.loc[(t["actuator"] == "reaction_wheel") & (t["initial"] == "mode1"), "J_P_abs"] = 2 * 76.3
    got = {f["id"]: f for f in findings(t, table1())}["inertial_similar_energy"]
    assert got["ours"]["holds"] is True and got["ours_also"]["holds"] is False
    assert got["ours_also"]["numbers"]["ratio.mode1"] == pytest.approx(2.0)
    assert "the verdict depends on the J_P variant" in got["paragraph"]
    assert "'inertial similar energy' would fail" in variant_sentence({"findings": [got]})


def test_energy_findings_are_judged_on_the_energy_drawn_too_and_the_report_names_who_regenerates():
    """A regenerating motor's |J_P_net| is a return, a driving one's a draw: J_P_drawn (what a supply that takes
    nothing back delivers) is judged beside, and the report says which actuators return energy."""
    import pandas as pd

    from flexdamp.study.findings import JP_FINDINGS
    from flexdamp.study.report import _return_over_draw, regeneration_sentence, return_sentence

    ours = _ours_from_table1()
    ours = ours.assign(J_P_drawn=0.01 * ours["J_P_abs"])
    ours.loc[ours["actuator"] == "planar_truss", "J_P_net"] *= -1  # the planar truss draws, the others return
    ours.loc[ours["actuator"] == "planar_truss", "J_P_drawn"] = ours["J_P_abs"]
    # the wheel draws 30 times what the proof mass draws from mode 1, while |J_P_net| is alike: fails on drawn only
    wheel1 = (ours["actuator"] == "reaction_wheel") & (ours["initial"] == "mode1")
    ours.loc[wheel1, "J_P_drawn"] = 30 * 0.01 * 76.3
    got = {f["id"]: f for f in findings(ours, table1())}
    assert {k for k, f in got.items() if f["ours_drawn"]} == set(JP_FINDINGS)
    sim = got["inertial_similar_energy"]
    assert sim["ours"]["holds"] is True and sim["ours_drawn"]["holds"] is False
    assert sim["ours_drawn"]["numbers"]["ratio.mode1"] == pytest.approx(30.0)
    assert "On the energy a supply must deliver (J_P_drawn" in sim["paragraph"]
    table = ours.to_dict("records")
    res = {"table": table, "primary_controller": "lqr"}
    text = regeneration_sentence(res)
    assert text.startswith("Under LQR the proof mass, reaction wheel, planar truss proof mass regenerate: J_P_net < 0")
    assert "while the planar truss draws energy" in text
    # one that regenerates, nothing that draws: the singular, and no claim about a draw
    one = [dict(r, J_P_net=-abs(r["J_P_net"])) for r in table if r["actuator"] in ("reaction_wheel", "planar_truss")]
    one = [dict(r, J_P_net=1.0) if r["actuator"] == "planar_truss" and r["initial"] == "mode1" else r for r in one]
    text = regeneration_sentence({"table": one, "primary_controller": "lqr"})
    assert text == ("Under LQR the reaction wheel regenerates: J_P_net < 0 from every start (its motors brake the "
                    "beam and return most of its energy, less the copper loss J_R, to the supply). ")
    assert regeneration_sentence({"table": [dict(r, J_P_net=abs(r["J_P_net"])) for r in table],
                                  "primary_controller": "lqr"}) == ""
    # a variation where the wheel returns more than the planar truss draws: named; a larger draw elsewhere: not
    t = pd.DataFrame({"actuator": ["planar_truss", "reaction_wheel", "proof_mass"] * 2,
                      "initial": ["mode2"] * 3 + ["mode3"] * 3,
                      "J_P_net": [99.1, -99.5, -98.0, 43.0, -98.8, 50.0]})
    flagged = _return_over_draw(t)
    # mode2: the wheel's return above the truss's draw; mode3: the wheel's 98.8 J return above 43 J, but the
    # proof mass draws 50 J > 43 J there: an exception that is not only a return against a draw
    assert flagged == [{"initial": "mode2", "actuator": "reaction_wheel", "J_P_net": -99.5,
                        "planar_truss_J_P_net": 99.1, "return_over_draw": True},
                       {"initial": "mode3", "actuator": "reaction_wheel", "J_P_net": -98.8,
                        "planar_truss_J_P_net": 43.0, "return_over_draw": False}]
    sens = {"sensitivity": {"findings_by_variation": [{"variation": "R_a = 1 Ohm", "return_over_draw": flagged}]}}
    assert ("under R_a = 1 Ohm (1 of its 2 exceptions; mode2: the reaction wheel returns 99.5 J"
            in return_sentence(sens))
    assert return_sentence({"sensitivity": {"findings_by_variation": [{"variation": "x"}]}}) == ""
    # a table of the planar truss alone (a one-case study), or two cases of one type: no crash, no exception
    alone = pd.DataFrame({"actuator": ["planar_truss"], "initial": ["mode1"], "J_P_net": [99.0]})
    assert _return_over_draw(alone) == []
    twice = pd.DataFrame({"actuator": ["planar_truss", "planar_truss", "proof_mass"], "initial": ["mode1"] * 3,
                          "J_P_net": [99.0, 120.0, -110.0]})
    assert _return_over_draw(twice) == []  # the truss's larger case (120 J) is above the proof mass's 110 J


def test_similar_energy_states_the_test_with_the_planar_truss_proof_mass():
    # Sec. 7.1 calls the truss proof mass inertia-type too: with it, Table 1's mode 2 (778 J against 94.2 and
    # 96.7 J) is the largest spread; the verdict (proof mass and wheel, as the test says) is unchanged
    f = next(f for f in findings(table1(), table1(), "J_P") if f["id"] == "inertial_similar_energy")
    assert f["study"]["holds"] is True
    assert f["study"]["numbers"]["ratio_with_planar_truss_proof_mass"] == pytest.approx(778 / 94.2)
    assert "largest ratio is 8.26 (mode2): the claim would fail" in f["study"]["text"]


def test_higher_modes_is_judged_on_J_D_and_states_the_damping_ratios_beside():
    # J_D falls 1 -> 2 -> 3 for every actuator (the study's reading: holds); the damping ratios rise for the
    # wheel only: stated beside, not judged
    from flexdamp.study.findings import higher_modes_better

    t = table1().copy()
    for k in ("proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass"):
        for i, jd in zip((1, 2, 3), (300.0, 100.0, 30.0)):
            t.loc[(t["actuator"] == k) & (t["initial"] == f"mode{i}"), "J_D"] = jd
    for i, (pm, rw) in enumerate(((0.01, 0.001), (0.009, 0.002), (0.011, 0.004)), 1):
        t[f"zeta_{i}"] = [pm if a == "proof_mass" else rw if a == "reaction_wheel" else 0.05 for a in t["actuator"]]
    f = higher_modes_better(t)
    assert f.holds is True
    assert "proof mass 0.01, 0.009, 0.011;" in f.text and "reaction wheel 0.001, 0.002, 0.004 (rising)" in f.text
    assert f.numbers["zeta.reaction_wheel.mode3"] == 0.004
    assert (f.numbers["zeta_rising"], f.numbers["zeta_judged"]) == (1, 4)  # the wheel alone
    from flexdamp.study.report import _zeta_note

    assert _zeta_note({"ours": {"numbers": f.numbers}}) == " on J_D; zeta rises for 1 of 4"
    assert _zeta_note({"ours": {"numbers": higher_modes_better(table1()).numbers}}) == ""
    assert "zeta" not in higher_modes_better(table1()).text  # Table 1 has no damping ratios
    # a rigid label among modes 1-3 (the root truss's mode 1): that actuator's zeta is not judged, and said so
    t["rigid_labels"] = ["1" if a == "planar_truss" else "" for a in t["actuator"]]
    g = higher_modes_better(t)
    assert "planar truss not judged (mode 1's label is a rigid motion, not its bending)" in g.text
    assert (g.numbers["zeta_rising"], g.numbers["zeta_judged"], g.numbers["zeta_rigid"]) == (1, 3, 1)
    assert "zeta.planar_truss.mode1" not in g.numbers and g.holds is True  # the verdict is J_D's
    assert _zeta_note({"ours": {"numbers": g.numbers}}) == " on J_D; zeta rises for 1 of 3 (1 not judged: a rigid label)"


def test_each_flip_names_its_largest_jd_move_and_whether_the_voltage_limit_takes_part():
    from flexdamp.study.report import moves_sentence

    def row(variation, kind, change, sat):
        return {"variation": variation, "actuator": kind, "initial": "mode1", "J_D_change": change,
                "saturated_time": sat}

    res = {"findings": [{"id": "a", "ours": {"holds": True}}],
           "sensitivity": {"findings_by_variation": [{"variation": "default", "a": True},
                                                     {"variation": "R_a = 1 Ohm", "a": False},
                                                     {"variation": "V_max = 50 V", "a": False},
                                                     {"variation": "still", "a": True}],
                           "rows": [row("default", "planar_truss", 0.0, 0.0), row("default", "proof_mass", 0.0, 0.4),
                                    row("R_a = 1 Ohm", "planar_truss", 0.703, 0.0),
                                    row("R_a = 1 Ohm", "proof_mass", -0.1, 0.5),
                                    row("V_max = 50 V", "planar_truss", 0.01, 0.0),
                                    row("V_max = 50 V", "proof_mass", 0.3, 0.9),
                                    row("still", "planar_truss", 5.0, 0.0)]}}
    text = moves_sentence(res)
    assert ("under R_a = 1 Ohm, the planar truss's mode1 J_D, +70 % (saturated 0 s, at the default 0 s: neither run "
            "reaches the voltage limit, so the move is the LQR design's on the changed plant)") in text
    assert "under V_max = 50 V, the proof mass's mode1 J_D, +30 % (saturated 0.9 s, at the default 0.4 s: the " \
           "voltage limit takes part)" in text
    assert "still" not in text  # flips nothing: not named, however large its move
    # a record from before the sensitivity rows carried their saturated time: no claim
    old = {**res, "sensitivity": {**res["sensitivity"], "rows": [{k: v for k, v in r.items() if k != "saturated_time"}
                                                                 for r in res["sensitivity"]["rows"]]}}
    assert moves_sentence(old) == ""
    nan = {**res, "sensitivity": {**res["sensitivity"], "rows": [dict(r, saturated_time=float("nan"))
                                                                 if r["variation"] == "R_a = 1 Ohm" else r
                                                                 for r in res["sensitivity"]["rows"]]}}
    assert "R_a" not in moves_sentence(nan) and "V_max = 50 V" in moves_sentence(nan)  # no claim without it


def test_the_sensitivity_says_which_assumed_constants_it_moved_and_which_it_left():
    from flexdamp.study.report import varied_sentence

    params = [{"parameter": p, "source": "assumed"} for p in
              ("beam.length", "motor.R_a", "planar_truss.link_pivot_inertia", "planar_truss.d",
               "control.energy_weight", "study.cases.proof_mass.nodes")] + [{"parameter": "motor.K_T", "source": "study"}]
    rows = [{"parameter": p, "controller": "lqr", "variation": v} for p, v in
            (("(default)", "default"), ("motor.R_a", "R_a = 1 Ohm"), ("motor.R_a", "R_a = 5 Ohm"),
             ("motor.R_a", "R_a = 1 Ohm"), ("truss link inertias", "link inertias x2"),
             ("study.cases.proof_mass.nodes", "nodes 1,2,3"), ("study.cases.reaction_wheel.nodes", "nodes 1,2,3"))]
    text = varied_sentence({"scenario": {"parameters": params}, "sensitivity": {"rows": rows}})
    # each with the values tried (once each), beside the plausible range where parameters.md has one
    assert "are wider: a flip further out is not excluded): motor.R_a (R_a = 1 Ohm, R_a = 5 Ohm; calibration " \
           "range 0.5-20 Ohm); the truss links' inertias (link inertias x2); the proof mass and reaction wheel " \
           "units' nodes" in text
    # what was assumed and not moved is named; the energy LQR's weight does not enter LQR runs; K_T is the study's
    assert text.endswith("Left at their values: beam.length, planar_truss.d.")


def test_a_peak_is_called_raised_only_inside_its_band_and_beyond_rounding():
    from flexdamp.study.report import RAISED_DB, frequency_blocks

    def peak(mode, red, edge):
        return {"actuator": "planar_truss", "mode": mode, "peak_reduction_dB": red, "open_peak_at_edge": edge,
                "closed_peak_at_edge": edge, "natural_frequency_hz": float(mode), "open_peak_dB": -80.0,
                "open_peak_hz": float(mode), "closed_peak_dB": -80.0 - red, "closed_peak_hz": float(mode)}

    record = {"disturbance": "force", "unit": "m/N", "controller": "lqr", "f_min_hz": 0.01, "f_max_hz": 300.0,
              "peaks": [peak(1, 20.0, False), peak(2, -4.9, True), peak(3, -3.0, False), peak(4, -RAISED_DB / 2, False)]}
    body, _ = frequency_blocks(record, None, None)
    text = " ".join(b[1] for b in body if b[0] == "p")
    # a band edge's rise is the flank of a neighbouring mode: named, marked as such; a rounding's is not named
    assert (f"raises the response by more than {RAISED_DB:g} dB at: planar truss modes 2*, 3 (* a band edge: the "
            "flank of a neighbouring or moved mode, not a peak)") in text


def test_the_frequency_summary_compares_closed_loops_over_the_whole_band_and_names_where_the_loop_softens():
    """On curves built by hand: the largest closed-loop magnitude includes the band's ends (a mechanism's
    compliance grows toward 0 Hz), and the bands where closed is above open are found to the grid point."""
    import numpy as np
    import pandas as pd

    from flexdamp.study.frequency import largest_response, raised_bands
    from flexdamp.study.report import RAISED_DB, frequency_blocks

    f = np.geomspace(0.05, 100.0, 401)
    open_dB = -40.0 - 20 * np.log10(f / 0.05)  # a mechanism: compliance falling with frequency
    closed_dB = open_dB + np.where((f > 0.1) & (f < 2.0), 3.0, -1.0)  # softer on 0.1-2 Hz only
    closed_dB[np.argmin(abs(f - 10.0))] += 2.0  # one grid point: a rounding, not a band
    rows = [{"actuator": "planar_truss", "loop": loop, "frequency_hz": x, "magnitude_dB": m}
            for loop, curve in (("open", open_dB), ("closed", closed_dB)) for x, m in zip(f, curve)]
    table = pd.DataFrame(rows)
    (lo, hi), = raised_bands(table, "planar_truss", RAISED_DB)
    assert lo == f[f > 0.1][0] and hi == f[f < 2.0][-1]
    assert largest_response(table, "planar_truss") == (pytest.approx(closed_dB[0]), 0.05)
    assert raised_bands(table, "proof_mass", RAISED_DB) == [] and largest_response(table, "proof_mass") is None
    record = {"disturbance": "force", "unit": "m/N", "controller": "lqr", "f_min_hz": 0.05, "f_max_hz": 100.0,
              "closed_largest": {"planar_truss": {"dB": closed_dB[0], "Hz": 0.05},
                                 "proof_mass": {"dB": -60.0, "Hz": 0.8}},
              "raised_bands_hz": {"planar_truss": [(lo, hi)], "proof_mass": []},
              "peaks": [{"actuator": "proof_mass", "mode": 1, "peak_reduction_dB": 30.0, "open_peak_at_edge": False,
                         "closed_peak_at_edge": False, "natural_frequency_hz": 0.8, "open_peak_dB": -30.0,
                         "open_peak_hz": 0.8, "closed_peak_dB": -60.0, "closed_peak_hz": 0.8}]}
    body, _ = frequency_blocks(record, None, None)
    text = " ".join(b[1] for b in body if b[0] == "p")
    assert ("lowest first (what is left to respond, dB re 1 m/N; the systems compare on it): proof mass -60 dB at "
            "0.8 Hz; planar truss -41 dB at 0.05 Hz (largest at the lowest frequency drawn)") in text
    assert f"over: planar truss {lo:.3g}-{hi:.3g} Hz: there the loop softens the structure" in text


def test_the_damping_table_shows_the_open_loop_once_and_says_how_slow_a_real_pole_is():
    from flexdamp.study.report import _damping_caption, _damping_rows

    def rec(ctrl, mode, zo, zc, fo, fc, tau_o=None, tau_c=None):
        return {"actuator": "planar_truss", "controller": ctrl, "mode": mode, "zeta_open": zo, "zeta_closed": zc,
                "f_open_hz": fo, "f_closed_hz": fc, "time_constant_open_s": tau_o, "time_constant_closed_s": tau_c}

    d = [rec("lqr", 1, 1.0, 1.0, 0.1, 0.02, 1.6, 8.0), rec("lqr", 2, 0.2, 0.1, 4.0, 5.0),
         rec("energy_lqr", 1, 1.0, 0.5, 0.1, 0.3, 1.6), rec("energy_lqr", 2, 0.2, 0.3, 4.0, 5.0)]
    rows = _damping_rows(d, [1, 2])
    assert [r[1] for r in rows] == ["open loop (V = 0)", "lqr", "energy_lqr"]  # the open loop once
    assert rows[0][2:] == ["1", "0.2"] and rows[2][2:] == ["0.5", "0.3"]
    text = _damping_caption(d)
    assert "planar truss (open loop) mode 1: real, |lambda|/2pi = 0.1 Hz, time constant 1.6 s" in text
    assert "planar truss (lqr) mode 1: real, |lambda|/2pi = 0.02 Hz, time constant 8 s" in text
    assert text.count("open loop) mode 1") == 1 and "(energy_lqr) mode 1" not in text


def test_the_frequency_appendix_maps_its_mode_numbers_to_the_damping_tables_where_they_differ():
    from flexdamp.study.report import mode_numbering

    def peak(kind, mode, f):
        return {"actuator": kind, "mode": mode, "natural_frequency_hz": f}

    def label(kind, mode, f, zeta=0.01):
        return {"actuator": kind, "controller": "lqr", "mode": mode, "f_open_hz": f, "zeta_open": zeta}

    record = {"peaks": [peak("proof_mass", 1, 0.79), peak("proof_mass", 2, 4.96),
                        peak("planar_truss", 1, 3.685), peak("planar_truss", 2, 28.6)]}
    damping = [label("proof_mass", 1, 0.7905), label("proof_mass", 2, 4.96),
               label("planar_truss", 1, 0.139, zeta=1.0), label("planar_truss", 2, 3.69)]
    text = mode_numbering(record, damping, "lqr")
    assert text == ("Mode numbers here and in the damping table (labelled by the locked-actuator modes) differ for "
                    "planar truss: open-loop mode 1 (3.685 Hz) = the damping table's mode 2, open-loop mode 2 "
                    "(28.6 Hz) = no mode of the damping table.")
    assert mode_numbering({"peaks": record["peaks"][:2]}, damping, "lqr") == ""  # the same numbers: nothing to say


def test_every_results_csv_column_is_defined_with_its_unit(study_dir):
    """table1.csv beside table1_columns.csv: every column named, none left to the fallback, the indices in
    their units."""
    t = pd.read_csv(study_dir / "table1.csv")
    cols = pd.read_csv(study_dir / "table1_columns.csv", keep_default_na=False)
    assert list(cols["column"]) == list(t.columns)
    assert not cols["description"].str.startswith("a scenario parameter").any()
    unit = dict(zip(cols["column"], cols["unit"]))
    assert (unit["J"], unit["J_P_abs"], unit["J_D"], unit["saturated_time"]) == ("-", "J", "J s", "s")


def test_the_opening_says_what_this_run_compared():
    from flexdamp.study.report import compared_sentence

    rows = [{"actuator": k, "controller": "lqr", "initial": i} for k in ("proof_mass", "reaction_wheel")
            for i in ("mode1", "all")]
    res = {"scenario": {"description": "free-free beam", "parameters": [{"parameter": "beam.boundary",
                                                                         "value": "free"}]}, "table": rows}
    assert compared_sentence(res) == (
        "**What was compared.** Free-free beam. Each of the two actuator systems (proof mass and reaction wheel) is "
        "driven by the same DC motor under full-state LQR with voltage saturation and damps the free-floating "
        "truss-beam from two initial conditions (mode1, all); our numbers are set beside Clark's Table 1 (a "
        "cantilever's: beside a free-floating beam a reference, not a target), and his findings of Sec. 7.1 tested "
        "on both.")


def test_frequency_csv_names_the_trusses_nodes_as_the_results_tables_do(tmp_path, capsys):
    from flexdamp.cli import main

    assert main(["frequency", "-a", "planar_truss", "-a", "planar_truss_proof_mass", "-c", "lqr", "-q",
                 "-o", str(tmp_path)]) == 0
    t = pd.read_csv(tmp_path / "frequency.csv", dtype={"nodes": str})
    assert t.groupby("actuator")["nodes"].first().to_dict() == {"planar_truss": "0", "planar_truss_proof_mass": "4"}


def test_the_findings_say_what_J_D_does_not_see_where_a_closed_loop_is_slow_and_real():
    from flexdamp.study.report import rigid_caveat

    def rec(kind, ctrl, tau):
        return {"actuator": kind, "controller": ctrl, "time_constant_closed_s": tau}

    res = {"primary_controller": "lqr", "damping": [rec("planar_truss", "lqr", 8.59), rec("planar_truss", "lqr", 5.1),
                                                    rec("proof_mass", "lqr", None), rec("planar_truss", "energy_lqr", 153.0),
                                                    rec("reaction_wheel", "lqr", 0.5)]}
    text = rigid_caveat(res)
    assert "(the planar truss's slowest, 8.59 s; the damping table)" in text and "Fig. 13" in text
    assert "reaction wheel" not in text and "153" not in text  # faster than 1 s; another controller's
    assert rigid_caveat({"primary_controller": "lqr", "damping": [rec("proof_mass", "lqr", None)]}) == ""


def test_the_energy_lqr_table_says_where_its_real_poles_are_slower_than_lqrs():
    from flexdamp.study.report import _slow_beside

    def rec(kind, ctrl, tau):
        return {"actuator": kind, "controller": ctrl, "time_constant_closed_s": tau}

    res = {"primary_controller": "lqr", "damping": [rec("planar_truss", "lqr", 8.59), rec("planar_truss", "energy_lqr", 153.0),
                                                    rec("proof_mass", "energy_lqr", 2.0), rec("proof_mass", "lqr", 3.0)]}
    assert _slow_beside(res) == (" A J_D_vs_lqr below 1 does not see slow real poles (What J_D does not see, above): "
                                 "under energy LQR the planar truss's slowest has a time constant of 153 s (LQR: 8.59 s).")
    assert _slow_beside({"primary_controller": "lqr", "damping": res["damping"][2:]}) == ""  # faster than LQR's


def test_the_energy_lqr_table_is_energy_lqr_over_lqr_under_its_own_names():
    """results.json's energy_lqr_vs_lqr rows and the report's table: J_vs_lqr ... = energy_lqr / lqr of the same
    actuator and initial (not table1.csv's *_ratio, ours / Table 1), the header and caption naming them."""
    import pandas as pd

    from flexdamp.study.report import _energy_lqr_gain, render_blocks

    def row(kind, ctrl, ini, J, jp, jd):
        return {"actuator": kind, "controller": ctrl, "initial": ini, "J": J, "J_P_abs": jp, "J_D": jd,
                "J_ratio": 99.0, "J_P_abs_ratio": 99.0, "J_D_ratio": 99.0}

    table = pd.DataFrame([row("proof_mass", "lqr", "mode1", 2.0, 4.0, 8.0),
                          row("proof_mass", "energy_lqr", "mode1", 3.0, 1.0, 2.0),
                          row("proof_mass", "lqr", "all", 5.0, 5.0, 5.0),
                          row("reaction_wheel", "energy_lqr", "all", 1.0, 1.0, 1.0)])  # no lqr row: left out
    gain = _energy_lqr_gain(table)
    assert gain == [{"id": "proof_mass|mode1", "actuator": "proof_mass", "initial": "mode1",
                     "J_vs_lqr": 1.5, "J_P_abs_vs_lqr": 0.25, "J_D_vs_lqr": 0.25}]
    res = {"scenario": {"name": "x", "description": "d", "parameters": []}, "findings": [], "thresholds":
           {"far_better_factor": 5, "similar_ratio": 1.5}, "jp_column_beside_table1": "J_P_abs", "table": [],
           "damping": [], "primary_controller": "lqr", "simulation": {"t_record": 1, "t_max": 1},
           "energy_lqr_vs_lqr": gain, "diagnostics": {"riccati_residual": {}, "riccati_residual_max": None,
                                                      "energy_audit_max_abs": None}, "software": {}}
    blocks = render_blocks(res, [], None)
    tables = [b for b in blocks if b[0] == "table" and "J_vs_lqr" in b[1]]
    assert len(tables) == 1
    _, hdr, rows = tables[0]
    assert hdr == ["actuator", "initial", "J_vs_lqr", "J_P_abs_vs_lqr", "J_D_vs_lqr"]
    assert [float(v) for v in rows[0][2:]] == [1.5, 0.25, 0.25]
    text = " ".join(b[1] for b in blocks if b[0] == "p")
    assert "J_vs_lqr: J under energy_lqr / J under lqr" in text


def test_the_damping_caption_says_the_shorted_open_loop_is_only_neutrally_stable(study_dir):
    """Against the plant: each system's A (V = 0) has as many zero eigenvalues as the report says (the
    actuators' free positions: three units, three positions)."""
    import numpy as np

    from flexdamp.study.cases import prepare
    from flexdamp.study.report import _neutral_sentence

    res = json.loads((study_dir / "results.json").read_text())
    zero = res["open_loop_zero_eigenvalues"]
    sc = load_scenario(study_dir.parent / "tiny.toml")
    for kind, n in zero.items():
        plant, _ = prepare(sc, kind)
        ev = np.linalg.eigvals(plant.A)
        assert n == int(np.sum(np.abs(ev) < 1e-6)) == plant.n_motors, kind  # one free position per motor
    assert f"proof mass {zero['proof_mass']} zero eigenvalues" in _neutral_sentence(zero)
    assert _neutral_sentence({"proof_mass": 0}) == ""


def test_a_label_that_hardly_bends_the_beam_is_marked_rigid_in_the_damping_table_and_said():
    from flexdamp.metrics import RIGID_BENDING as RIGID_LABEL
    from flexdamp.study.report import _damping_caption, _damping_rows

    def rec(kind, mode, bend, bend_open):
        return {"actuator": kind, "controller": "lqr", "mode": mode, "zeta_open": 0.2, "zeta_closed": 1.0,
                "f_open_hz": 0.1, "f_closed_hz": 0.0185, "bending_ratio": bend, "bending_ratio_open": bend_open,
                "time_constant_open_s": None, "time_constant_closed_s": None}

    damping = [rec("planar_truss", 1, 2e-7, 6.7e-4), rec("planar_truss", 2, 1.08, 0.49),
               rec("proof_mass", 1, RIGID_LABEL, float("nan"))]
    rows = {(r[0], r[1]): r[2:] for r in _damping_rows(damping, [1, 2])}
    assert rows[("planar truss", "lqr")] == ["1 (rigid)", "1"]
    assert rows[("planar truss", "open loop (V = 0)")] == ["0.2 (rigid)", "0.2"]
    assert rows[("proof mass", "lqr")][0] == "1"  # at the threshold: not below it
    text = _damping_caption(damping)
    assert ("planar truss (open loop) mode 1 (bending ratio 0.00067); planar truss (lqr) mode 1 (bending ratio "
            "2e-07)") in text
    assert "proof mass" not in text.split("Labels that are")[1] and "mode 2" not in text
    assert "Labels that are" not in _damping_caption(damping[1:])
    assert "Labels far above" not in text
    fast = _damping_caption([rec("proof_mass", 2, 1.2, 4584.0)])
    assert "Labels far above their mode" in fast and "proof mass (open loop) mode 2 (bending ratio 4.6e+03)" in fast


def test_the_key_numbers_show_each_systems_peak_current_from_all(study_dir):
    # the column beside the saturated time: the 'all' rows' peak_current of table1.csv, row by row
    import pandas as pd

    from flexdamp.study.report import _f

    md = (study_dir / "report.md").read_text().splitlines()
    at = next(i for i, line in enumerate(md) if line.startswith("| actuator | J_D ours"))
    assert md[at].rstrip(" |").endswith("saturated time (s) | peak current (A)")
    shown = [line.strip("| ").split(" | ")[-1] for line in md[at + 2:] if line.startswith("|")][:4]
    t = pd.read_csv(study_dir / "table1.csv")
    rows = t[(t["initial"] == "all") & (t["controller"] == "lqr")]
    assert shown == [_f(v) for v in rows["peak_current"]] and (rows["peak_current"] > 0).all()


def test_the_reports_opt_in_sections_say_what_the_options_help_says():
    """The report's sentence on the opt-in sections and `flexdamp study --help` name the same durations."""
    import typer

    import flexdamp.cli as cli
    from flexdamp.study.report import OPT_IN_SENTENCE

    study = typer.main.get_command(cli._app.app).commands["study"]
    helps = {p.name: p.help for p in study.params if p.name in ("realism", "practical")}
    parts = dict(re.findall(r"`flexdamp study --(\w+)` \(([^)]*)\)", OPT_IN_SENTENCE))
    assert set(parts) == set(helps) == {"realism", "practical"}
    for name, help_text in helps.items():
        duration = re.search(r"Radau runs: ([^)]*)\)", help_text).group(1)
        assert parts[name].endswith(f"Radau runs: {duration}"), name
        for effect in ("slew rate", "inductance") if name == "realism" else ("robustness to unmodelled modes",):
            assert effect in parts[name] and effect in help_text


def test_a_flip_that_only_weighs_a_return_against_a_draw_is_named_so():
    from flexdamp.study.report import sensitivity_sentence

    def res(weighed):
        rows = [{"initial": "mode2", "actuator": "reaction_wheel", "J_P_net": -99.5, "planar_truss_J_P_net": 99.1,
                 "return_over_draw": weighed}]
        return {"findings": [{"id": "planar_truss_most_energy", "ours": {"holds": True}}],
                "sensitivity": {"findings_by_variation": [
                    {"variation": "default", "planar_truss_most_energy": True},
                    {"variation": "R_a = 1 Ohm", "planar_truss_most_energy": False, "return_over_draw": rows}]}}

    assert "most energy on |J_P_net|: a return weighed against a draw)" in sensitivity_sentence(res(True))
    assert sensitivity_sentence(res(False)).endswith("flips 1 (planar truss most energy).")
