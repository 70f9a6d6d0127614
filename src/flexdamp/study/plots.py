"""PNG plots: mode shapes, energy and tip deflection versus time, actuator coordinates.

Matplotlib runs on the ``Agg`` backend (files only, no display needed).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter, NullFormatter  # noqa: E402
import numpy as np  # noqa: E402

from ..outputs import atomic_path  # noqa: E402
from ..plant import Plant  # noqa: E402
from ..simulate import SimulationResult  # noqa: E402
from ..structure import Modes  # noqa: E402

__all__ = ["plot_mode_shapes", "plot_mode_shape_figures", "plot_energy", "plot_tip", "plot_voltage",
           "plot_actuator_coordinates", "save_png", "clear_data", "place_axes", "coordinate_unit",
           "describe_coordinate", "describe_unit", "describe_layout", "legend_texts", "FONT", "styled",
           "plot_frequency_response"]

#: Font sizes (pt) of every study figure: legible at the report's display width (figures are
#: saved at most ~11.5 in wide at 100 dpi, so the browser shows them at 1:1 or larger).
FONT = {"font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "xtick.labelsize": 10,
        "ytick.labelsize": 10, "legend.fontsize": 10, "figure.titlesize": 13}


#: The other settings of every study figure. A title sits at the top of its axes: matplotlib's
#: automatic placement measures every y tick label once per title, to dodge a y offset text
#: that would have to reach under a centred title (an eighth of the study's figures' time, profiled).
_RC = {"axes.titley": 1.0, "figure.dpi": 100}


def styled(func):
    """Run a figure function with :data:`FONT` (a context: other users of matplotlib keep theirs)."""
    import functools

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with plt.rc_context({**FONT, **_RC}):
            return func(*args, **kwargs)

    return wrapper


#: PNG text chunks of every figure: no dates (reproducible files), no library version.
PNG_META = {"Software": "flexdamp"}
#: This module's figures' resolution (dots per inch); set at their creation, so that their layout
#: is measured with the renderer that draws them (matplotlib keeps text sizes per renderer).
_DPI = 110
#: zlib level of the PNGs: 3 takes 40 % less time than the default 6, the files 1 % larger (measured).
PNG_COMPRESS = 3


def save_png(fig, path: str | Path, dpi: float, keep: bool = False) -> Path:
    """Draw ``fig`` at ``dpi`` and write it as an RGB PNG (atomically); closes ``fig`` (unless ``keep``).

    ``fig.savefig`` writes RGBA; every figure here is opaque, and without the alpha channel
    a file takes a quarter less to compress. Its layout is set before (:func:`place_axes`):
    no layout engine (savefig would draw a figure with one twice).
    """
    from PIL import Image, PngImagePlugin

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fig.set_layout_engine(None)
        fig.set_dpi(dpi)
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        img = Image.frombuffer("RGBA", (rgba.shape[1], rgba.shape[0]), rgba, "raw", "RGBA", 0, 1)
        if rgba[..., 3].min() == 255:
            img = img.convert("RGB")
        info = PngImagePlugin.PngInfo()
        for key, value in PNG_META.items():
            info.add_text(key, value)
        with atomic_path(path) as tmp:
            img.save(tmp, format="png", compress_level=PNG_COMPRESS, dpi=(dpi, dpi), pnginfo=info)
    except BaseException:
        plt.close(fig)
        raise
    if not keep:
        plt.close(fig)
    return path


def clear_data(fig) -> None:
    """Empty ``fig``'s panels of what was drawn on them (lines, collections, patches, texts,
    legends) for the next figure of the same make: the panels, their labels and ticks stay
    (creating them is a quarter of a small figure's time); the limits follow the new data."""
    for ax in fig.axes:
        for artist in [*ax.lines, *ax.collections, *ax.patches, *ax.texts]:
            artist.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
        ax.relim()
        ax.set_prop_cycle(None)
        ax.autoscale(True)


def _renderer(fig):
    return fig.canvas.get_renderer()


def text_inches(fig, texts) -> tuple[float, float]:
    """Largest width and height (in) of the non-empty ``texts`` (matplotlib ``Text`` objects) as drawn."""
    r = _renderer(fig)
    boxes = [t.get_window_extent(r) for t in texts if t.get_visible() and t.get_text()]
    return (max((b.width for b in boxes), default=0.0) / fig.dpi, max((b.height for b in boxes), default=0.0) / fig.dpi)


def ytick_inches(axes) -> float:
    """Width (in) of the widest y tick label shown on any of ``axes`` (major and minor)."""
    texts = []
    for ax in axes:
        lo, hi = sorted(ax.get_ylim())
        span = (hi - lo) * 1e-9
        for lab in ax.yaxis.get_majorticklabels() + ax.yaxis.get_minorticklabels():
            y = lab.get_position()[1]
            if lo - span <= y <= hi + span:
                texts.append(lab)
    return text_inches(axes[0].figure, texts)[0]


def artist_inches(fig, artist) -> tuple[float, float]:
    """Width and height (in) of one artist as drawn (a legend, a text)."""
    box = artist.get_window_extent(_renderer(fig))
    return box.width / fig.dpi, box.height / fig.dpi


def left_inches(axes, pad: float = 0.32) -> float:
    """Room (in) left of ``axes`` (one column) for their y tick labels and y labels: the widest of
    each axes' two plus ``pad`` (the ticks, their gaps and the edge's 0.165 in, as ``tight_layout``)."""
    fig = axes[0].figure
    return max(ytick_inches([ax]) + artist_inches(fig, ax.yaxis.label)[0] * bool(ax.get_ylabel())
               for ax in axes) + pad


def place_axes(fig, left: float, right: float, top: float, bottom: float, hgap: float = 0.0,
               wgap: float = 0.0) -> None:
    """Fixed margins and gaps between the panels (in) instead of ``tight_layout``.

    ``tight_layout`` takes the bounding box of every artist of every axes, and leaves a
    layout engine on the figure that makes ``savefig`` draw it twice (together a third of the
    study's figures' time); the figures know what sits in their margins (tick labels measured
    with :func:`ytick_inches`, legends with :func:`artist_inches`).
    """
    w, h = fig.get_size_inches()
    nrows, ncols = fig.axes[0].get_subplotspec().get_gridspec().get_geometry()
    tall, wide = h - top - bottom, w - left - right
    # matplotlib's hspace/wspace: the gap over the mean panel height/width
    hspace = hgap * nrows / (tall - hgap * (nrows - 1)) if nrows > 1 else 0.0
    wspace = wgap * ncols / (wide - wgap * (ncols - 1)) if ncols > 1 else 0.0
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h,
                        hspace=hspace, wspace=wspace)

#: Words for an actuator's local coordinate names, per actuator kind (``None``: any kind).
#: The one place figures get coordinate names in words; units come from :func:`coordinate_unit`.
_COORDINATE_WORDS: dict[tuple[str | None, str], str] = {
    (None, "Z_x"): "plate lateral",
    (None, "Z_y"): "plate axial",
    (None, "theta"): "plate rotation",
    ("reaction_wheel", "theta"): "wheel rotation",
    ("proof_mass", "x"): "proof-mass stroke",
    (None, "x"): "stroke",
    (None, "motor"): "motor",
}

_RIGID_HZ = 1e-6  # modes below this are rigid-body motions of free actuator coordinates


#: A tip deflection this small (of the largest) does not fix a shape's sign; its largest deflection does.
_TIP_SIGN_SHARE = 0.05


def _shapes_along(plant: Plant, modes: Modes, n: int, x: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """First ``n`` flexible modes as (frequency Hz, deflection along x scaled to max |y| = 1, the tip's
    deflection positive: one convention, so that a shape changed by the actuators compares with the bare one)."""
    out = []
    for i, f in enumerate(modes.frequencies_hz):
        if f < _RIGID_HZ:
            continue
        y = plant.deflection(modes.shapes[:, i], x)
        peak = np.max(np.abs(y))
        # an actuator-dominated mode barely moves the beam: show it flat rather than amplify noise
        y = y / peak if peak > 1e-9 * max(1.0, np.max(np.abs(modes.shapes[:, i]))) else 0 * y
        k = -1 if abs(y[-1]) >= _TIP_SIGN_SHARE else int(np.argmax(np.abs(y)))
        out.append((float(f), y * (np.sign(y[k]) or 1.0)))
        if len(out) == n:
            break
    return out


#: Shapes closer than this (of the peak, everywhere) are drawn on top of each other: the panel says so.
_COINCIDE = 0.01


def _coincide(shapes: list[tuple[str, str, list[tuple[float, np.ndarray]]]], i: int) -> str:
    """A panel's note naming the shapes of mode ``i`` that lie on the first one's (the bare beam's), or ``""``."""
    sets = [(label, s[i][1]) for label, _, s in shapes if i < len(s)]
    if len(sets) < 2:
        return ""
    (first, y0), rest = sets[0], sets[1:]
    near = [(label, float(np.max(np.abs(y - y0)))) for label, y in rest]
    near = [(label, d) for label, d in near if d < _COINCIDE]
    if not near:
        return ""
    within = f"within {max(max(d for _, d in near), 1e-3):.1g} of the peak"
    if len(near) == len(rest):
        return f"the {len(sets)} shapes coincide ({within})"
    return f"{' and '.join(label for label, _ in near)}: the {first}'s shape ({within})"


def plot_mode_shapes(path: str | Path, bare: Plant, plant: Plant | None = None, n_modes: int = 4,
                     title: str = "") -> Path:
    """Mode shapes of the bare beam, and (if ``plant``) with actuators locked and free.

    One panel per mode; deflection normalised to a peak of 1, against the axial
    position (m). Rigid-body (0 Hz) modes of free actuator coordinates are skipped.
    """
    return plot_mode_shape_figures([(path, bare, plant, n_modes, title)])[0]


@styled
def plot_mode_shape_figures(items, progress=None) -> list[Path]:
    """:func:`plot_mode_shapes` of each ``(path, bare, plant, n_modes, title)``, one after the
    other on one figure (its panels and ticks kept from one to the next: half a figure's time);
    ``progress(description, done, total)`` after each."""
    fig, paths = None, []
    items = list(items)
    try:
        for path, bare, plant, n_modes, title in items:
            x = np.linspace(0.0, bare.beam.length, 201)
            sets = [("bare beam", bare, bare.locked_modes(), "k--")]
            if plant is not None:
                sets += [("actuators locked", plant, plant.locked_modes(), "C0-"),
                         ("actuators free", plant, plant.modes(), "C3:")]
            shapes = [(label, style, _shapes_along(p, m, n_modes, x)) for label, p, m, style in sets]
            n = max(len(s) for _, _, s in shapes)
            if fig is not None and len(fig.axes) == n:
                clear_data(fig)
            else:
                if fig is not None:
                    plt.close(fig)
                fig, axes = plt.subplots(n, 1, dpi=_DPI, figsize=(10, 2.0 * n + 1.2), sharex=True, squeeze=False)
            nodes = list(plant.actuator_nodes) if plant is not None else []
            for i, ax in enumerate(axes[:, 0]):
                for label, style, s in shapes:
                    if i < len(s):
                        f, y = s[i]
                        # the bare beam dashed on top: where the actuators do not change a mode, both stay visible
                        ax.plot(x, y, style, lw=2.2 if label == "bare beam" else 1.6,
                                zorder=3 if label == "bare beam" else 2, label=f"{label}: {f:.3f} Hz")
                for k, xk in enumerate(bare.beam.node_positions[nodes] if nodes else []):
                    ax.axvline(xk, color="0.5", lw=0.8, ls="-.", zorder=1,
                               label="actuator node" if k == 0 and i == 0 else None)
                note = _coincide(shapes, i)
                if note:  # say so, rather than leave lines hidden under each other
                    ax.text(0.01, 0.95, note, transform=ax.transAxes, va="top", fontsize=9, color="0.3")
                ax.set_ylabel(f"mode {i + 1}\n(max |w| = 1, -)")
                ax.axhline(0, color="0.8", lw=0.5)
                ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9)
            axes[-1, 0].set_xlabel("position along the beam x (m)")
            head = title or "Mode shapes (lateral deflection w, scaled to a largest |w| of 1, tip positive)"
            if plant is not None:
                head += "\n" + describe_layout(plant)
            fig.suptitle(head)
            legend = max(artist_inches(fig, ax.get_legend())[0] for ax in axes[:, 0])  # beside the panels
            place_axes(fig, left=left_inches(axes[:, 0]), right=legend + 0.3, top=0.45 + 0.3 * head.count("\n"),
                       bottom=0.61, hgap=0.21)
            paths.append(_save(fig, path, keep=True))
            if progress is not None:
                progress(Path(path).name, len(paths), len(items))
    finally:
        if fig is not None:
            plt.close(fig)
    return paths


@styled
def plot_energy(path: str | Path, result: SimulationResult, title: str = "") -> Path:
    """Total mechanical energy (J) versus time (s), linear and logarithmic."""
    fig, (ax1, ax2) = plt.subplots(2, 1, dpi=_DPI, figsize=(7, 5.5), sharex=True)
    for ax in (ax1, ax2):
        ax.plot(result.t, result.energy, "C0-", label="system energy E")
        ax.set_ylabel("energy (J)")
        ax.grid(alpha=0.3)
    ax2.set_yscale("log")
    if result.E0 > 0:  # a run a disturbance starts from rest has none
        ax2.axhline(0.01 * result.E0, color="C3", ls=":", label="1 % of E(0)")
    ax2.set_xlabel("time t (s)")
    ax1.legend()
    ax2.legend()
    fig.suptitle(title or "System energy")
    fig.tight_layout()
    return _save(fig, path)


@styled
def plot_tip(path: str | Path, plant: Plant, result: SimulationResult, title: str = "") -> Path:
    """Absolute tip lateral displacement (m) versus time (s)."""
    fig, ax = plt.subplots(dpi=_DPI, figsize=(7, 3.5))
    ax.plot(result.t, result.x[:, : plant.n_q] @ plant.tip_row, "C0-", label="tip displacement (absolute)")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("tip displacement (m)")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title or "Beam tip, lateral displacement")
    fig.tight_layout()
    return _save(fig, path)


@styled
def plot_voltage(path: str | Path, plant: Plant, result: SimulationResult, title: str = "") -> Path:
    """Applied motor voltages (V) versus time (s), and below them each motor's saturated stretches.

    The voltages are the output samples (every ``out_dt``: they may miss fast switching); the
    stretches are the exact engine's switch times, whatever the output interval, so no
    switch goes unmarked. (Other integrators record no switch times: no strip.)
    """
    names = plant.drive_names
    marks = result.switch_times.size > 0
    if marks:
        fig, (ax, strip) = plt.subplots(2, 1, dpi=_DPI, figsize=(7, 3.5 + 0.3 * len(names)), sharex=True,
                                        gridspec_kw={"height_ratios": [3.5, 0.5 + 0.3 * len(names)]})
    else:
        fig, ax = plt.subplots(dpi=_DPI, figsize=(7, 3.5))
    for k, name in enumerate(names):
        ax.plot(result.t, result.V[:, k], lw=0.8, color=f"C{k}", label=describe_coordinate(name, unit=True))
    ax.set_ylabel("voltage (V)")
    ax.grid(alpha=0.3)
    ax.legend()
    dt = float(np.median(np.diff(result.t))) if result.t.size > 1 else 0.0
    ax.set_title((title or "Applied motor voltages") + (f"\n(samples every {dt:.3g} s)" if dt else ""))
    if marks:
        for k in range(len(names)):
            iv = result.saturated_intervals(k)
            strip.broken_barh(list(zip(iv[:, 0], iv[:, 1] - iv[:, 0])), (k - 0.35, 0.7), color=f"C{k}", lw=0)
            # a tick at each stretch's start: one of 0.1 ms is narrower than a pixel
            strip.plot(iv[:, 0], np.full(len(iv), k), "|", color=f"C{k}", ms=9, mew=1.2)
        # each drive by its unit ("proof mass 2"; "planar truss 1: link 3" where a unit has several)
        strip.set_yticks(range(len(names)), [describe_coordinate(name, unit=True).removesuffix(": motor")
                                             for name in names])
        strip.set_ylim(len(names) - 0.5, -0.5)
        strip.set_title("at the voltage limit (exact switch times)", fontsize=10)
        strip.grid(alpha=0.3, axis="x")
        strip.set_xlabel("time t (s)")
    else:
        ax.set_xlabel("time t (s)")
    fig.tight_layout()
    return _save(fig, path)


def coordinate_unit(local_name: str) -> str:
    """Unit of an actuator coordinate. Actuators do not declare units; angles are named theta/phi."""
    return "rad" if local_name.startswith(("theta", "phi")) else "m"


def _split(name: str) -> tuple[str, int | None, str]:
    """``"planar_truss[1].Z_x"`` -> ``("planar_truss", 1, "Z_x")``; ``"Z_x"`` -> ``("", None, "Z_x")``."""
    head, _, local = name.rpartition(".")
    kind, _, num = head.partition("[")
    return kind, (int(num.rstrip("]")) if num.rstrip("]").isdigit() else None), local


def describe_unit(label: str) -> str:
    """``"proof_mass[2]"`` -> ``"proof mass 2"``; a kind without a number -> its display name."""
    kind, _, num = label.partition("[")
    try:
        from ..actuators import display_name

        words = display_name(kind)
    except (KeyError, ValueError):  # an unknown kind: its name with spaces
        words = kind.replace("_", " ")
    num = num.rstrip("]")
    return f"{words} {num}" if num else words


def describe_coordinate(name: str, unit: bool = False) -> str:
    """A coordinate (``"planar_truss[1].Z_x"`` or local ``"Z_x"``) in words with its unit.

    ``"plate lateral Z_x (m)"``, ``"plate rotation theta (rad)"``, ``"proof-mass stroke x (m)"``;
    with ``unit=True`` prefixed by the actuator unit (``"planar truss 1: plate lateral Z_x (m)"``).
    Drives (``"planar_truss[1].link2"``) read ``"link 2"``.
    """
    kind, num, local = _split(name)
    if local.startswith("link") and local[4:].isdigit():
        text = f"link {local[4:]}"
    elif local == "motor":
        text = "motor"
    else:
        words = _COORDINATE_WORDS.get((kind, local)) or _COORDINATE_WORDS.get((None, local))
        text = f"{words + ' ' if words else ''}{local} ({coordinate_unit(local)})"
    if unit and kind:
        text = f"{describe_unit(f'{kind}[{num}]' if num is not None else kind)}: {text}"
    return text


def describe_layout(plant: Plant, positions: bool = True) -> str:
    """Which actuator units sit where, in words: ``"3 proof mass units at nodes 2, 3, 4 (x = 10.1, 15.1, 20.2 m)"``
    (without ``positions``: no ``(x = ...)``)."""
    xs = plant.beam.node_positions
    groups: dict[str, list[int]] = {}
    for act in plant.actuators:
        groups.setdefault(describe_unit(act.kind), []).extend(act.nodes_on(plant.beam))
    parts = []
    for words, nodes in groups.items():
        n = len([a for a in plant.actuators if describe_unit(a.kind) == words])
        what = f"{n} {words} units" if n > 1 else f"one {words}"
        where = ", ".join(map(str, nodes))
        at = ", ".join(f"{xs[k]:.4g}" for k in nodes)
        parts.append(f"{what} at node{'s' if len(nodes) > 1 else ''} {where}" + (f" (x = {at} m)" if positions else ""))
    return "; ".join(parts) or "no actuators"


def legend_texts(fig) -> list[str]:
    """Every legend entry of ``fig`` (for tests: words, no raw ids)."""
    out = []
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is not None:
            out += [t.get_text() for t in leg.get_texts()]
    for leg in getattr(fig, "legends", []):
        out += [t.get_text() for t in leg.get_texts()]
    return out


@styled
def plot_actuator_coordinates(path: str | Path, plant: Plant, result: SimulationResult, title: str = "") -> Path:
    """Each actuator coordinate versus time (s): one panel per local name (e.g. ``Z_x, Z_y, theta``)."""
    names = [c for c in plant.coordinates if not c.startswith("beam.")]
    locals_ = list(dict.fromkeys(c.split(".", 1)[1] for c in names))
    fig, axes = plt.subplots(len(locals_), 1, dpi=_DPI, figsize=(8, 2.4 * len(locals_) + 0.8), sharex=True,
                             squeeze=False)
    for ax, local in zip(axes[:, 0], locals_):
        for c in names:
            if c.split(".", 1)[1] == local:
                ax.plot(result.t, result.x[:, plant.index(c)], lw=1.2, label=describe_coordinate(c, unit=True))
        ax.set_ylabel(describe_coordinate(local))
        ax.grid(alpha=0.3)
        ax.legend(loc="best")
    axes[-1, 0].set_xlabel("time t (s)")
    fig.suptitle(title or "Actuator coordinates")
    place_axes(fig, left=left_inches(axes[:, 0]), right=0.2, top=0.51, bottom=0.61, hgap=0.23)
    return _save(fig, path)


def _save(fig, path: str | Path, keep: bool = False) -> Path:
    return save_png(fig, path, _DPI, keep=keep)


#: Controllers in words and their line styles (frequency responses).
_LOOP_STYLE = {"lqr": ("LQR", "-"), "energy_lqr": ("energy LQR", "--")}


@styled
def plot_frequency_response(path: str | Path, table, natural: dict, title: str = "", scale: str = "dB") -> Path:
    """Bode plot of a frequency table (:data:`flexdamp.study.frequency.FREQUENCY_COLUMNS`): one row
    of panels per actuator system, magnitude (dB re 1 unit, or the magnitude on a log axis when
    ``scale="log"``) and phase (deg) against frequency (Hz, log); open loop grey, closed loop in
    the system's colour (LQR solid, energy LQR dashed), the open loop's natural frequencies
    (``natural``: Hz per ``(actuator, nodes)``) as dotted lines."""
    from matplotlib.ticker import NullLocator

    from ..actuators import display_name

    systems = list(dict.fromkeys(zip(table["actuator"], table["nodes"])))
    unit = table["unit"].iloc[0]
    height = 2.5 * len(systems) + 1.4
    fig, axes = plt.subplots(len(systems), 2, dpi=_DPI, figsize=(11.5, height), sharex=True, squeeze=False)
    handles: dict[str, object] = {}
    for i, (kind, nodes) in enumerate(systems):
        mag_ax, ph_ax = axes[i]
        sub = table[(table["actuator"] == kind) & (table["nodes"] == nodes)]
        for f0 in natural.get((kind, nodes), ()):
            for ax in (mag_ax, ph_ax):
                h = ax.axvline(f0, color="0.55", ls=":", lw=0.9)
            handles.setdefault("natural frequencies of the open loop", h)
        for (loop, ctrl), curve in sub.groupby(["loop", "controller"], sort=False):
            if loop == "open":
                style = {"color": "0.6", "ls": "-", "lw": 1.6}
                key = "open loop (V = 0: motors shorted)"
            else:
                words, ls = _LOOP_STYLE.get(ctrl, (ctrl, "-."))
                style = {"color": f"C{i}", "ls": ls, "lw": 1.3}
                key = f"closed loop, {words}"
            y = curve["magnitude_dB"] if scale == "dB" else curve["magnitude"]
            mag_ax.plot(curve["frequency_hz"], y, **style)
            h = ph_ax.plot(curve["frequency_hz"], curve["phase_deg"], **style)[0]
            handles.setdefault(f"{key}, {display_name(kind)}" if loop == "closed" else key, h)
        where = f" at nodes {nodes}" if nodes else ""
        mag_ax.set_title(f"{display_name(kind)}{where}: magnitude", fontsize=11)
        ph_ax.set_title(f"{display_name(kind)}{where}: phase", fontsize=11)
        mag_ax.set_ylabel(f"|G| (dB re 1 {unit})" if scale == "dB" else f"|G| ({unit})")
        if scale != "dB":
            mag_ax.set_yscale("log")
        ph_ax.set_ylabel("phase (deg)")
        for ax in (mag_ax, ph_ax):
            ax.set_xscale("log")
            ax.xaxis.set_minor_locator(NullLocator())  # minor log ticks on eight axes cost seconds to draw
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("frequency (Hz)")
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=3, fontsize=9, frameon=False)
    fig.suptitle(title or "Frequency response")
    rows = -(-len(handles) // 3)
    # fixed margins (inches), not tight_layout: its bounding-box pass redraws every tick
    fig.subplots_adjust(left=0.8 / 11.5, right=1 - 0.15 / 11.5, top=1 - 0.75 / height,
                        bottom=(0.25 * rows + 0.75) / height, hspace=0.38, wspace=0.22)
    return _save(fig, path)


@styled
def plot_sample_rates(path: str | Path, table, tolerance: float = 0.10, title: str = "") -> Path:
    """``J``, ``J_P_abs`` and ``J_D`` of a sampled loop over the continuous loop's, against the sample
    rate (Hz, log axis), one line per actuator; the band ``1 +- tolerance`` on ``J_D`` shaded. A rate
    whose run diverged or did not settle is left out of its line (the CSV says which)."""
    sampled = table[np.isfinite(table["rate_hz"].astype(float))]
    fig, axes = plt.subplots(1, 3, dpi=_DPI, figsize=(13, 4.8), sharex=True)
    for ax, col, label in zip(axes, ("J_vs_continuous", "J_P_abs_vs_continuous", "J_D_vs_continuous"),
                              ("J / J (continuous)", "J_P_abs / J_P_abs (continuous)", "J_D / J_D (continuous)")):
        for k, (kind, g) in enumerate(sampled.groupby("actuator", sort=False)):
            bad = g.loc[g["stability_margin"] <= 0, "rate_hz"] if "stability_margin" in g else g.iloc[:0]["rate_hz"]
            name = kind.replace("_", " ") + ("" if not len(bad) else " (unstable at every rate)" if len(bad) == len(g)
                                              else f" (unstable at {bad.max():g} Hz and below)")
            g = g[np.isfinite(g[col].astype(float))].sort_values("rate_hz")
            # markers shrink line by line, so a line lying on another still shows
            ax.plot(g["rate_hz"], g[col], marker="os^D"[k % 4], ms=9 - 1.5 * (k % 4), ls="-", color=f"C{k}",
                    label=name)
        ax.axhline(1.0, color="0.5", lw=0.8)
        if col == "J_D_vs_continuous":
            ax.axhspan(1 - tolerance, 1 + tolerance, color="C2", alpha=0.12,
                       label=f"within {100 * tolerance:g} % of continuous")
        ax.set_xscale("log")
        rates = sampled["rate_hz"].astype(float)
        if (rates > 0).any():  # the rates tried, drawn or not: a panel with no stable rate keeps its axis
            ax.set_xlim(rates[rates > 0].min() / 1.3, rates.max() * 1.3)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())  # (3x10^1 and 4x10^1 collided on a short span)
        ax.ticklabel_format(axis="y", useOffset=False)  # ratios near 1 read as they are, not "1e-5+1"
        if not np.isfinite(sampled[col].astype(float)).any():
            ax.set_ylim(0.0, 2.0)
            ax.text(0.5, 0.5, "no rate tried gives a stable,\nsettled sampled loop", transform=ax.transAxes,
                    ha="center", va="center")
        ax.set_xlabel("sample rate f_s (Hz)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, which="both")
    handles, labels = axes[-1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=9, frameon=False)  # below: no panel hidden
    fig.suptitle(title or "Sampled LQR against continuous")
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return _save(fig, path)
