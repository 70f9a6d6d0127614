"""How exact ``flexdamp place``'s indices are: ``python benchmarks/place_accuracy.py [--stride 11]``.

For every ``stride``-th placement of the README example (3 proof masses, 20 elements), the
indices ``J, J_D, J_P`` (net) of ``PlacementProblem``'s path (the Hamiltonian-Schur gain,
``fast_indices`` on the balanced closed loop's Schur form) are set against a reference in
extended precision (NumPy ``longdouble``, eps 1e-19): the Riccati solution refined by Newton
steps whose residuals are formed in ``longdouble``, then ``Y = int x x' dt`` of its loop refined
the same way (residual in ``longdouble``, corrections by the double solver: the fixed point is
the solution of the ``longdouble`` equation, whatever the solver's own error; the corrections
settle near 1e-11 of ``Y``, the floor set by ``||A|| ||Y||`` against ``x0 x0'``).

Also shown: the path that skips the closed loop's own Schur form and solves on the
Hamiltonian's stable block instead (``A_cl = U11 T11 U11^-1``, ``Y = U11 Z U11'`` with
``T11 Z + Z T11' = -z z'``, ``z = U11^-1 x0``), the "one decomposition" idea: it is as close to
the reference in the median but up to 10x farther on placements whose ``U11`` is ill
conditioned (``cond(U11)`` up to 1e10 near the root), so it was not adopted.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy is imported

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402

from flexdamp.actuators.motor import armature_current  # noqa: E402
from flexdamp.control import design_fast  # noqa: E402
from flexdamp.metrics import fast_indices, solve_lyapunov  # noqa: E402
from flexdamp.plant import assemble, modal_initial_state  # noqa: E402
from flexdamp.scenario import load_scenario  # noqa: E402
from flexdamp.structure import Beam  # noqa: E402

L = np.longdouble
KEYS = ("J", "J_D", "J_P")


def refined_lyapunov(A: np.ndarray, C: np.ndarray, steps: int = 4) -> np.ndarray:
    """``A X + X A' = C`` (``longdouble`` arrays), refined: residuals in ``longdouble``, corrections in double."""
    Ad = A.astype(float)
    X = solve_lyapunov(Ad, C.astype(float)).astype(L)
    for _ in range(steps):
        X = X + solve_lyapunov(Ad, (C - (A @ X + X @ A.T)).astype(float)).astype(L)
    return X


def refined_care(A, B, Q, S0, steps: int = 5) -> np.ndarray:
    """Stabilising ``A'S + SA - SBB'S + Q = 0`` (``R = I``) by Newton from ``S0``, residuals in ``longdouble``."""
    A, B, Q, S = (np.asarray(X).astype(L) for X in (A, B, Q, S0))
    for _ in range(steps):
        K = B.T @ S
        res = A.T @ S + S @ A - S @ B @ K + Q
        dS = solve_lyapunov((A - B @ K).astype(float).T, -res.astype(float)).astype(L)
        S = S + 0.5 * (dS + dS.T)
    return S


def indices(plant, K, Y, q: float) -> dict[str, float]:
    """``J, J_D, J_P`` from ``Y`` in ``longdouble`` (the forms of :func:`flexdamp.metrics.fast_indices`)."""
    V = -np.asarray(K).astype(L)
    I = armature_current(V, plant.motor_speed_matrix.astype(L), plant.K_B[:, None].astype(L),
                         plant.R_a[:, None].astype(L))
    VY = V @ Y
    return {"J": float(0.5 * (q * np.trace(Y) + np.sum(VY * V))),
            "J_D": float(np.sum(plant.energy_matrix.astype(L) * Y)),
            "J_P": float(np.sum(VY * I))}


def hamiltonian_block_indices(plant, K, x0, q: float) -> tuple[dict[str, float], float]:
    """The indices solved on the Hamiltonian's stable block (not adopted), and ``cond(U11)``."""
    A, B, n = plant.A, plant.B, plant.n_states
    H = np.block([[A, -B @ B.T], [-q * np.eye(n), -A.T]])
    Hb, (scale, _) = sla.matrix_balance(H, permute=False, separate=True)
    T, U, _ = sla.schur(Hb, output="real", sort="lhp")
    T11, U11 = T[:n, :n], (scale[:, None] * U[:, :n])[:n]
    z = np.linalg.solve(U11, x0)
    trsyl = sla.get_lapack_funcs("trsyl", (T11,))
    Z, s, _ = trsyl(T11, T11, -np.outer(z, z), tranb="T")
    Y = U11 @ (s * Z) @ U11.T
    return indices(plant, K, (0.5 * (Y + Y.T)).astype(L), q), float(np.linalg.cond(U11))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stride", type=int, default=11, help="every stride-th of the 1140 placements")
    a = ap.parse_args()
    sc = load_scenario()
    b = sc.beam()
    beam = Beam(b.length, b.EI, b.mass_per_length, 20)
    unit = sc.actuators("proof_mass", None)[0]
    q = 1e4
    errs: dict[str, dict[str, list[float]]] = {"this path": {k: [] for k in KEYS},
                                               "Hamiltonian block": {k: [] for k in KEYS}}
    worst = (0.0, None)
    for nodes in list(itertools.combinations(range(1, 21), 3))[:: a.stride]:
        p = assemble(beam, [dataclasses.replace(unit, node=k) for k in nodes])
        Q, R = p.state_weight(q), np.eye(p.n_motors)
        assert np.array_equal(Q, q * np.eye(p.n_states))
        d = design_fast(p.A, p.B, Q, R)
        x0 = modal_initial_state(p, "all")
        S = refined_care(p.A, p.B, Q, d.S)
        K = p.B.astype(L).T @ S
        ref = indices(p, K, refined_lyapunov(p.A.astype(L) - p.B.astype(L) @ K, -np.outer(x0, x0).astype(L)), q)
        mine = fast_indices(p, d.K, x0, Q, R)
        block, cond = hamiltonian_block_indices(p, d.K, x0, q)
        for k in KEYS:
            errs["this path"][k].append(abs(mine[k] - ref[k]) / abs(ref[k]))
            errs["Hamiltonian block"][k].append(abs(block[k] - ref[k]) / abs(ref[k]))
        worst = max(worst, (cond, nodes), key=lambda w: w[0])
    count = len(errs["this path"]["J"])
    print(f"{count} placements of the README example; relative error against the extended-precision reference")
    for name, e in errs.items():
        print(f"  {name:18s} " + "; ".join(f"{k} median {np.median(v):.1e} max {np.max(v):.1e}" for k, v in e.items()))
    for k in KEYS:
        mine, block = np.array(errs["this path"][k]), np.array(errs["Hamiltonian block"][k])
        print(f"  {k}: the Hamiltonian block is farther on {np.sum(block > mine)} of {count}, "
              f"10x farther on {np.sum(block > 10 * mine)}")
    print(f"  largest cond(U11) {worst[0]:.1e} at nodes {worst[1]}")


if __name__ == "__main__":
    main()
