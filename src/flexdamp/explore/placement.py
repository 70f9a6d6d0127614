"""Actuator placement (Sec. 7.4): rank where a set of actuators should sit on the beam.

Each candidate placement gets its own plant, LQR design and exact (unsaturated,
Lyapunov) indices from the same modal initial condition. Small searches are
exhaustive; past ``exhaustive_limit`` candidates a stated heuristic runs instead:
greedy construction (add one actuator at a time at its best node) followed by
single-actuator moves while any improves the ranking index (a local optimum,
reported as such).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
import warnings
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

import numpy as np
import pandas as pd

from ..actuators import Actuator
from ..control import ControlSettings, check_full_state, design_fast, get_controller
from ..metrics import closed_loop_zeta, fast_indices
from ..plant import assemble, deflate_rigid_body
from ..plant.initial import modal_initial_state
from ..simulate import simulate
from ..structure import Beam
from ..study.parallel import Ticker
from ..study.reference import TABLE1_JP_COLUMN
from .pool import map_local

__all__ = ["PlacementProblem", "place", "pareto_front", "ActuatorFactory", "INDEX_COLUMNS", "RANK_KEYS",
           "rank_column", "DEFAULT_JP", "PLACEMENT_COLUMNS", "placement_columns"]

#: The indices of every placement (exact for the unsaturated loop); ``J_P_abs`` is added when ranked by.
INDEX_COLUMNS = ("J", "J_P_net", "J_D", "J_R")
#: What :func:`place` can rank by; ``J_P`` is the variant Table 1 is compared with (:data:`DEFAULT_JP`).
RANK_KEYS = ("J", "J_P", "J_P_net", "J_P_abs", "J_D", "J_R")
#: The J_P variant ``J_P`` means: the one the study report sets beside Table 1's J_P.
DEFAULT_JP = TABLE1_JP_COLUMN


#: What placement.csv's own columns mean (the indices' are :data:`flexdamp.study.cases.COLUMNS`): ``(unit, text)``.
PLACEMENT_COLUMNS: dict[str, tuple[str, str]] = {
    "rank": ("", "1 = best by the ranking (placement.json's ranked_by says by what)"),
    "score": ("", "the value ranked by: the index, or the weighted sum of indices (inf: the placement failed)"),
    "V_command_0": ("V", "max_k |(K x0)_k|: the design's commanded voltage at t = 0 (above V_max: it saturates)"),
    "zeta_min": ("-", "the least closed-loop damping ratio of any beam mode (unsaturated loop)"),
    "pareto": ("", "whether the placement is on the Pareto front of the two plotted indices"),
}


def placement_columns(columns: Iterable[str]) -> pd.DataFrame:
    """``column, unit, description`` of placement.csv's ``columns``: :data:`PLACEMENT_COLUMNS`, else the
    results tables' definitions (:func:`flexdamp.study.cases.columns_frame`)."""
    from ..study.cases import columns_frame

    return columns_frame(columns, own=PLACEMENT_COLUMNS)


def rank_column(key: str, jp: str = DEFAULT_JP) -> str:
    """The table column ``key`` ranks by: ``J_P`` is ``jp`` (``J_P_abs`` or ``J_P_net``)."""
    if key not in RANK_KEYS:
        raise ValueError(f"rank_by: must be one of {', '.join(RANK_KEYS)}, got {key!r}")
    return jp if key == "J_P" else key


@dataclass(frozen=True)
class ActuatorFactory:
    """Picklable ``factory(node) -> Actuator``: one ``kind`` unit with fixed parameters."""

    kind: str
    motor: object
    values: tuple[tuple[str, object], ...] = ()

    def __call__(self, node: int) -> Actuator:
        from ..actuators import actuator_class

        return actuator_class(self.kind)(node=int(node), motor=self.motor, **dict(self.values))


@dataclass(frozen=True)
class PlacementProblem:
    """What to place and how to score it.

    Parameters
    ----------
    beam : Beam
    factory : callable
        ``factory(node) -> Actuator``: one unit at a node (must be picklable for
        ``workers > 1``: a class or ``functools.partial``).
    count : int
        Units to place.
    candidates : sequence of int
        Nodes a unit may take.
    initial : str
        Initial condition (``"all"``, ``"mode1"``...).
    Q, R : float
        LQR weights (the study's 1e4 and 1).
    boundary : str
        ``"clamped"`` or ``"free"`` (a free beam is deflated to its zero-momentum subspace).
    controller : str
        A name of :data:`flexdamp.control.CONTROLLERS`: ``"lqr"`` (the study's ``Q I, R I``)
        or ``"energy_lqr"`` (Sec. 7.2, with ``energy_weight`` and ``stroke_weight``); ``J``
        is always the study's index.
    energy : float, optional
        Strain energy per mode of the initial condition (J); default 100 J for one
        mode, 20 J each for several.
    abs_power : bool
        Also ``J_P_abs``, the integral of ``|p|`` of the unsaturated loop: one time-stepped exact
        run per placement (to the energy tolerance ``1e-6 E0`` or 600 s), so only when ranked by.
    """

    beam: Beam
    factory: Callable[[int], Actuator]
    count: int
    candidates: tuple[int, ...]
    initial: str = "all"
    Q: float = 1e4
    R: float = 1.0
    boundary: str = "clamped"
    controller: str = "lqr"
    energy_weight: float = 0.5
    stroke_weight: float = 1.0
    energy: float | None = None
    abs_power: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.count, int) or self.count < 1:
            raise ValueError(f"count: must be an integer >= 1, got {self.count!r}")
        if len(set(self.candidates)) < self.count:
            raise ValueError(f"candidates: need at least {self.count} distinct nodes, got {len(set(self.candidates))}")
        check_full_state(self.controller)

    def evaluate(self, nodes: Sequence[int]) -> dict:
        """Indices of one placement; errors are recorded, not raised.

        The design is the LQR of the problem's ``controller`` (solved by
        :func:`flexdamp.control.design_fast`),
        the indices are exact for the unsaturated loop (one Lyapunov solve,
        :func:`flexdamp.metrics.fast_indices`), and ``zeta_min`` / ``zeta_1`` are
        closed-loop damping ratios of the labelled beam modes (the open-loop labelling
        is skipped: a search does not need it). The closed loop is decomposed once: the
        design's real Schur form of it (``closed_loop_schur``) serves the stability check,
        the Lyapunov solve and the eigenvectors of the labels.
        """
        row: dict = {"nodes": tuple(int(k) for k in nodes)}
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():  # near-singular Lyapunov solves of hopeless placements
                warnings.simplefilter("ignore", RuntimeWarning)
                self._evaluate_into(row, nodes)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError, MemoryError) as exc:  # one placement, not the search
            row.update({k: np.nan for k in INDEX_COLUMNS + (("J_P_abs",) if self.abs_power else ())})
            row["error"] = f"{type(exc).__name__}: {exc}"
        row["wall_time"] = time.perf_counter() - t0  # as every results table names it
        return row

    def _setup(self, nodes: Sequence[int]):
        plant = assemble(self.beam, [self.factory(k) for k in nodes], boundary=self.boundary)
        if plant.boundary == "free":
            plant, _ = deflate_rigid_body(plant)
        controller = get_controller(self.controller)
        settings = ControlSettings(self.Q, self.R, self.energy_weight, self.stroke_weight)
        design = controller.design(plant, settings, solver=design_fast)
        x0 = modal_initial_state(plant, self.initial, energy=self.energy)
        # J is always the study's index (Q I, R I), whatever the controller minimised
        weights = (plant.state_weight(self.Q), self.R * np.eye(plant.n_motors))
        return plant, controller, design, x0, weights

    def start_energy(self, nodes: Sequence[int]) -> float:
        """``E0`` (J): the mechanical energy of the initial condition on placement ``nodes``."""
        plant, _, _, x0, _ = self._setup(nodes)
        return float(plant.energy(x0))

    def saturated(self, nodes: Sequence[int], **simulate_kwargs) -> dict:
        """Indices of one placement from a time-stepped run WITH the motors' voltage limit
        (:func:`flexdamp.simulate.simulate`; ``simulate_kwargs`` e.g. the scenario's
        ``method, options, t_max, energy_tol``): ``J, J_P_net, J_P_abs, J_D, J_R, saturated_time``."""
        plant, _, design, x0, weights = self._setup(nodes)
        kw = {k: v for k, v in simulate_kwargs.items() if k not in ("out_dt",)}
        res = simulate(plant, design, x0, J_weights=weights, **kw)
        ind = res.indices
        return {"nodes": tuple(int(k) for k in nodes), "J": ind.J, "J_P_net": ind.J_P_net, "J_P_abs": ind.J_P_abs,
                "J_D": ind.J_D, "J_R": ind.J_R, "saturated_time": res.saturated_time_any, "error": ""}

    def _evaluate_into(self, row: dict, nodes: Sequence[int]) -> None:
        plant, controller, design, x0, (Qs, Rs) = self._setup(nodes)
        # the design's Schur form of the closed loop serves the indices and the labels too
        schur = getattr(design, "closed_loop_schur", None)
        vals = fast_indices(plant, design.K, x0, Qs, Rs, schur=schur)
        # J from the Lyapunov solve, not x0' S x0: it is stationary in the gain, so a Riccati
        # residual of 1e-5 (a stiff plant) moves it by 1e-11, x0' S x0 by 1e-7
        row.update({"J": vals["J"], "J_P_net": vals["J_P"], "J_D": vals["J_D"], "J_R": vals["J_R"]})
        if self.abs_power:
            run = simulate(plant, design, x0, V_max=np.inf, J_weights=(Qs, Rs), out_dt=0.1)
            row["J_P_abs"] = float(run.indices.J_P_abs)
        # the commanded voltage at t = 0, max_k |(K x0)_k| (V): exact, and a lower bound on the unsaturated
        # loop's peak, so a placement whose indices need more than the motors' V_max shows itself
        row["V_command_0"] = float(np.max(np.abs(design.K @ x0)))
        zeta = closed_loop_zeta(plant, design.K, schur=schur)  # by beam mode, lowest first
        row["zeta_min"] = float(zeta.min())
        row["zeta_1"] = float(zeta[0])
        row["riccati_residual"] = design.residual
        row["error"] = ""


def _score(row: dict, rank_by: str, weights: dict[str, float] | None) -> float:
    if row.get("error"):
        return math.inf
    if weights:
        return float(sum(w * row[k] for k, w in weights.items()))
    return float(row[rank_by])


def workers_used(placements: int, workers: int) -> int:
    """The processes a search of ``placements`` runs on with ``workers`` asked for: one where too few
    placements would pay for the processes (fewer than 4 a worker)."""
    return 1 if workers <= 1 or placements < 4 * workers else workers


def _evaluate_all(problem: PlacementProblem, placements: list[tuple[int, ...]], workers: int,
                  on_row: Callable[[dict], None]) -> list[dict]:
    workers = workers_used(len(placements), workers)
    chunk = 1 if workers == 1 else max(1, min(16, len(placements) // (workers * 8)))
    out = []
    for row in map_local(problem.evaluate, placements, workers, chunksize=chunk):
        out.append(row)
        on_row(row)
    return out


def place(
    problem: PlacementProblem,
    *,
    rank_by: str = "J_D",
    weights: dict[str, float] | None = None,
    workers: int = 1,
    exhaustive_limit: int = 5000,
    progress: Callable[[str, int, int | None], None] | None = None,
    jp: str = DEFAULT_JP,
) -> tuple[pd.DataFrame, str]:
    """Rank placements; returns the table (best first) and the method used.

    Parameters
    ----------
    rank_by : {"J", "J_P", "J_P_net", "J_P_abs", "J_D", "J_R"}
        Index to minimise (ignored when ``weights`` is given); ``J_P`` is ``jp``. Every index is
        of the unsaturated loop (no voltage limit): exact to t = inf, except ``J_P_abs`` (one
        time-stepped run per placement, computed only when ranked by).
    weights : dict, optional
        Minimise ``sum(w * index)``, e.g. ``{"J_D": 1.0, "J_R": 10.0}``.
    workers : int
        Local processes.
    exhaustive_limit : int
        Largest number of combinations searched exhaustively.
    progress : callable, optional
        ``progress(description, done, total)`` after each placement: its nodes, the
        placements evaluated so far, and their number (``None`` for the heuristic, whose
        count is not known in advance).
    jp : {"J_P_abs", "J_P_net"}
        The variant ``J_P`` means (default :data:`DEFAULT_JP`, the one set beside Table 1).

    The table's ``attrs["ranked_by"]`` says what it is ranked by.
    """
    if jp not in ("J_P_abs", "J_P_net"):
        raise ValueError(f"jp: must be J_P_abs or J_P_net, got {jp!r}")
    rank_by = rank_column(rank_by, jp)
    if weights:
        unknown = [k for k in weights if k not in RANK_KEYS]
        if unknown:
            raise ValueError(f"weights: unknown index {unknown[0]!r}; use {', '.join(RANK_KEYS)}")
        weights = {rank_column(k, jp): w for k, w in weights.items()}
    if "J_P_abs" in ([rank_by] if not weights else list(weights)) and not problem.abs_power:
        problem = dataclasses.replace(problem, abs_power=True)
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    nodes = tuple(sorted(set(problem.candidates)))
    total = math.comb(len(nodes), problem.count)
    exhaustive = total <= exhaustive_limit
    ticker = Ticker(progress, total if exhaustive else None)

    def tick(row: dict) -> None:
        ticker(f"nodes {','.join(map(str, row['nodes']))}")

    greedy = None
    if exhaustive:
        placements = list(itertools.combinations(nodes, problem.count))
        rows = _evaluate_all(problem, placements, workers, tick)
        method = f"exhaustive ({total} placements)"
    else:
        rows, method, greedy = _greedy_then_local(problem, nodes, rank_by, weights, workers, tick)
    table = pd.DataFrame.from_records(rows)
    table["score"] = [_score(r, rank_by, weights) for r in rows]
    table = table.sort_values(["score", "nodes"], kind="stable").reset_index(drop=True)
    table.insert(0, "rank", np.arange(1, len(table) + 1))
    table.attrs["method"] = method
    table.attrs["greedy_start"] = greedy  # None when exhaustive
    key = " + ".join(f"{w:g} {k}" for k, w in weights.items()) if weights else rank_by
    table.attrs["ranked_by"] = f"{key}, minimised, of the unsaturated loop (no voltage limit)"
    return table, method


def _greedy_then_local(problem, nodes, rank_by, weights, workers, on_row):
    seen: dict[tuple[int, ...], dict] = {}

    def run(batch: Iterable[tuple[int, ...]]) -> None:
        todo = sorted({tuple(sorted(b)) for b in batch} - seen.keys())
        for row in _evaluate_all(problem, todo, workers, on_row):
            seen[row["nodes"]] = row

    def best(batch):
        return min((seen[tuple(sorted(b))] for b in batch), key=lambda r: (_score(r, rank_by, weights), r["nodes"]))

    current: tuple[int, ...] = ()
    for _ in range(problem.count):
        batch = [tuple(sorted(current + (k,))) for k in nodes if k not in current]
        run(batch)
        current = best(batch)["nodes"]
    greedy = current
    moves = 0
    while True:
        batch = [tuple(sorted(set(current) - {a} | {b})) for a in current for b in nodes if b not in current]
        run(batch)
        cand = best(batch + [current])
        if cand["nodes"] == current:
            break
        current, moves = cand["nodes"], moves + 1
    return list(seen.values()), (
        f"greedy + single moves ({len(seen)} placements evaluated, greedy start {','.join(map(str, greedy))}, "
        f"{moves} improving moves; a local optimum, not proven global)"
    ), greedy


def pareto_front(table: pd.DataFrame, x: str = "J_P_net", y: str = "J_D") -> pd.DataFrame:
    """Placements not dominated in (``x``, ``y``), both minimised, sorted by ``x``."""
    ok = table[table["error"] == ""].sort_values([x, y])
    front, best_y = [], math.inf
    for idx, row in ok.iterrows():
        if row[y] < best_y:
            front.append(idx)
            best_y = row[y]
    return table.loc[front]
