"""Disturbances on the beam, frequency response and RMS response to white noise.

A disturbance ``w`` (N or N m) enters as ``M q'' + C q' + K q = F V + d w`` with ``d`` the load
vector of a force or moment at a beam node (:func:`disturbance_input`; virtual work on the
node's absolute displacement or slope). Open loop is ``V = 0``; closed loop ``V = -K x``
unsaturated. Everything here is linear algebra (no time stepping).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

if TYPE_CHECKING:  # annotations only: assembly's Plant.disturbance_input imports this module
    from .assembly import Plant

__all__ = [
    "disturbance_input",
    "disturbance_matrix",
    "frequency_grid",
    "frequency_response",
    "impulse_state",
    "natural_frequencies",
    "static_response",
    "white_noise_rms",
]


def disturbance_input(plant: Plant, node: int | str = "tip", kind: str = "force") -> NDArray[np.float64]:
    """Load vector ``d`` over ``q`` of a unit lateral force (N) or moment (N m) at beam ``node``
    (``"tip"``: the last node)."""
    n_e = plant.beam.n_elements
    k = n_e if node == "tip" else node
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k <= n_e:
        raise ValueError(f"node: must be a beam node in [0, {n_e}] or 'tip', got {node!r}")
    if kind not in ("force", "moment"):
        raise ValueError(f"kind: must be 'force' or 'moment', got {kind!r}")
    return np.array(plant.nodal_map[2 * int(k) + (kind == "moment")], dtype=float)


def disturbance_matrix(plant: Plant, d: NDArray[np.float64]) -> NDArray[np.float64]:
    """``E`` with ``x' = A x + B V + E w`` for load vector(s) ``d`` ``(n_q,)`` or ``(n_q, k)``."""
    d = np.asarray(d, dtype=float).reshape(plant.n_q, -1)
    return np.vstack([np.zeros_like(d), np.linalg.solve(plant.M, d)])


def _loop(plant: Plant, K: NDArray | None) -> NDArray[np.float64]:
    return plant.A if K is None else plant.A - plant.B @ np.asarray(K, dtype=float)


def frequency_response(plant: Plant, omega: NDArray, d: NDArray, out_row: NDArray | None = None,
                       K: NDArray | None = None, state_row: NDArray | None = None) -> NDArray[np.complex128]:
    """``G(j omega) = c (j omega I - A_cl)^-1 E`` at ``omega`` (rad/s): output ``out_row`` over ``q``
    (default the tip deflection, m) per unit disturbance ``d``; ``K=None`` open loop (``V = 0``).
    ``state_row`` (over the state ``[q, qdot]``) replaces ``out_row``: a rate, or a signal
    ``C x + D V`` of :func:`~flexdamp.plant.signal_rows` folded into the loop as ``C - D K``."""
    A = _loop(plant, K)
    E = disturbance_matrix(plant, d)[:, 0]
    if state_row is not None:
        c = np.asarray(state_row, float)
    else:
        row = plant.tip_row if out_row is None else np.asarray(out_row, float)
        c = np.concatenate([row, np.zeros(plant.n_q)])
    w = np.asarray(omega, float).reshape(-1)
    # every frequency at once: a stack of (j w I - A) solved against E
    n = A.shape[0]
    Z = np.empty((w.size, n, n), complex)
    Z[:] = -A
    Z[:, np.arange(n), np.arange(n)] += 1j * w[:, None]
    X = np.linalg.solve(Z, np.broadcast_to(E.astype(complex)[:, None], (w.size, n, 1)))[..., 0]
    return X @ c


def natural_frequencies(A: NDArray, zeta_max: float = 0.5) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Undamped natural frequencies ``|lambda| / 2 pi`` (Hz, ascending) and damping ratios
    ``-Re lambda / |lambda|`` of the oscillatory modes of ``x' = A x`` with ``zeta < zeta_max``."""
    lam = np.linalg.eigvals(np.asarray(A, float))
    lam = lam[lam.imag > 1e-9 * np.maximum(1.0, np.abs(lam))]
    zeta = -lam.real / np.abs(lam)
    keep = zeta < zeta_max
    order = np.argsort(np.abs(lam[keep]))
    return np.abs(lam[keep])[order] / (2 * np.pi), zeta[keep][order]


def frequency_grid(loops: list[NDArray], f_min: float, f_max: float, n: int = 400) -> NDArray[np.float64]:
    """Frequencies (Hz) for a Bode plot of the loops ``x' = A x`` (``A`` in ``loops``): ``n``
    log-spaced points in ``[f_min, f_max]``, plus, for every lightly damped mode in range, its
    natural frequency ``|lambda|/2 pi`` and damped frequency ``Im lambda / 2 pi`` exactly and
    points at ``(1 + s zeta)`` times it (``s`` up to 8 half-power widths): the sharp peak of
    a lightly damped mode (``zeta`` ~ 1e-5 here) is then never stepped over."""
    if not 0 < f_min < f_max or not np.isfinite(f_max):
        raise ValueError(f"f_min, f_max: need 0 < f_min < f_max < inf Hz, got {f_min}, {f_max}")
    parts = [np.geomspace(f_min, f_max, int(n))]
    s = np.array([-8, -4, -2, -1, -0.5, -0.25, 0.25, 0.5, 1, 2, 4, 8])
    for A in loops:
        f_n, zeta = natural_frequencies(A)
        z = np.maximum(zeta, 1e-7)
        parts += [f_n, f_n * np.sqrt(1 - zeta**2), (f_n[:, None] * (1 + s[None, :] * z[:, None])).ravel()]
    f = np.unique(np.concatenate(parts))
    return f[(f >= f_min) & (f <= f_max)]


def static_response(plant: Plant, d: NDArray, out_row: NDArray | None = None) -> float:
    """Static output (default the tip deflection, m) per unit load ``d``: ``c K^-1 d``, the
    open loop's zero-frequency limit. Free actuator coordinates (a proof mass's stroke, a
    wheel's angle) make ``K`` singular; the response is then unique when ``d`` and ``c``
    do not act on or see those motions. Raises ``ValueError`` when the output does see a
    zero-stiffness motion (a mechanism, e.g. the root truss with its motors free): no
    static compliance exists."""
    row = plant.tip_row if out_row is None else np.asarray(out_row, float)
    d = np.asarray(d, float)
    _, sv, Vt = np.linalg.svd(plant.K)
    free = Vt[sv <= 1e-10 * sv.max()]  # zero-stiffness motions (rows: unit vectors over q)
    scale = np.linalg.norm(row) * max(1.0, np.abs(free).max(initial=0.0))
    if free.size and (np.abs(free @ row).max() > 1e-9 * scale or np.abs(free @ d).max() > 1e-9 * np.linalg.norm(d)):
        raise ValueError("the open loop is a mechanism: the output sees a zero-stiffness motion, "
                         "so it has no static compliance")
    return float(row @ np.linalg.lstsq(plant.K, d, rcond=None)[0])


def impulse_state(plant: Plant, d: NDArray, impulse: float) -> NDArray[np.float64]:
    """State just after an impulse ``impulse`` (N s, or N m s for a moment) through load ``d``
    from rest: ``M dq' = d * impulse``, so ``x(0+) = [0, M^-1 d impulse] = E impulse``
    (integrating ``M q'' = d impulse delta(t)`` over an instant; ``q`` does not jump)."""
    return disturbance_matrix(plant, d)[:, 0] * float(impulse)


def white_noise_rms(plant: Plant, d: NDArray, intensity: float = 1.0, out_row: NDArray | None = None,
                    K: NDArray | None = None) -> float:
    """Steady RMS of the output (default the tip deflection, m) under white-noise disturbance of
    intensity ``W`` (``E[w(t) w(s)] = W delta(t - s)``, N^2 s) through ``d``: ``sqrt(c X c')`` with
    ``A X + X A' + E W E' = 0``. With ``W = 1`` it is the H2 norm from ``w`` to the output.
    Needs an asymptotically stable loop (a damped structure open loop, or ``K``)."""
    A = _loop(plant, K)
    if not np.max(np.linalg.eigvals(A).real) < 0:
        raise ValueError("the loop is not asymptotically stable: no steady RMS (add damping or a gain K)")
    E = disturbance_matrix(plant, d)
    X = sla.solve_continuous_lyapunov(A, -float(intensity) * E @ E.T)
    row = plant.tip_row if out_row is None else np.asarray(out_row, float)
    c = np.concatenate([row, np.zeros(plant.n_q)])
    return float(np.sqrt(c @ (0.5 * (X + X.T)) @ c))
