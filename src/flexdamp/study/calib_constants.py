"""The lost constants a calibration may fit: where each sits in a scenario, its plausible range,
scale and prior (``parameters.md``). Part of :mod:`flexdamp.study.calibrate`."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FitParam", "PARAMS", "DEFAULT_PARAMS", "PRIOR_SIGMA", "TRUSS_KINDS", "Anchor", "ANCHORS"]

TRUSS_KINDS = ("planar_truss", "planar_truss_proof_mass")


@dataclass(frozen=True)
class FitParam:
    """One lost constant: where it sits in a scenario, its plausible range and scale (``parameters.md``).

    ``prior``: the fit adds a weak prior residual ``(u - u_default) / prior_sigma`` in the
    scaled coordinate ``u`` (``[0, 1]`` over the range), so constants with priors are
    pulled back towards the default and do not get free rein. ``kinds``: the actuator systems
    whose plants depend on it (``None``: all). ``lyapunov``: whether it changes the
    unsaturated indices (the voltage limit does not).
    """

    name: str
    label: str
    unit: str
    paths: tuple[tuple[str, str], ...]
    lo: float
    hi: float
    log: bool
    prior: bool = False
    kinds: tuple[str, ...] | None = None
    lyapunov: bool = True

    def value(self, u: float) -> float:
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return float(self.lo * (self.hi / self.lo) ** u)
        return float(self.lo + (self.hi - self.lo) * u)

    def unit_coord(self, v: float) -> float:
        if self.log:
            return float(math.log(v / self.lo) / math.log(self.hi / self.lo))
        return float((v - self.lo) / (self.hi - self.lo))

    def spread(self, sigma_u: float) -> str:
        """A one-sigma spread in the constant's own terms (a factor on a log scale)."""
        if not np.isfinite(sigma_u):
            return "unbounded"
        if self.log:
            f = (self.hi / self.lo) ** sigma_u
            return f"x/ {f:.3g}" if f < 1e6 else "x/ >1e6"
        return f"+- {(self.hi - self.lo) * sigma_u:.3g} {self.unit}".rstrip()


def _truss(key: str) -> tuple[tuple[str, str], ...]:
    return (("planar_truss", key), ("planar_truss_proof_mass", key))


#: The fit candidates, ranges and scales from ``parameters.md``'s plausible-range table. The
#: beam's mass per length is varied with ``EI`` held (the study's 20 J <-> 0.089 m statement
#: fixes ``EI/L^3``), so the first frequency follows the mass.
PARAMS: dict[str, FitParam] = {p.name: p for p in (
    FitParam("rho", "beam mass per length (EI held)", "kg/m", (("beam", "mass_per_length"),), 3.0, 45.0, True),
    FitParam("R_a", "armature resistance", "Ohm", (("motor", "R_a"),), 0.5, 20.0, True),
    FitParam("V_max", "voltage limit", "V", (("motor", "V_max"),), 20.0, 300.0, True, lyapunov=False),
    FitParam("d", "truss half-width d", "m", _truss("d"), 0.3, 1.2, False, prior=True, kinds=TRUSS_KINDS),
    FitParam("h", "truss bay height h", "m", _truss("h"), 0.5, 2.24, False, prior=True, kinds=TRUSS_KINDS),
    FitParam("m_i", "link moving mass m_i", "kg", _truss("link_moving_mass"), 0.5, 10.0, True, prior=True,
             kinds=TRUSS_KINDS),
    FitParam("r_i", "link offset r_i", "m", _truss("link_offset"), 0.1, 0.6, False, prior=True, kinds=TRUSS_KINDS),
    FitParam("J_phi", "link pivot inertia J_i_phi", "kg m^2", _truss("link_pivot_inertia"), 0.05, 2.0, True,
             prior=True, kinds=TRUSS_KINDS),
    FitParam("J_l", "link extension inertia J_i_l", "kg", _truss("link_extension_inertia"), 0.2, 8.0, True,
             prior=True, kinds=TRUSS_KINDS),
)}
DEFAULT_PARAMS = ("rho", "R_a")


@dataclass(frozen=True)
class Anchor:
    """What a constant's default was chosen to match (``parameters.md``): a fitted value that leaves
    ``lo``-``hi`` no longer stands for the physical constant the default did.

    ``quantity``: the anchored quantity in words; ``frequency``: whether it is the bare beam's first
    bending frequency (Hz, from the mass per length with ``EI`` and the length held) rather than the
    constant itself.
    """

    lo: float
    hi: float
    unit: str
    quantity: str
    source: str
    frequency: bool = False

    def value(self, v: float, EI: float | None = None, length: float | None = None) -> float | None:
        """The anchored quantity at constant value ``v`` (``None``: a frequency without ``EI`` and ``length``)."""
        if not self.frequency:
            return float(v)
        if EI is None or length is None:
            return None
        from ..structure import bending_cantilever_frequencies

        return float(bending_cantilever_frequencies(EI, v, length, 1)[0] / (2 * math.pi))


#: The anchors of the fitted defaults, from ``parameters.md``'s constants table.
ANCHORS: dict[str, Anchor] = {
    "rho": Anchor(0.8, 0.9, "Hz", "bare first bending frequency", "the Mini-Mast's first bending modes",
                  frequency=True),
    "R_a": Anchor(1.0, 5.0, "Ohm", "armature resistance", "servo motors of this torque constant"),
}
#: One sigma of the priors, in the scaled coordinate (half the plausible range).
PRIOR_SIGMA = 0.5
