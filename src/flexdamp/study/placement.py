"""Actuator placement (Sec. 7.4): rank where a set of actuators should sit on the beam.

Each candidate placement gets its own plant, LQR design and exact (unsaturated,
Lyapunov) indices from the same modal initial condition. Small searches are
exhaustive; past ``exhaustive_limit`` candidates a stated heuristic runs instead:
greedy construction (add one actuator at a time at its best node) followed by
single-actuator moves while any improves the ranking index (a local optimum,
reported as such).
"""

from __future__ import annotations

import itertools
import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

import numpy as np
import pandas as pd

from ..actuators import Actuator
from ..control.care import lqr_fast
from ..metrics.lyapunov import fast_indices
from ..metrics.damping import modal_damping
from ..plant import assemble
from ..simulate.initial import modal_initial_state
from ..structure import Beam

__all__ = ["PlacementProblem", "place", "pareto_front", "INDEX_COLUMNS"]

INDEX_COLUMNS = ("J", "J_P", "J_D", "J_R")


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
        ``"clamped"`` or ``"free"``.
    """

    beam: Beam
    factory: Callable[[int], Actuator]
    count: int
    candidates: tuple[int, ...]
    initial: str = "all"
    Q: float = 1e4
    R: float = 1.0
    boundary: str = "clamped"

    def __post_init__(self) -> None:
        if not isinstance(self.count, int) or self.count < 1:
            raise ValueError(f"count: must be an integer >= 1, got {self.count!r}")
        if len(set(self.candidates)) < self.count:
            raise ValueError(f"candidates: need at least {self.count} distinct nodes, got {len(set(self.candidates))}")

    def evaluate(self, nodes: Sequence[int]) -> dict:
        """Indices of one placement; errors are recorded, not raised."""
        row: dict = {"nodes": tuple(int(k) for k in nodes)}
        t0 = time.perf_counter()
        try:
            plant = assemble(self.beam, [self.factory(k) for k in nodes], boundary=self.boundary)
            design = lqr_fast(plant.A, plant.B, self.Q, self.R)
            x0 = modal_initial_state(plant, self.initial)
            vals = fast_indices(plant, design.K, x0, design.Q, design.R)
            damping = modal_damping(plant, design.K, open_loop=False)
            row.update({k: vals[k] for k in INDEX_COLUMNS})
            row["J"] = 0.5 * float(x0 @ design.S @ x0)  # exact from the Riccati solution
            row["zeta_min"] = float(damping["zeta_closed"].min())
            row["zeta_mode1"] = float(damping["zeta_closed"].iloc[0])
            row["riccati_residual"] = design.residual
            row["error"] = ""
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            row.update({k: np.nan for k in INDEX_COLUMNS})
            row["error"] = f"{type(exc).__name__}: {exc}"
        row["seconds"] = time.perf_counter() - t0
        return row


def _score(row: dict, rank_by: str, weights: dict[str, float] | None) -> float:
    if row.get("error"):
        return math.inf
    if weights:
        return float(sum(w * row[k] for k, w in weights.items()))
    return float(row[rank_by])


def _evaluate_all(problem: PlacementProblem, placements: list[tuple[int, ...]], workers: int, progress) -> list[dict]:
    if workers <= 1 or len(placements) < 4 * workers:
        out = []
        for p in placements:
            out.append(problem.evaluate(p))
            if progress:
                progress(1)
        return out
    chunk = max(1, len(placements) // (workers * 8))
    out = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for row in pool.map(problem.evaluate, placements, chunksize=chunk):
            out.append(row)
            if progress:
                progress(1)
    return out


def place(
    problem: PlacementProblem,
    *,
    rank_by: str = "J_D",
    weights: dict[str, float] | None = None,
    workers: int = 1,
    exhaustive_limit: int = 5000,
    progress: Callable[[int], None] | None = None,
) -> tuple[pd.DataFrame, str]:
    """Rank placements; returns the table (best first) and the method used.

    Parameters
    ----------
    rank_by : {"J", "J_P", "J_D", "J_R"}
        Index to minimise (ignored when ``weights`` is given).
    weights : dict, optional
        Minimise ``sum(w * index)``, e.g. ``{"J_D": 1.0, "J_R": 10.0}``.
    workers : int
        Local processes.
    exhaustive_limit : int
        Largest number of combinations searched exhaustively.
    """
    if rank_by not in INDEX_COLUMNS:
        raise ValueError(f"rank_by: must be one of {', '.join(INDEX_COLUMNS)}, got {rank_by!r}")
    if weights:
        unknown = [k for k in weights if k not in INDEX_COLUMNS]
        if unknown:
            raise ValueError(f"weights: unknown index {unknown[0]!r}; use {', '.join(INDEX_COLUMNS)}")
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    nodes = tuple(sorted(set(problem.candidates)))
    total = math.comb(len(nodes), problem.count)
    if total <= exhaustive_limit:
        placements = list(itertools.combinations(nodes, problem.count))
        rows = _evaluate_all(problem, placements, workers, progress)
        method = f"exhaustive ({total} placements)"
    else:
        rows, method = _greedy_then_local(problem, nodes, rank_by, weights, workers, progress)
    table = pd.DataFrame.from_records(rows)
    table["score"] = [_score(r, rank_by, weights) for r in rows]
    table = table.sort_values(["score", "nodes"], kind="stable").reset_index(drop=True)
    table.insert(0, "rank", np.arange(1, len(table) + 1))
    return table, method


def _greedy_then_local(problem, nodes, rank_by, weights, workers, progress) -> tuple[list[dict], str]:
    seen: dict[tuple[int, ...], dict] = {}

    def run(batch: Iterable[tuple[int, ...]]) -> None:
        todo = sorted({tuple(sorted(b)) for b in batch} - seen.keys())
        for row in _evaluate_all(problem, todo, workers, progress):
            seen[row["nodes"]] = row

    def best(batch):
        return min((seen[tuple(sorted(b))] for b in batch), key=lambda r: (_score(r, rank_by, weights), r["nodes"]))

    current: tuple[int, ...] = ()
    for _ in range(problem.count):
        batch = [current + (k,) for k in nodes if k not in current]
        run(batch)
        current = best(batch)["nodes"]
    moves = 0
    while True:
        batch = [tuple(sorted(set(current) - {a} | {b})) for a in current for b in nodes if b not in current]
        run(batch)
        cand = best(batch + [current])
        if cand["nodes"] == current:
            break
        current, moves = cand["nodes"], moves + 1
    return list(seen.values()), (
        f"greedy + single moves ({len(seen)} placements evaluated, {moves} improving moves; a local optimum)"
    )


def pareto_front(table: pd.DataFrame, x: str = "J_P", y: str = "J_D") -> pd.DataFrame:
    """Placements not dominated in (``x``, ``y``), both minimised, sorted by ``x``."""
    ok = table[table["error"] == ""].sort_values([x, y])
    front, best_y = [], math.inf
    for idx, row in ok.iterrows():
        if row[y] < best_y:
            front.append(idx)
            best_y = row[y]
    return table.loc[front]
