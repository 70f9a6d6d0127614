"""The study's figures: every file written and non-empty, legends in words, legible fonts."""

import re

import pytest

from support import TINY
from flexdamp.study import figures, load_scenario, plots
from flexdamp.study.results import run_study
from flexdamp.study.sensitivity import Variation, run_sensitivity

#: Axes of categories or counts: no unit to state.
CATEGORICAL = {"initial condition", "beam mode number"}
RAW_ID = re.compile(r"\[\d+\]\.|\b[a-z]+_[a-z_]+\[|planar_truss|proof_mass|reaction_wheel")


def test_describe_coordinate_in_words_with_units():
    assert plots.describe_coordinate("planar_truss[1].Z_x") == "plate lateral Z_x (m)"
    assert plots.describe_coordinate("planar_truss[1].theta") == "plate rotation theta (rad)"
    assert plots.describe_coordinate("reaction_wheel[2].theta", unit=True) == "reaction wheel 2: wheel rotation theta (rad)"
    assert plots.describe_coordinate("proof_mass[3].x") == "proof-mass stroke x (m)"
    assert plots.describe_coordinate("planar_truss[1].link2", unit=True) == "planar truss 1: link 2"
    assert plots.describe_coordinate("Z_y") == "plate axial Z_y (m)"


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """Every figure of a tiny study with a small sensitivity table; the figure objects as saved."""
    d = tmp_path_factory.mktemp("figs")
    p = d / "tiny.toml"
    p.write_text(TINY)
    sc = load_scenario(p)
    run = run_study(sc, ["lqr"])
    var = [Variation("motor.R_a", f"R_a = {v:g} Ohm", {"motor": {"R_a": v}}) for v in (1.0, 5.0)]
    sens = run_sensitivity(p, sc, run.table, var, initials=["all"])
    seen = {}
    mp = pytest.MonkeyPatch()
    for mod in (figures, plots):
        orig = mod._save

        def save(fig, path, _orig=orig):
            seen[path.name if hasattr(path, "name") else str(path)] = {
                "legends": plots.legend_texts(fig),
                "sizes": [t.get_fontsize() for t in fig.findobj(match=lambda a: hasattr(a, "get_text")
                                                                 and hasattr(a, "get_fontsize"))
                          if t.get_text().strip() and t.get_visible()],
                "ylabels": [ax.get_ylabel() for ax in fig.axes],
                "xlabels": [ax.get_xlabel() for ax in fig.axes]}
            return _orig(fig, path)

        mp.setattr(mod, "_save", save)
    try:
        figs = figures.study_figures(d / "out", run, sens)
    finally:
        mp.undo()
    return figs, seen


def test_every_figure_written_and_non_empty(drawn):
    figs, seen = drawn
    names = {p.name for _, p in figs}
    assert {"fig10_initial_shape.png", "indices.png", "damping.png", "sensitivity.png"} <= names
    assert any(n.startswith("fig02_modes_") for n in names)
    for cap, p in figs:
        assert p.is_file() and p.stat().st_size > 1000, p
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert cap and p.name in seen


def test_legends_in_words_no_raw_ids(drawn):
    _, seen = drawn
    for name, got in seen.items():
        assert got["legends"], f"{name}: no legend"
        for text in got["legends"]:
            assert not RAW_ID.search(text), f"{name}: legend {text!r} shows an internal id"


def test_axis_labels_with_units_and_legible_fonts(drawn):
    _, seen = drawn
    for name, got in seen.items():
        assert min(got["sizes"]) >= 9, f"{name}: text below 9 pt"
        for lab in got["ylabels"] + got["xlabels"]:
            if lab and lab not in CATEGORICAL:
                assert "(" in lab and ")" in lab, f"{name}: axis label {lab!r} without a unit"
        assert any(got["xlabels"]), name


def test_fig2_caption_names_the_layout(drawn):
    figs, _ = drawn
    caps = [c for c, p in figs if p.name.startswith("fig02_")]
    assert caps and all(" at node" in c for c in caps)
