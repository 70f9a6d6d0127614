"""The study's indices of one run, named once: what ``J``, ``J_P`` (net, drawn, absolute),
``J_D``, ``J_R`` and the energy audit are. Their integrands are :mod:`.forms`; the Lyapunov
path (:mod:`.lyapunov`) and the integrators' tallies (:mod:`flexdamp.simulate`) both end here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Indices", "energy_audit"]


def energy_audit(E0: float, E_end: float, J_P_net: float, J_R: float, J_S: float | None = None,
                 J_stop: float | None = None, J_W: float | None = None) -> float:
    """``(E0 - E_end + J_P_net - J_R - J_S - J_stop) / E0``: the energy balance over a span, relative to
    the initial mechanical energy ``E0`` (J); zero for an exact run (what the motors put in, net,
    minus the copper loss, the structural dissipation ``J_S`` and what end stops took ``J_stop``, is
    what the structure lost). ``J_S=None``: an undamped structure (the study's); ``J_stop=None``: no
    end stops. ``E_end`` includes any energy stored outside the structure (an inductance's).
    ``J_W``: the work an external disturbance did (J); then
    ``(E0 - E_end + J_P_net + J_W - J_R - J_S - J_stop) / (E0 + |J_W|)`` (a run from rest has
    ``E0 = 0``)."""
    if J_W is not None:
        return (E0 - E_end + J_P_net + J_W - J_R - (J_S or 0.0) - (J_stop or 0.0)) / (E0 + abs(J_W))
    if J_S is None and J_stop is None:
        return (E0 - E_end + J_P_net - J_R) / E0
    if J_stop is None:
        return (E0 - E_end + J_P_net - J_R - J_S) / E0
    return (E0 - E_end + J_P_net - J_R - (J_S or 0.0) - J_stop) / E0


@dataclass(frozen=True)
class Indices:
    """The study's indices of one run.

    Attributes
    ----------
    J : float
        LQR cost ``1/2 int (x'Qx + V'RV) dt`` with the applied (saturated) voltages.
    J_P_net, J_P_drawn, J_P_abs : float
        Electrical energy ``int sum_k V_k i_k dt`` (J): net; drawn only (positive
        power of each motor); absolute (``int sum_k |V_k i_k| dt``).
    J_D : float
        ``int E dt`` (J s), ``E`` the total mechanical energy.
    J_R : float
        Copper loss ``int sum_k R_a i_k^2 dt`` (J).
    J_S : float or None
        Structural dissipation ``int qdot' C_s qdot dt`` (J); ``None`` for an undamped structure
        (and then left out of :meth:`as_dict`, so the study's tables are unchanged).
    J_stop : float or None
        Energy the proof-mass end stops took, ``-int f x' dt`` (J); ``None`` without stops (left
        out of :meth:`as_dict`).
    """

    J: float
    J_P_net: float
    J_P_drawn: float | None
    J_P_abs: float | None
    J_D: float
    J_R: float
    J_S: float | None = None
    J_stop: float | None = None

    def as_dict(self) -> dict[str, float | None]:
        out = dict(self.__dict__)
        for k in ("J_S", "J_stop"):
            if out[k] is None:
                del out[k]
        return out

    @classmethod
    def from_totals(cls, totals: dict[str, float], drawn=None, returned=None) -> "Indices":
        """From the integrals of :func:`~.forms.quadratic_forms`' ``J, J_P, J_D, J_R`` and, when
        the power was split, each motor's drawn (> 0) and returned (< 0) energy (J)."""
        split = drawn is not None
        return cls(
            J=float(totals["J"]),
            J_P_net=float(totals["J_P"]),
            J_P_drawn=float(np.sum(drawn)) if split else None,
            J_P_abs=float(np.sum(drawn) - np.sum(returned)) if split else None,
            J_D=float(totals["J_D"]),
            J_R=float(totals["J_R"]),
            J_S=float(totals["J_S"]) if "J_S" in totals else None,
            J_stop=float(totals["J_stop"]) if "J_stop" in totals else None,
        )
