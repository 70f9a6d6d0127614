"""The study's figures: every file written and non-empty, legends in words, legible fonts."""

import re

import matplotlib.text as mtext
import pytest

from support import TINY
from flexdamp.study import figures, load_scenario, plots
from flexdamp.study.frequency import study_frequency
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
    texts, frame = [], {}  # every text drawn into the current figure (text, box); its canvas and panels as drawn
    text_draw = mtext.Text.draw

    def draw(self, renderer):
        if self.get_visible() and self.get_text().strip():
            texts.append((self.get_text(), self.get_window_extent(renderer)))
        fig = self.get_figure(root=True)
        frame.setdefault("canvas", fig.bbox.frozen())  # at the saving dpi (closing the figure resets it)
        frame.setdefault("panels", [ax.bbox.frozen() for ax in fig.axes])
        return text_draw(self, renderer)

    mp.setattr(mtext.Text, "draw", draw)
    for mod in (figures, plots):
        orig = mod._save

        def save(fig, path, _orig=orig, **kw):
            seen[path.name if hasattr(path, "name") else str(path)] = {
                "legends": plots.legend_texts(fig),
                "sizes": [t.get_fontsize() for t in fig.findobj(match=lambda a: hasattr(a, "get_text")
                                                                 and hasattr(a, "get_fontsize"))
                          if t.get_text().strip() and t.get_visible()],
                "ylabels": [ax.get_ylabel() for ax in fig.axes],
                "xlabels": [ax.get_xlabel() for ax in fig.axes]}
            texts.clear()
            frame.clear()
            got = _orig(fig, path, **kw)  # draws the figure
            seen[path.name if hasattr(path, "name") else str(path)].update(texts=list(texts), **frame)
            return got

        mp.setattr(mod, "_save", save)
    try:
        figs = figures.study_figures(d / "out", run, sens, frequency=study_frequency(run))
    finally:
        mp.undo()
    return figs, seen


def test_every_figure_written_and_non_empty(drawn):
    figs, seen = drawn
    names = {p.name for _, p in figs}
    assert {"fig10_initial_shape.png", "indices.png", "damping.png", "sensitivity.png", "frequency.png"} <= names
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


def _overlap(a, b) -> float:
    """Overlap (px) of two boxes in their narrower direction (0: apart, or touching within 1 px)."""
    return max(0.0, min(min(a.x1, b.x1) - max(a.x0, b.x0), min(a.y1, b.y1) - max(a.y0, b.y0)) - 1.0)


def test_no_text_cut_or_overlapping(drawn):
    """The figures' fixed margins (no tight_layout) hold what they must: every drawn text
    inside the canvas, no two texts on each other, no text across a panel's frame (tick
    labels outside their panel, values and legends inside)."""
    _, seen = drawn
    for name, got in seen.items():
        canvas, boxes = got["canvas"], got["texts"]
        for text, box in boxes:
            assert (box.x0 >= canvas.x0 - 1 and box.y0 >= canvas.y0 - 1 and box.x1 <= canvas.x1 + 1
                    and box.y1 <= canvas.y1 + 1), f"{name}: {text!r} cut at the edge"
            for panel in got["panels"]:
                inside = (box.x0 >= panel.x0 - 1 and box.x1 <= panel.x1 + 1 and box.y0 >= panel.y0 - 1
                          and box.y1 <= panel.y1 + 1)
                assert inside or not _overlap(box, panel), f"{name}: {text!r} across a panel's frame"
        for i, (s, a) in enumerate(boxes):
            for t, b in boxes[i + 1:]:
                assert not _overlap(a, b), f"{name}: {s!r} on {t!r}"


def test_a_reused_figure_draws_the_same_file_as_a_fresh_one(tmp_path):
    """Figures of one make are drawn in turn on one figure (plots.clear_data between them): the
    second file must be byte for byte the file that figure drawn alone makes."""
    from flexdamp.plant import assemble

    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    sc = load_scenario(p)
    beam = sc.beam()
    bare = assemble(beam, [])
    wheel, truss = (assemble(beam, sc.actuators(kind)) for kind in ("reaction_wheel", "planar_truss"))
    alone = plots.plot_mode_shapes(tmp_path / "alone.png", bare, truss, 3, "truss")
    first, second = plots.plot_mode_shape_figures([(tmp_path / "first.png", bare, wheel, 3, "wheel"),
                                                   (tmp_path / "second.png", bare, truss, 3, "truss")])
    assert second.read_bytes() == alone.read_bytes()
    assert first.read_bytes() != second.read_bytes()


@pytest.mark.parametrize("kind", ["proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass"])
def test_the_figures_series_draw_their_curves_within_1pct(kind):
    # Figs. 11-15 draw E, the tip deflection and the truss coordinates as lines between samples every
    # SERIES_DT: over the first second of the all-mode run (where the fast modes are strongest), those
    # lines stay within 1 % of each curve's peak of the same run sampled ten times finer
    import numpy as np

    from flexdamp.study.cases import prepare, run_case
    from flexdamp.study.results import SERIES_DT

    sc = load_scenario(None)
    case = next(c for c in sc.cases() if c.actuator == kind)
    prep = prepare(sc, kind, case.nodes, controller="lqr")
    frames = [run_case(sc, kind, case.nodes, "all", prepared=prep, controller="lqr", t_max=1.0, t_record=1.0,
                       power_split=False, out_dt=dt).result.to_dataframe() for dt in (SERIES_DT, SERIES_DT / 10)]
    drawn, fine = frames
    cols = ["E", "tip"] + [c for c in fine.columns if c.endswith((".Z_x", ".Z_y", ".theta")) and not c.startswith("d(")]
    for c in cols:
        line = np.interp(fine["t"], drawn["t"], drawn[c])
        assert np.max(np.abs(line - fine[c])) <= 0.01 * np.abs(fine[c]).max(), c


def test_voltage_strip_names_each_drive_and_marks_a_short_stretch(tmp_path, monkeypatch):
    # the planar truss's three links of one unit, and a proof mass saturated for a fraction of a millisecond
    from flexdamp.study import run_case

    sc = load_scenario(None)
    got = {}

    def save(fig, path, **kw):
        strip = fig.axes[-1]
        got[path.name] = ([t.get_text() for t in strip.get_yticklabels()], strip.lines)
        return path

    monkeypatch.setattr(plots, "_save", save)
    truss = run_case(sc, "planar_truss", None, "all")
    plots.plot_voltage(tmp_path / "truss.png", truss.plant, truss.result)
    assert got["truss.png"][0] == [f"planar truss 1: link {k}" for k in (1, 2, 3)]
    pm = run_case(sc, "proof_mass", None, "mode1")
    short = pm.result.saturated_intervals(2)
    assert short.size and (short[:, 1] - short[:, 0]).max() < 1e-3  # narrower than a pixel of a 100 s axis
    plots.plot_voltage(tmp_path / "pm.png", pm.plant, pm.result)
    labels, lines = got["pm.png"]
    assert labels == ["proof mass 1", "proof mass 2", "proof mass 3"]
    ticks = [ln for ln in lines if ln.get_marker() == "|"]
    assert sorted(float(x) for ln in ticks for x in ln.get_xdata()) == sorted(
        float(x) for k in range(3) for x in pm.result.saturated_intervals(k)[:, 0])


def test_mode_shapes_share_one_sign_convention_and_a_panel_names_shapes_drawn_on_each_other():
    """Fig. 2: every shape scaled to a largest |w| of 1 with the tip positive (when the tip moves), so a
    shape the actuators barely change lies on the bare beam's; the panel then says which coincide."""
    import numpy as np

    from flexdamp.scenario import ScenarioBuilder

    build = ScenarioBuilder(load_scenario(None))
    plant = build.plant("proof_mass", None)
    x = np.linspace(0.0, plant.beam.length, 201)
    for y in (f_y[1] for f_y in plots._shapes_along(plant, plant.locked_modes(), 6, x)):
        assert np.max(np.abs(y)) == pytest.approx(1.0)
        assert y[-1] > 0 or abs(y[-1]) < plots._TIP_SIGN_SHARE
    y = np.sin(x)
    same = [("bare beam", "k", [(1.0, y)]), ("actuators locked", "b", [(1.1, y + 0.004)]),
            ("actuators free", "r", [(1.2, -y)])]
    assert plots._coincide(same, 0) == "actuators locked: the bare beam's shape (within 0.004 of the peak)"
    assert plots._coincide(same[:2], 0) == "the 2 shapes coincide (within 0.004 of the peak)"
    assert plots._coincide([same[0], same[2]], 0) == ""
