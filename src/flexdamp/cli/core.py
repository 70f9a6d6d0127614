"""``flexdamp modes``, ``simulate``, ``compare``, ``params``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Optional

import typer

from ._app import (
    DEFAULT_OUT, InputError, JobsOpt, ScenarioOpt, _beam_node, _console, _controller, _dt_named, _jobs,
    _method_options, _nodes, _note, _positive, _scenario, _vmax, app,
)
from ..outputs import atomic_path, check_out_dir
from .progress import progress_bars, simulated_seconds

@app.command()
def modes(
    scenario: Optional[Path] = ScenarioOpt,
    actuator: Optional[str] = typer.Option(None, "--actuator", "-a", help="Actuator type; default every study case."),
    nodes: Optional[str] = typer.Option(None, "--nodes", "-n", help="Beam nodes, e.g. 2,3,4 (with --actuator)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write natural_frequencies.csv and the mode-shape PNGs "
                                       "here (without it, only the table: the figures take seconds)."),
    n_plot: int = typer.Option(4, "--plot-modes", help="Modes per plot (with --out)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar (the figures' with --out)."),
) -> None:
    """Natural frequencies (Hz) of the bare beam and with actuators (locked, free); with --out, a CSV and
    mode-shape PNGs."""
    from ..plant import assemble
    from ..study.tables import flexible, frequency_table

    if n_plot < 1:
        raise InputError(f"plot-modes: must be an integer >= 1 (got {n_plot})")
    from ..scenario import ScenarioBuilder

    sc = _scenario(scenario)
    build = ScenarioBuilder(sc)
    beam = build.structure()  # the beam, or the bar-by-bar truss (its units at the bay levels)
    boundary = sc.beam_params.boundary.value  # a free-floating beam's plants are free too
    bare = assemble(beam, [], boundary=boundary)
    if actuator is not None:
        # no --nodes: the study case's, as every command places them (and the table says where)
        cases = [(actuator, _nodes(nodes) if nodes else next((c.nodes for c in sc.cases() if c.actuator == actuator),
                                                               None))]
    else:
        if nodes is not None:
            raise InputError("nodes: give --actuator with --nodes")
        cases = [(c.actuator, c.nodes) for c in sc.cases()]
    if out is not None:
        check_out_dir(out)
    plants = []
    for kind, nd in cases:
        plants.append((kind, nd, assemble(beam, build.actuators(kind, nd, beam=beam), boundary=boundary)))

    def shown(freqs) -> tuple[list[float], int]:
        # a rigid-body mode comes out at round-off, about sqrt(eps) of the highest frequency
        return flexible(freqs, max(1e-6, 1e-6 * float(max(freqs, default=0.0))))

    bare_hz, n_rigid = shown(bare.locked_modes().frequencies_hz)
    bare_name = "bare truss" if build.truss_model else "bare beam"
    columns: dict[str, list[float]] = {bare_name: bare_hz}
    notes = [f"{bare_name}: {n_rigid} rigid-body (0 Hz) mode(s) not shown"] if n_rigid else []
    from ..study.tables import kind_legend

    for kind, nd, plant in plants:
        at = [build.structure_node(k) for k in nd] if nd else nd  # on the truss: the bay levels they sit at
        label = kind + (f"@{','.join(map(str, at))}" if at else "")
        locked, n_locked = shown(plant.locked_modes().frequencies_hz)
        columns[f"{label} locked"] = locked
        free, n_rigid = shown(plant.modes().frequencies_hz)
        columns[f"{label} free"] = free
        if n_rigid:
            what = f"{n_locked} locked and {n_rigid} free" if n_locked else f"{n_rigid}"
            notes.append(f"{label.replace('_', ' ').replace('@', ' at ')}: {what} rigid-body (0 Hz) "
                         f"{'' if n_locked else 'free '}mode(s) not shown")
    notes.append("4 significant digits" + ("; every digit in natural_frequencies.csv" if out is not None else
                                           " (-o: every digit in a CSV)"))
    legend = kind_legend(kind for kind, _, _ in plants)
    con = _console()
    what = f"{beam.n_elements}-bay truss, bar by bar" if build.truss_model else f"{beam.n_elements}-element beam"
    con.print(frequency_table(columns, f"Natural frequencies (Hz), {what}",
                              "; ".join(([legend] if legend else []) + notes), width=con.width))
    if out is None:
        return
    written = [_write_frequencies(out / "natural_frequencies.csv", columns)]
    from ..study import plots

    # one after the other on one figure (its panels and ticks kept)
    with progress_bars(quiet) as bars:
        written += plots.plot_mode_shape_figures(
            [(out / "modes_bare.png", bare, None, n_plot, "Mode shapes: bare beam")]
            + [(out / f"modes_{kind}.png", bare, plant, n_plot, f"Mode shapes: {kind}") for kind, nd, plant in plants],
            progress=bars.task("figures"))
    _console().print("wrote " + ", ".join(str(p) for p in written))


def _write_frequencies(path: Path, columns: dict[str, list[float]]) -> Path:
    """The table's columns as a tidy CSV: configuration, mode number, frequency (Hz)."""
    import csv

    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["configuration", "mode", "natural_frequency_hz"])
        for name, values in columns.items():
            w.writerows((name, i + 1, repr(float(f))) for i, f in enumerate(values))
    return path


@app.command()
def simulate(
    actuator: str = typer.Option(..., "--actuator", "-a", help="Actuator type, e.g. proof_mass."),
    nodes: Optional[str] = typer.Option(None, "--nodes", "-n", help="Beam nodes, e.g. 2,3,4 (default the study's)."),
    initial: Optional[str] = typer.Option(None, "--initial", "-i", help="mode1 (default), mode2, mode3, all, a list "
                                          "like 1,3, or rest (the default with --disturbance)."),
    scenario: Optional[Path] = ScenarioOpt,
    integrator: Optional[str] = typer.Option(None, "--integrator", help="exact, rk2 or radau (default the scenario's simulation.integrator: exact)."),
    dt: Optional[float] = typer.Option(None, "--dt", help="Step (s): the exact engine's switch-detection step "
                                       "(default adaptive) or RK2's fixed step (required)."),
    vmax: Optional[str] = typer.Option(None, "--vmax", help="Voltage limit (V) or 'none' (default the scenario's motor.V_max: 100 V)."),
    t_end: Optional[float] = typer.Option(None, "--t-end", "--t-max", help="Time limit of the run (s; default the scenario's simulation.t_max, 600 s; --t-max as in rates)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write the time series CSV and PNG plots here."),
    out_dt: Optional[float] = typer.Option(None, "--out-dt", help="Output interval of the time series (s; default the "
                                           "scenario's simulation.out_dt). With -o, a note says when it is too "
                                           "coarse for the modes that carry energy, and what would resolve them."),
    controller: Optional[str] = typer.Option(None, "--controller", "-c", help="lqr (the study's), energy_lqr, lqg, dvf, iff or ppf (default the scenario's control.controller: lqr)."),
    sample_rate: Optional[float] = typer.Option(None, "--sample-rate", help="Run the controller sampled at this "
                                                "rate (Hz, zero-order hold; lqr or energy_lqr). Exact hold by hold, "
                                                "with a current limit too; with end stops the holds are "
                                                "integrated by radau (or rk2)."),
    delay: bool = typer.Option(False, "--delay", help="With --sample-rate: a one-sample computational delay."),
    truth_elements: Optional[int] = typer.Option(None, "--truth-elements", help="Design on the scenario's beam, "
                                                 "simulate on a finer truth model with this many elements (spillover; "
                                                 "with --sample-rate and hardware limits too)."),
    current_limit: Optional[float] = typer.Option(None, "--current-limit", help="Amplifier current limit per "
                                                  "motor (A); over [hardware] current_limit."),
    stroke_limit: Optional[float] = typer.Option(None, "--stroke-limit", help="Proof-mass travel to the end stops "
                                                 "(m); over [hardware] stroke_limit."),
    slew_rate: Optional[float] = typer.Option(None, "--slew-rate", help="Voltage slew-rate limit (V/s)."),
    inductance: Optional[float] = typer.Option(None, "--inductance", help="Armature inductance (H), a current "
                                               "state per motor."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
    disturbance: Optional[str] = typer.Option(None, "--disturbance", "-d",
                                              help="An external load during the run: impulse, step or noise "
                                              "(step and noise run on radau unless --integrator rk2); "
                                              "default the scenario's [disturbance] kind, 'none' for none."),
    disturbance_node: Optional[str] = typer.Option(None, "--disturbance-node", help="Beam node of the "
                                                   "disturbance, or 'tip' (default the scenario's: tip)."),
    disturbance_load: Optional[str] = typer.Option(None, "--disturbance-load", help="force (lateral, N) or moment "
                                                   "(N m) (default the scenario's: force)."),
    disturbance_amplitude: Optional[float] = typer.Option(None, "--disturbance-amplitude",
                                                          help="impulse: N s (N m s); step: N (N m); noise: standard "
                                                          "deviation N (N m) of each held value (default the "
                                                          "scenario's: 1)."),
    disturbance_bandwidth: Optional[float] = typer.Option(None, "--disturbance-bandwidth",
                                                          help="noise: flat band (Hz); values held 1/(2 bandwidth) s "
                                                          "(default the scenario's: 50)."),
    seed: Optional[int] = typer.Option(None, "--seed", help="noise: the seed of its values (default the "
                                       "scenario's: 0)."),
) -> None:
    """One closed-loop run: J, J_P (net, drawn, absolute), J_D, saturation, energy audit, damping per mode.

    With hardware limits (--current-limit, --stroke-limit, --slew-rate, --inductance
    or a scenario's [hardware]) the run is Radau's (the exact engine does not model them)
    unless --integrator rk2 is given; under a compensator too (not the inductance), on the truth
    model (--truth-elements), and sampled (--sample-rate: the current limit and end stops; a current limit
    alone runs exact hold by hold unless --integrator radau is given)."""
    from ..metrics import modal_damping
    from ..study import run_case
    from ..study.tables import damping_table, run_table

    sc = _scenario(scenario, integrator, dt)
    dist = _disturbance(sc, disturbance, disturbance_node, disturbance_load, disturbance_amplitude,
                        disturbance_bandwidth, seed)
    if initial is None:
        initial = "rest" if dist is not None else "mode1"
    if initial == "rest" and dist is None:
        raise InputError("initial: 'rest' needs a --disturbance (nothing would move)")
    if dist is not None and truth_elements is not None:
        raise InputError("truth-elements: the spillover run takes no --disturbance (it starts from the truth "
                         "model's modal state)")
    if dist is not None and dist.kind != "impulse" and sample_rate is not None:
        raise InputError(f"disturbance: a {dist.kind} needs the continuous controller; the sampled run (--sample-rate) "
                         "has no external input (an impulse is fine)")
    if dist is not None and dist.kind != "impulse":
        integrator, dt = _forced_method(sc, integrator, dt)
        if t_end is None:  # the scenario's t_max (600 s) is for a free decay; a forced run never ends by itself
            t_end = min(FORCED_T_END, sc.simulation.t_max.value)
            _note(f"note: a step or noise runs {t_end:g} s unless --t-end says otherwise")
    if stroke_limit is not None and getattr(_actuator_class(actuator), "motion", None) != "lateral":
        raise InputError(f"stroke-limit: {actuator} has no proof mass to stop (the end stops are the proof "
                         "mass's: -a proof_mass)")
    hardware = _hardware(sc, current_limit=current_limit, stroke_limit=stroke_limit, slew_rate=slew_rate,
                         inductance=inductance)
    _controller(controller)
    _hardware_with(hardware, controller or sc.control.controller.value)
    _sampling(sc, controller, sample_rate, delay, integrator, dt, hardware)
    # a sampled controller with the current limit alone is exact hold by hold (simulate.sampled_limit)
    exact_limited = (hardware is not None and sample_rate is not None and hardware.current_limit is not None
                     and hardware.stroke_limit is None)
    if hardware is not None and not exact_limited:
        if integrator == "exact":
            raise InputError(f"integrator: the exact engine does not model hardware limits ({hardware.describe()}); "
                             "use --integrator radau or rk2")
        if integrator is None and sc.simulation.integrator.value == "exact":
            integrator = "radau"
            if not quiet:
                _note(f"hardware limits ({hardware.describe()}): running radau (the exact engine does "
                                 "not model them)")
    method, options = _method_options(sc, integrator, dt)
    if dist is not None and dist.kind != "impulse" and options is None and method == "radau":
        options = {"rtol": FORCED_RTOL}
    node_list = _nodes(nodes)
    if truth_elements is not None:
        _truth(sc, truth_elements)
    t_max = _t_end(sc, t_end, out_dt)
    if out is not None:
        check_out_dir(out)
    sampled = {} if sample_rate is None else {"sample_rate": sample_rate, "delay": delay}
    if sample_rate is not None and truth_elements is None:  # an unstable sampled loop only chatters at its limits
        from ..simulate.sampled import sampled_margin
        from ..study.cases import prepare

        sampled["prepared"] = prep = prepare(sc, actuator, node_list, controller=controller)
        margin = sampled_margin(prep[0].A, prep[0].B, prep[1].K, sample_rate, delay)
        if margin <= 0:
            _note(f"warning: the unsaturated loop sampled at {sample_rate:g} Hz{' with a delay' if delay else ''} is "
                  f"unstable (margin {margin:.3g} 1/s, -ln(spectral radius) x rate): the run can only end in a "
                  "saturated limit cycle, and the damping table below is the continuous loop's; it runs to the "
                  "time limit (--t-end shortens it); `flexdamp rates` compares rates")
    with _dt_named(sc, integrator), progress_bars(quiet) as bars:
        bar = bars.task("simulate")
        seconds = simulated_seconds(bar)
        if truth_elements is not None:
            from ..study.spillover import run_truth_case

            res = run_truth_case(sc, actuator, node_list, initial, truth_elements, method=method, options=options,
                                 V_max=_vmax(vmax), t_max=t_max, controller=controller, out_dt=out_dt,
                                 progress=seconds, hardware=hardware, **sampled)
        else:
            res = run_case(sc, actuator, node_list, initial, method=method, options=options,
                           V_max=_vmax(vmax), t_max=t_max, controller=controller, out_dt=out_dt,
                           progress=seconds, disturbance=dist, hardware=hardware, **sampled)
        if bar is not None:  # a run that stops early (the energy tolerance) ends its bar there
            t_end = float(res.result.t_end)
            bar(f"{t_end:.3g} s simulated, ended by {res.row['ended_by']}", t_end, t_end)
    where = f" at nodes {','.join(map(str, node_list))}" if node_list else ""
    what = f", {dist.kind} {dist.load} at {dist.node}" if dist is not None else ""
    row = run_row(res)
    _console().print(run_table(row, f"{actuator}{where}, initial {initial}{what}, {res.row['controller']}"))
    st = res.result.stats
    if st.peak_current_A is not None:  # a hardware run (its peak current is in the table above)
        extra = []
        if st.peak_stroke_m is not None:
            extra.append(f"peak stroke {st.peak_stroke_m:.4g} m")
        if res.result.indices.J_stop is not None:
            extra.append(f"end stops took J_stop = {res.result.indices.J_stop:.4g} J")
        if res.result.handover_time is not None:
            extra.append(f"radau handed over to the exact engine at t = {res.result.handover_time:.4g} s (no limit "
                         "can act again)")
        _console().print(f"hardware ({hardware.describe() if hardware else 'none'})" + (": " + ", ".join(extra)
                                                                                       if extra else ""))
    if dist is not None:
        _disturbance_lines(res, dist)
    if hasattr(res.design, "closed_loop_matrix"):  # a compensator: the loop over [x; x_c]
        damping = modal_damping(res.plant, closed_loop=res.design.closed_loop_matrix(res.plant))
    else:
        damping = modal_damping(res.plant, res.design.K)
    con = _console()
    con.print(damping_table(damping, "Closed-loop damping of each beam mode (unsaturated loop)", width=con.width,
                            csv=None if out is None else str(out / "damping.csv")))
    if out is not None:
        with atomic_path(out / "damping.csv") as tmp:
            damping.drop(columns="eigenvalue").to_csv(tmp, index=False)
        from ..metrics.damping import DAMPING_COLUMNS
        from ..study.cases import columns_frame, write_columns

        write_columns(out / "damping.csv", columns_frame(damping.columns.drop("eigenvalue"), own=DAMPING_COLUMNS))
        with progress_bars(quiet) as bars:  # the tables and plots of a long run take seconds
            span = t_max if t_max is not None else sc.simulation.t_max.value
            files = _write_run(out, res, bars.task("write"), finest=_finest_record(sc, method, options, sample_rate),
                               span=span, row=row)
        written = [out / "damping.csv", out / "damping_columns.csv", *files]
        _console().print("wrote " + ", ".join(str(p) for p in written))




def _sampling(sc, controller: Optional[str], sample_rate: Optional[float], delay: bool, integrator, dt,
              hardware=None) -> None:
    """``--sample-rate`` and ``--delay``: a finite rate > 0 Hz, a full-state controller; no integrator
    options unless hardware limits are on (end stops: the holds are then integrated by radau or rk2)."""
    from ..control import check_full_state

    if sample_rate is None:
        if delay:
            raise InputError("delay: needs --sample-rate (a computational delay of one sample)")
        return
    _positive("sample-rate", sample_rate, "Hz")
    if sample_rate > 1e6:
        raise InputError(f"sample-rate: must be at most 1e6 Hz, got {sample_rate:g}")
    if sample_rate * sc.simulation.t_max.value > 1e8:
        raise InputError(f"sample-rate: {sample_rate:g} Hz over simulation.t_max = {sc.simulation.t_max.value:g} s "
                         "is more than 1e8 samples; lower the rate or --t-end")
    try:
        check_full_state(controller or sc.control.controller.value, "sample-rate")
    except ValueError as exc:
        raise InputError(str(exc).replace("must be one of", "needs one of", 1)) from None
    if hardware is None and (integrator is not None or dt is not None):
        raise InputError("sample-rate: a sampled run is exact between samples; drop --integrator and --dt")
    if hardware is not None and (hardware.slew_rate is not None or hardware.inductance is not None):
        raise InputError(f"sample-rate: a sampled controller models the current limit and end stops, not "
                         f"({hardware.describe()}); drop --sample-rate or the slew rate and inductance")


def _truth(sc, truth_elements: int) -> None:
    """``--truth-elements``: a multiple of the scenario's elements, from twice them to 400."""
    n = sc.beam_params.n_elements.value
    if not n < truth_elements <= 400 or truth_elements % n:
        raise InputError(f"truth-elements: must be a multiple of the scenario's {n} beam elements (every design "
                         f"node a truth node) from {2 * n} to 400, got {truth_elements}")
    from ..study.spillover import truth_damping

    damping, assumed = truth_damping(sc)
    if assumed:  # the truth is damped: say so, it moves every index
        _note(f"note: the truth model carries {damping * 100:g} % structural damping in every mode (the scenario's "
              "beam has none; set [beam] damping_ratio to choose): part of any change of J or J_D is that damping, "
              "not the finer mesh")


def _hardware_with(hardware, controller: str) -> None:
    """Hardware limits under a compensator: the current limit, slew rate and end stops, not the inductance
    (a current state would change what the compensator's sensors read)."""
    from ..control import CONTROLLERS

    if hardware is None or hardware.inductance is None:
        return
    if controller in CONTROLLERS and not CONTROLLERS[controller].full_state:
        raise InputError(f"inductance: not modelled under the compensator {controller!r} (a current state would "
                         "change what its sensors read); the current limit, slew rate and end stops are")


#: Radau's relative tolerance for a step or noise run when none is given (the scenario's and
#: the default 1e-10 are for checking the exact engine; a forced run has no exact engine to check).
FORCED_RTOL = 1e-6
#: How long a step or noise run lasts without ``--t-end`` (s).
FORCED_T_END = 10.0


def _disturbance(sc, kind, node, load, amplitude, bandwidth, seed):
    """The scenario's ``[disturbance]`` with the ``--disturbance*`` options given over it, field by
    field, as a :class:`~flexdamp.simulate.Disturbance` (``None`` when its kind is none)."""
    from ..scenario.schema import DISTURBANCE_OFF
    from ..simulate import DISTURBANCE_KINDS, Disturbance

    section = sc.disturbance
    if kind is not None and kind not in DISTURBANCE_KINDS + (DISTURBANCE_OFF,):
        raise InputError(f"disturbance: must be one of {', '.join(DISTURBANCE_KINDS)} or {DISTURBANCE_OFF} "
                         f"(got {kind!r})")
    chosen = kind if kind is not None else section.kind.value
    if chosen == DISTURBANCE_OFF:
        given = [name for name, v in (("disturbance-node", node), ("disturbance-load", load),
                                      ("disturbance-amplitude", amplitude), ("disturbance-bandwidth", bandwidth),
                                      ("seed", seed)) if v is not None]
        if given:
            raise InputError(f"{given[0]}: needs a disturbance (--disturbance impulse, step or noise, or a "
                             "[disturbance] kind in the scenario)")
        return None
    n_e = sc.beam().n_elements
    where = _beam_node(node, "disturbance-node", n_e, sc.beam_params.boundary.value) if node is not None \
        else section.node.value
    try:
        return Disturbance(chosen, where, load if load is not None else section.load.value,
                           amplitude if amplitude is not None else section.amplitude.value,
                           bandwidth if bandwidth is not None else section.bandwidth.value,
                           seed if seed is not None else section.seed.value)
    except ValueError as exc:
        field, _, msg = str(exc).partition(": ")
        # each field under its option's name (--disturbance-node ... --seed)
        raise InputError(f"{'seed' if field == 'disturbance.seed' else field.replace('.', '-')}: {msg}") from None


def _forced_method(sc, integrator, dt):
    """A step or noise needs an ODE method: radau unless rk2 is asked for (or the scenario's)."""
    from ..simulate import METHODS

    chosen = integrator or sc.simulation.integrator.value
    if integrator is not None and integrator in METHODS and not METHODS[integrator].forcing:
        able = ", ".join(k for k, v in METHODS.items() if v.forcing)
        raise InputError(f"integrator: a step or noise disturbance needs {able} (the {integrator} engine "
                         "propagates x' = A x + B sat(-K x), with no external input)")
    if chosen in METHODS and METHODS[chosen].forcing:
        return integrator, dt
    if dt is not None:
        raise InputError("dt: a step or noise disturbance runs on radau (adaptive); give --integrator rk2 with --dt")
    _note(f"note: a step or noise disturbance runs on radau (rtol {FORCED_RTOL:g}): the exact engine "
                     "has no external input")
    return "radau", None


def _disturbance_lines(res, dist) -> None:
    """What the disturbance did, beside what a linear analysis predicts for the unsaturated loop."""
    import numpy as np

    from ..plant import frequency_response, white_noise_rms

    r, p = res.result, res.plant
    tip = r.x[:, : p.n_q] @ p.tip_row
    d = dist.load_vector(p)
    if r.disturbance_work is not None:
        _console().print(f"work done by the disturbance J_W: {r.disturbance_work:.6g} J (the energy audit above is "
                         "(E0 - E + J_P_net + J_W - J_R) / (E0 + |J_W|))")
    if dist.kind != "impulse" and not hasattr(res.design, "K"):  # a compensator: no full-state gain to predict with
        _console().print(f"tip deflection at t = {r.t_end:.4g} s: {tip[-1]:.6g} m (the linear prediction is for a "
                         "full-state gain; not shown under a compensator)")
        return
    if dist.kind == "step":
        static = float(frequency_response(p, [0.0], d, K=res.design.K)[0].real) * dist.amplitude
        _console().print(f"tip deflection at t = {r.t_end:.4g} s: {tip[-1]:.6g} m; the unsaturated loop's static "
                         f"deflection -c A_cl^-1 e w: {static:.6g} m")
    elif dist.kind == "noise":
        late = r.t >= 0.5 * r.t_end
        rms = float(np.sqrt(np.mean(tip[late] ** 2)))
        pred = white_noise_rms(p, d, dist.intensity, K=res.design.K)
        settle = 2.5 / -np.max(np.linalg.eigvals(p.A - p.B @ res.design.K).real)  # variance within e^-5
        _console().print(f"tip RMS over t >= {0.5 * r.t_end:.4g} s: {rms:.6g} m; Lyapunov, unsaturated loop, "
                         f"white noise of intensity W = {dist.intensity:.4g} N^2 s: {pred:.6g} m (the steady "
                         f"value: the run's RMS tends to it after ~{settle:.3g} s and over many times that)")


def _actuator_class(kind: str):
    from ..actuators import actuator_class

    try:
        return actuator_class(kind)
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _hardware(sc, **given: Optional[float]):
    """The scenario's ``[hardware]`` with the options given on the command line over it (``None``:
    every effect off). ``--inductance 0`` is none."""
    from ..simulate import Hardware

    for name, value in given.items():
        if name == "inductance" and value is not None and value == 0:
            continue
        _positive(name.replace("_", "-"), value, {"current_limit": "A", "stroke_limit": "m", "slew_rate": "V/s",
                                                  "inductance": "H"}[name])
    base = sc.hardware.hardware() or Hardware()
    fields = {k: getattr(base, k) for k in Hardware.field_names()}
    fields.update({k: (None if k == "inductance" and v == 0 else v) for k, v in given.items() if v is not None})
    hw = Hardware(**fields)
    return hw if hw.active else None


def _t_end(sc, t_end: Optional[float], out_dt: Optional[float] = None) -> Optional[float]:
    """``--t-end`` checked, with ``--out-dt`` (or the scenario's ``out_dt``): not too many output samples."""
    from ..simulate.api import check_output_grid

    _positive("t-end", t_end, "s")
    _positive("out-dt", out_dt, "s")
    span = t_end if t_end is not None else sc.simulation.t_max.value
    if out_dt is not None and out_dt > span:
        raise InputError(f"out-dt: must be at most the run's time limit, {span:g} s (got {out_dt:g})")
    field, dt = ("out-dt", out_dt) if out_dt is not None else ("simulation.out_dt", sc.simulation.out_dt.value)
    if t_end is not None or out_dt is not None:
        try:
            # the run may last to its time limit: name the option that shortens it
            check_output_grid(span, dt, "t-end" if t_end is not None else "--t-end (simulation.t_max)", field)
        except ValueError as exc:
            raise InputError(("out-dt: " if out_dt is not None else "t-end: ") + str(exc).split(": ", 1)[1]) from None
    return t_end


def _finest_record(sc, method: Optional[str], options, sample_rate: Optional[float]) -> Optional[float]:
    """The finest output interval (s) a run can record: a sampled loop's hold, RK2's step; ``None``: any."""
    if sample_rate is not None:
        return 1.0 / sample_rate
    if (method or sc.simulation.integrator.value) != "rk2":
        return None
    from ..simulate import make_options

    given = options if method is not None else sc.simulation_kwargs()["options"]
    return float(make_options("rk2", given).step)


def _aliasing(res, finest: float | None = None, span: float | None = None) -> str:
    """A figure title's line, and a note on stderr, when the output interval aliases modes that carry energy.

    ``finest``: the finest interval the run can record (a hold or a fixed step, :func:`_finest_record`);
    ``span``: the time limit the run was checked against (s), so that a suggested interval is one the
    output-size check accepts (with a ``--t-end`` if needed).
    """
    import numpy as np

    from ..simulate import SAMPLES_PER_PERIOD, aliased_modes
    from ..simulate.api import MAX_OUTPUT_SAMPLES

    t = res.result.t
    if len(t) < 2:
        return ""
    dt = float(np.median(np.diff(t)))  # the grid's interval (a run's last one may be shorter)
    modes, freqs, finer = aliased_modes(res.plant, res.x0, dt)
    if not modes:
        return ""
    one = len(modes) == 1
    which = (str(modes[0]) if one else f"{modes[0]}-{modes[-1]}" if modes == list(range(modes[0], modes[-1] + 1))
             else ", ".join(map(str, modes)))
    hz = f"{freqs[0]:.3g} Hz" if one else f"{min(freqs):.3g}-{max(freqs):.3g} Hz"
    noun, verb = (f"mode {which}", "aliases") if one else (f"modes {which}", "alias")
    what = f"{noun} ({hz}), which carr{'ies' if one else 'y'} energy: {'its curve' if one else 'their curves'} {verb}"
    if finest is not None and finer < finest * (1 - 1e-9):  # the engine records once a step or a hold, not finer
        _note(f"note: the time series are sampled every {dt:g} s (this run's step or hold: no finer --out-dt "
              f"applies), fewer than {SAMPLES_PER_PERIOD} samples a period of {what} (no index depends on the "
              "sampling)")
        return f"\n(at this sampling {noun} {verb})"
    fix = f"--out-dt {finer:g}"
    if span is not None and span / finer > MAX_OUTPUT_SAMPLES:  # the output-size check needs a shorter limit
        fix += f" --t-end {min(math.ceil(res.result.t_end), MAX_OUTPUT_SAMPLES * finer):g}"
    _note(f"note: the time series are sampled every {dt:g} s, fewer than {SAMPLES_PER_PERIOD} samples a period of "
          f"{what} (no index depends on the sampling); {fix} resolves {'it' if one else 'them'} (about "
          f"{res.result.t_end / finer:,.0f} rows over this run)")
    return f"\n(at this sampling {noun} {verb}: {fix})"


def run_row(res) -> dict[str, Any]:
    """One run's row for the terminal and ``summary.csv``: the results tables' columns (``ended_with_tail`` and
    ``notes`` among them) and ``wall_time``, then (defined in :data:`flexdamp.study.cases.COLUMNS`) where the run
    has them: the structural dissipation ``J_S`` (J), what end stops took ``J_stop`` (J), a disturbance's work
    ``J_W`` (J) and the peak stroke (m) of a run with end stops."""
    r, ind = res.result, res.result.indices
    extra = {"J_S": ind.J_S, "J_stop": ind.J_stop, "J_W": r.disturbance_work, "peak_stroke": r.stats.peak_stroke_m}
    return dict(res.row) | {k: v for k, v in extra.items() if v is not None}


def _write_run(out: Path, res, progress=None, finest: float | None = None, span: float | None = None,
               row: dict[str, Any] | None = None) -> list[Path]:
    from ..study import plots
    from ..study.parallel import Ticker

    tick = Ticker(progress, 7)

    out.mkdir(parents=True, exist_ok=True)
    csv = out / "timeseries.csv"
    import pandas as pd

    from ..study.cases import columns_frame

    summary = pd.DataFrame([res.row if row is None else row])
    with atomic_path(out / "summary.csv") as tmp:  # the numbers first: a plot failing later keeps them
        summary.to_csv(tmp, index=False)
    with atomic_path(out / "summary_columns.csv") as tmp:
        columns_frame(summary.columns).to_csv(tmp, index=False)
    tick("summary.csv")
    with atomic_path(csv) as tmp:
        res.result.to_dataframe(res.plant).to_csv(tmp, index=False)
    with atomic_path(out / "timeseries_columns.csv") as tmp:  # the units a CSV header cannot carry
        res.result.columns_dataframe(res.plant).to_csv(tmp, index=False)
    tick("timeseries.csv")
    files = [csv, out / "timeseries_columns.csv", out / "summary.csv", out / "summary_columns.csv"]
    if res.result.switch_times.size:  # the exact switch times, which the output grid may not resolve
        with atomic_path(out / "switches.csv") as tmp:
            res.result.switches_dataframe().to_csv(tmp, index=False)
        with atomic_path(out / "switches_columns.csv") as tmp:  # the units a CSV header cannot carry
            res.result.switches_columns_dataframe().to_csv(tmp, index=False)
        files += [out / "switches.csv", out / "switches_columns.csv"]
    tick("switches.csv")
    name = f"{plots.describe_layout(res.plant, positions=False)}, from {res.initial}" + _aliasing(res, finest, span)
    for draw in (lambda: plots.plot_energy(out / "energy.png", res.result, f"System energy: {name}"),
                 lambda: plots.plot_tip(out / "tip.png", res.plant, res.result, f"Beam tip, lateral displacement: {name}"),
                 lambda: plots.plot_voltage(out / "voltage.png", res.plant, res.result, f"Motor voltages: {name}"),
                 lambda: plots.plot_actuator_coordinates(out / "actuator_coordinates.png", res.plant, res.result,
                                                         f"Actuator coordinates: {name}")):
        files.append(draw())
        tick(files[-1].name)
    return files


@app.command()
def compare(
    scenario: Optional[Path] = ScenarioOpt,
    out: Path = typer.Option(DEFAULT_OUT, "--out", "-o", help="Directory for compare.csv."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
    actuator: Optional[list[str]] = typer.Option(None, "--actuator", "-a", help="Only this type (repeatable)."),
    initial: Optional[list[str]] = typer.Option(None, "--initial", "-i", help="Only this initial condition (repeatable)."),
    controller: Optional[list[str]] = typer.Option(None, "--controller", "-c",
                                                   help="lqr, energy_lqr, lqg, dvf, iff, ppf (repeatable; default the scenario's)."),
    jobs: Optional[int] = JobsOpt,
) -> None:
    """Every actuator system x initial condition, beside the study's Table 1; writes compare.csv."""
    from ..study.cases import compare as run_compare
    from ..study.cases import columns_frame, results_frame, write_columns
    from ..study.tables import compare_table

    sc = _scenario(scenario)
    for c in controller or []:
        _controller(c)
    csv = out / "compare.csv"
    rows: list[dict[str, Any]] = []

    def save(row: dict[str, Any]) -> None:
        # rewrite after every case so an error or Ctrl-C later keeps what was computed
        rows.append(row)
        with atomic_path(csv) as tmp:
            results_frame(rows).to_csv(tmp, index=False)

    if initial:
        for spec in initial:
            sc.initial_energy(spec)  # validates the spec before any run
    jobs = _jobs(jobs)

    check_out_dir(out)
    import time

    start = time.perf_counter()
    with progress_bars(quiet) as bars:
        df = run_compare(sc, kinds=actuator or None, initials=initial or None, progress=bars.task("compare"),
                         on_row=save, controllers=controller or None, jobs=jobs)
    elapsed = time.perf_counter() - start
    with atomic_path(csv) as tmp:
        df.to_csv(tmp, index=False)
    write_columns(csv, columns_frame(df.columns))
    con = _console()
    con.print(compare_table(df, width=con.width))
    # the rows' wall_time are each run's own, side by side on the processes: their sum is not what one waited
    con.print(f"wrote {csv} ({len(df)} rows in {elapsed:.1f} s on {jobs} process{'es' if jobs != 1 else ''}; "
              f"the runs' own wall_time {df['wall_time'].sum():.1f} s in all) and {out / 'compare_columns.csv'} (units)")


@app.command()
def params(scenario: Optional[Path] = ScenarioOpt,
           out: Optional[Path] = typer.Option(None, "--out", "-o", help="Also write provenance.csv here."),
           quiet: bool = typer.Option(False, "--quiet", "-q", help="Accepted as by every command (params shows no "
                                      "progress: it takes well under a second).")) -> None:
    """Every parameter of the scenario with its unit and provenance (study, derived, assumed, user)."""
    import csv

    from rich.table import Table

    from rich.text import Text

    from ..scenario.schema import PROVENANCE_COLUMNS
    from ..study.tables import compact_to_fit

    rows = _scenario(scenario).provenance_rows()
    if out is not None:
        check_out_dir(out)
    con = _console()
    # names whole (to copy or grep) where the terminal has room; narrower, each section's name heads its rows,
    # the unit goes beside the value and the notes keep room to wrap at spaces (provenance.csv has it all)
    grouped = con.width < 140
    cols = [c for c in PROVENANCE_COLUMNS if not (grouped and c == "unit")]
    t = Table(title="Scenario parameters and provenance",
              caption="each section's parameters under its name, the unit beside the value (a wider terminal "
                      "shows the whole names)" if grouped else None)
    for c in cols:
        t.add_column(c, no_wrap=c == "parameter", overflow="fold")
    section = None
    for r in rows:
        cell = dict(zip(PROVENANCE_COLUMNS, (str(v) for v in r)))
        if grouped:
            head, _, name = cell["parameter"].rpartition(".")
            if head != section:
                section = head
                t.add_row(Text(head, style="bold"), *[""] * (len(cols) - 1))
            cell["parameter"] = f"  {name}" if head else name
            cell["value"] = f"{cell['value']} {cell['unit']}".rstrip()
        t.add_row(*[cell[c] for c in cols])
    con.print(compact_to_fit(t, con.width))
    if out is not None:
        with atomic_path(out / "provenance.csv") as tmp, open(tmp, "w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(PROVENANCE_COLUMNS)
            w.writerows(rows)
        _console().print(f"wrote {out / 'provenance.csv'} ({len(rows)} parameters)")
