"""Collocated damping laws: direct velocity feedback (DVF), integral force feedback (IFF) and positive
position feedback (PPF), each motor fed by its own collocated signal, the gain tuned on the root locus.

A motor's collocated signals are those conjugate to its force on the structure: its shaft speed
``omega_k = S_k qdot`` (a tachometer: the actuator's relative velocity; the generalized force per volt
is ``F_k = (K_T / R_a) S_k'``), its shaft angle ``theta_k = S_k q`` (the stroke over the lead) and its
armature current ``i_k`` (the force it applies).

* **DVF** ``V_k = -g omega_k``: the motor's own back-emf already gives ``V = 0`` the damping
  ``(K_T K_B / R_a) S_k' S_k``; DVF makes it ``(K_T (K_B + g) / R_a) S_k' S_k``, symmetric and positive
  semi-definite for every ``g > -K_B``, so the loop is passive (no eigenvalue in the right
  half-plane) on any structure. The geared motors are stiff dampers (a proof mass is nearly locked
  to its node by its back-emf), so the best ``g`` is often negative: less damping, more stroke.
* **IFF** ``x_c' = i_k - w_i x_c``, ``V_k = -g x_c``: the (leaky) integral of the applied force (the
  current; the leak ``w_i`` keeps the integrator from drifting); for the truss links.
* **PPF** ``x_c'' + 2 zeta_f w_f x_c' + w_f^2 x_c = w_f^2 theta_k``, ``V_k = -g x_c``: a filter tuned
  to the beam mode ``target_mode``.

Every law adds a *centering* loop on the drives whose coordinate has no stiffness of its own (a free
proof mass, a wheel, a root bay's plate: :func:`free_drives`): ``V_k -= (R_a / K_T) J_k w_c^2
theta_k``, a spring that suspends the drive's reflected inertia ``J_k = 1 / (S_k M^-1 S_k')`` at
``w_c`` (:data:`CENTERING` of the first beam frequency). A spring is conservative (passivity holds);
without it that coordinate stays a marginal mode and the indices are infinite.

:func:`tune_gain` picks ``g`` (over both signs where the law's sign is not fixed by passivity) for the
largest closed-loop damping ratio of the target beam mode, on the root locus of the scalar gain.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..metrics import damping_ratio, mode_eigenvalue
from ..plant import Plant
from .compensator import Compensator

__all__ = ["dvf", "iff", "ppf", "tune_gain", "tuned", "mode_damping", "free_drives"]

#: The centering corner of DVF, relative to the first beam frequency (assumed).
CENTERING = 0.05
#: The leak of IFF's integrator, relative to the first beam frequency (assumed).
LEAK = 0.1
#: PPF's filter damping ratio (assumed).
PPF_DAMPING = 0.3


def _first_frequency(plant: Plant) -> float:
    return float(plant.locked_modes().omega[0])


def free_drives(plant: Plant) -> NDArray[np.bool_]:
    """Drives whose shaft direction meets no stiffness (``K S_k' = 0`` to 1e-9 of ``|K| |S_k|``)."""
    S = plant.shaft_speed  # (m, n_q), over q
    KS = plant.K @ S.T
    scale = np.abs(plant.K).max() * np.abs(S).max(axis=1)
    return np.linalg.norm(KS, axis=0) <= 1e-9 * scale * np.sqrt(plant.n_q)


def _shaft_rows(plant: Plant) -> tuple[NDArray, NDArray]:
    """Shaft angle and shaft speed rows over the state (``(m, n)`` each)."""
    S, nq = plant.shaft_speed, plant.n_q
    m = plant.n_motors
    return np.hstack([S, np.zeros((m, nq))]), np.hstack([np.zeros((m, nq)), S])


def _centering(plant: Plant) -> tuple[NDArray, NDArray, tuple[str, ...]]:
    """Rows (shaft angles of the free drives), the gain ``(m, n_free)`` (V/rad) and sensor names of
    the centering loop (see the module docstring)."""
    free = free_drives(plant)
    ang, _ = _shaft_rows(plant)
    S = plant.shaft_speed[free]
    J = 1.0 / np.einsum("ij,ji->i", S, np.linalg.solve(plant.M, S.T))  # reflected inertia (kg m^2)
    wc = CENTERING * _first_frequency(plant)
    torque_per_volt = np.array([mt.torque_per_volt for mt in plant.motors])
    gain = np.zeros((plant.n_motors, int(free.sum())))
    gain[np.nonzero(free)[0], np.arange(free.sum())] = J * wc**2 / torque_per_volt[free]
    names = tuple(f"shaft_angle@{d}" for d, f in zip(plant.drive_names, free) if f)
    return ang[free], gain, names


def _law(plant: Plant, name: str, C, D, A_c, B_y, B_u, K_c, K_y, names, gain) -> Compensator:
    """A law with the centering loop appended to its sensors."""
    Cc, Gc, nc_names = _centering(plant)
    C = np.vstack([C, Cc])
    D = np.vstack([D, np.zeros((Cc.shape[0], plant.n_motors))])
    B_y = np.hstack([B_y, np.zeros((B_y.shape[0], Cc.shape[0]))])
    K_y = np.hstack([K_y, Gc])
    return Compensator(name, C, D, A_c, B_y, B_u, K_c, K_y, tuple(names) + nc_names, gain=float(gain))


def dvf(plant: Plant, gain: float) -> Compensator:
    """Direct velocity feedback ``V_k = -g omega_k`` on every motor, with the centering loop (see the
    module docstring); passive for ``gain > -K_B``."""
    m = plant.n_motors
    _, spd = _shaft_rows(plant)
    return _law(plant, "dvf", spd, np.zeros((m, m)), np.zeros((0, 0)), np.zeros((0, m)), np.zeros((0, m)),
                np.zeros((m, 0)), gain * np.eye(m), [f"shaft_speed@{d}" for d in plant.drive_names], gain)


def iff(plant: Plant, gain: float, leak: float | None = None) -> Compensator:
    """Integral force feedback ``x_c' = i_k - w_i x_c``, ``V_k = -g x_c`` on every motor (``leak``:
    ``w_i``, rad/s, default :data:`LEAK` times the first beam frequency), with the centering loop."""
    m, n = plant.n_motors, plant.n_states
    wi = LEAK * _first_frequency(plant) if leak is None else float(leak)
    G = plant.current_matrix
    return _law(plant, "iff", G[:, :n], G[:, n:], -wi * np.eye(m), np.eye(m), np.zeros((m, m)), gain * np.eye(m),
                np.zeros((m, m)), [f"current@{d}" for d in plant.drive_names], gain)


def ppf(plant: Plant, gain: float, target_mode: int = 1, damping: float = PPF_DAMPING) -> Compensator:
    """Positive position feedback: a second-order filter per motor on its shaft angle, tuned to the
    locked beam mode ``target_mode`` (1 = first), ``V_k = -g x_c``, with the centering loop."""
    m = plant.n_motors
    wf = float(plant.locked_modes().omega[target_mode - 1])
    ang, _ = _shaft_rows(plant)
    I, Z = np.eye(m), np.zeros((m, m))
    A_c = np.block([[Z, I], [-wf**2 * I, -2 * damping * wf * I]])
    B_y = np.vstack([Z, wf**2 * I])
    return _law(plant, "ppf", ang, Z, A_c, B_y, np.zeros((2 * m, m)), np.hstack([gain * I, Z]), Z,
                [f"shaft_angle@{d}" for d in plant.drive_names], gain)


def mode_damping(plant: Plant, comp: Compensator, target_mode: int = 1) -> float:
    """Closed-loop damping ratio of beam mode ``target_mode`` under ``comp``
    (:func:`flexdamp.metrics.mode_eigenvalue`); ``-inf`` unless every eigenvalue has ``Re < 0``."""
    Acl = comp.closed_loop_matrix(plant)
    if np.max(np.linalg.eigvals(Acl).real) >= 0:
        return -np.inf
    lam = mode_eigenvalue(plant, Acl, target_mode)
    return -np.inf if lam is None else float(damping_ratio(lam))


def tune_gain(objective: Callable[[float], float], scale: float, signs: tuple[int, ...] = (1,),
              decades: float = 4.0, points: int = 33, refine: int = 40) -> tuple[float, float]:
    """``(g, f(g))`` maximising ``objective`` over ``g = s scale 10^u``, ``|u| <= decades``, ``s`` in ``signs``.

    A log grid of ``points`` per sign, then golden-section search on ``u`` between the best point's
    neighbours (``refine`` iterations): the root locus of one scalar gain. ``-inf`` marks an unstable
    gain. Returns the best gain found and its value.
    """
    u = np.linspace(-decades, decades, points)
    best = (-np.inf, 0.0, 1)
    for s in signs:
        vals = np.array([objective(s * scale * 10**v) for v in u])
        j = int(np.argmax(vals))
        if not np.isfinite(vals[j]):
            continue
        lo, hi = u[max(j - 1, 0)], u[min(j + 1, points - 1)]
        phi = (np.sqrt(5) - 1) / 2
        f = lambda v, s=s: objective(s * scale * 10**v)  # noqa: E731
        a, b = lo + (1 - phi) * (hi - lo), lo + phi * (hi - lo)
        fa, fb = f(a), f(b)
        for _ in range(refine):
            if fa >= fb:
                hi, b, fb = b, a, fa
                a = lo + (1 - phi) * (hi - lo)
                fa = f(a)
            else:
                lo, a, fa = a, b, fb
                b = lo + phi * (hi - lo)
                fb = f(b)
        for v, fv in ((u[j], vals[j]), (a, fa), (b, fb)):
            if fv > best[0]:
                best = (fv, v, s)
    if not np.isfinite(best[0]):
        raise ValueError("gain: no stabilising gain on the searched range")
    return best[2] * scale * 10 ** best[1], float(best[0])


def tuned(plant: Plant, law: str, target_mode: int = 1) -> Compensator:
    """``law`` (``"dvf"``, ``"iff"``, ``"ppf"``) with the gain of largest damping of ``target_mode``."""
    K_B = float(np.mean(plant.K_B))
    R_a = float(np.mean(plant.R_a))
    if law == "dvf":  # g = K_B (10^u - 1): the total back-emf damping scaled by 10^u, passive for every u
        g, _ = tune_gain(lambda a: mode_damping(plant, dvf(plant, K_B * (a - 1)), target_mode), 1.0, (1,),
                         decades=4.5, points=37)
        return dvf(plant, K_B * (g - 1))
    if law == "iff":
        make, scale, signs = (lambda g: iff(plant, g)), R_a * LEAK * _first_frequency(plant), (1, -1)
    elif law == "ppf":
        make, scale, signs = (lambda g: ppf(plant, g, target_mode)), K_B * _first_frequency(plant), (1, -1)
    else:
        raise ValueError(f"law: must be dvf, iff or ppf, got {law!r}")
    g, _ = tune_gain(lambda g: mode_damping(plant, make(g), target_mode), scale, signs)
    return make(g)
