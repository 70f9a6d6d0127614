"""A lower bound on J_D for the inertial actuators from their velocity authority.

Derivation (one proof mass or reaction wheel; several add). Let the moving part (mass or
wheel inertia ``mu``) move relative to its stator at ``u = G w`` (``w`` the motor speed, ``G``
the lead or gear ratio) on a beam node whose absolute displacement (or slope) is ``y``. Its
absolute velocity is ``v = y' + u`` and the force (moment) it puts on the structure is
``-mu v'``. The structure's energy changes by that force's power ``-mu v' y'``, the moving
part's kinetic energy by ``mu v v'``, so the total mechanical energy ``E`` obeys

    dE/dt = mu v' (v - y') = mu v' u = mu y'' u + d/dt(mu u^2 / 2).

Integrating from rest of the moving part (``u(0) = 0``) and dropping ``-mu u(T)^2/2 <= 0``:

    E(0) - E(T) <= mu int |y''| |u| dt <= mu u_max int |y''| dt.

The motor cannot drive the moving part faster than its no-load speed at the rail, so
``|u| <= u_max = V_max G / K_B`` (the **velocity authority**; up to the small quasi-static lag
``mu G^2 R_a |y''| / (K_B K_T)`` when the structure drags the part along, which
:func:`velocity_authority` adds; :func:`jd_lower_bound` takes ``|y''| <= A_0 W^2``, the mode's
largest acceleration at ``E0``). Over one cycle of a mode of frequency ``W`` with node
amplitude ``A``, ``int |y''| dt = 4 A W``, so the energy removed per cycle is at most
``4 mu u_max A W``. With the mode mass-normalised (``phi' M phi = 1``), ``E = W^2 a^2 / 2``
and ``A = |phi_node| a``, per unit time (a cycle is ``2 pi / W``):

    dE/dt >= -c sqrt(E),   c = (2 sqrt(2) / pi) W sum_k mu_k u_max,k |phi_k|,

so ``sqrt(E(t)) >= sqrt(E0) - c t / 2`` and

    J_D = int E dt >= 2 E0^(3/2) / (3 c).

Assumptions: the beam moves in one slowly decaying mode (the single-mode initial conditions;
no bound is given for the "all" condition) and the speed limit above. Both are checked, not
assumed, by the tests: every simulated single-mode run of the inertial actuators respects it.
It applies to the proof mass and the reaction wheel; the planar truss (a kinematic drive)
has no such limit, and the planar truss proof mass's plate is driven through three links
(not covered here).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..plant import Plant

__all__ = ["velocity_authority", "jd_lower_bound", "INERTIAL_KINDS"]

INERTIAL_KINDS = ("proof_mass", "reaction_wheel")


def velocity_authority(plant: Plant, accel: float = 0.0) -> list[dict[str, Any]]:
    """Per inertial actuator: moving part's ``mu``, gain ``G``, ``u_max = V_max G / K_B`` (plus the
    quasi-static lag at acceleration ``accel``), its node and motion."""
    out = []
    for a in plant.actuators:
        if a.kind not in INERTIAL_KINDS:
            continue
        mass, inertia, G = a.moving()
        mu = mass if a.motion == "lateral" else inertia
        m = a.motor
        vmax = math.inf if m.V_max is None else m.V_max
        lag = mu * G ** 2 * m.R_a * abs(accel) / (m.K_B * m.K_T)
        out.append({"kind": a.kind, "node": a.node, "motion": a.motion, "mu": mu, "G": G,
                    "u_max": vmax * G / m.K_B + lag})
    return out


def jd_lower_bound(plant: Plant, mode: int, E0: float) -> dict[str, Any]:
    """``J_D >= 2 E0^1.5 / (3 c)`` for mode ``mode`` (1-based, locked structure) at ``E0`` J.

    Returns ``{"bound", "c", "omega", "terms"}``; ``bound`` is 0 when the plant has no inertial
    actuator with a finite voltage limit (no bound then)."""
    locked = plant.locked_modes()
    flexible = np.flatnonzero(locked.omega > 1e-6 * max(locked.omega.max(), 1e-300))
    j = flexible[mode - 1]
    W = float(locked.omega[j])
    phi = locked.shapes[:, j]
    phi = phi / math.sqrt(float(phi @ plant.M @ phi))
    terms = []
    c = 0.0
    for a in velocity_authority(plant):
        frame = plant.frames[f"beam.node{a['node']}"]
        row = frame.lateral if a["motion"] == "lateral" else frame.rotation
        amp = abs(float(row @ phi))
        # the largest node acceleration the mode reaches from E0 sets the quasi-static lag
        accel = amp * math.sqrt(2 * E0) * W
        va = next(v for v in velocity_authority(plant, accel) if v["node"] == a["node"] and v["kind"] == a["kind"])
        ck = 2 * math.sqrt(2) / math.pi * W * va["mu"] * va["u_max"] * amp
        terms.append({**va, "phi": amp, "c": ck})
        c += ck
    bound = 2 * E0 ** 1.5 / (3 * c) if c > 0 and math.isfinite(c) else 0.0
    return {"bound": bound, "c": c, "omega": W, "terms": terms}
