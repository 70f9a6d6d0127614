"""External disturbances during a run: an impulse, a step or band-limited white noise.

A force (N) or moment (N m) ``w(t)`` at a beam node enters ``M q'' + C q' + K q = F V + d w``
through the load vector ``d`` of :func:`flexdamp.plant.disturbance_input`, so the loop is
``x' = A x + B sat(-K x) + e w(t)`` with ``e = [0; M^-1 d]``.

* ``impulse``: ``w = I delta(t)`` (``amplitude`` I in N s, or N m s). Integrating
  ``M q'' = d I delta(t)`` over an instant, ``q`` does not jump and ``M dq' = d I``: the run
  starts from ``x0 + e I`` (:func:`flexdamp.plant.impulse_state`). Any method, the exact
  engine included, runs it.
* ``step``: ``w = amplitude`` (N) for ``t >= 0``.
* ``noise``: ``w`` held constant over intervals of ``1 / (2 bandwidth)`` s, each value
  Gaussian with standard deviation ``amplitude`` (N), seeded (``seed``). Below ``bandwidth``
  its two-sided spectral density is flat, ``W = amplitude^2 / (2 bandwidth)`` (N^2 s): the
  intensity :func:`flexdamp.plant.white_noise_rms` takes for the same RMS response.

A step and noise are an input the exact engine does not have (it propagates ``x' = A x +
B sat(-K x)`` exactly between switches): they run on the ODE methods (``radau``, ``rk2``),
which add ``e w(t)`` to the state derivative and integrate the disturbance's work
``int w d'q' dt`` (J) into the energy audit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..plant import Plant, disturbance_matrix, impulse_state

__all__ = ["DISTURBANCE_KINDS", "MAX_NOISE_SAMPLES", "Disturbance", "Forcing"]

#: The disturbance shapes.
DISTURBANCE_KINDS = ("impulse", "step", "noise")
#: The most held noise values a run may draw (``t_max * 2 * bandwidth``): 8 bytes each.
MAX_NOISE_SAMPLES = 50_000_000


@dataclass(frozen=True)
class Disturbance:
    """A force or moment at a beam node during a run.

    Parameters
    ----------
    kind : {"impulse", "step", "noise"}
    node : int or "tip"
        Beam node (0 .. n_elements) of the load.
    load : {"force", "moment"}
        A lateral force (N) or a moment (N m).
    amplitude : float
        ``impulse``: the impulse (N s; N m s for a moment); ``step``: the constant value (N;
        N m); ``noise``: the standard deviation of each held value (N; N m), > 0.
    bandwidth : float
        ``noise``: the band (Hz) of flat spectrum; values are held ``1 / (2 bandwidth)`` s.
    seed : int
        ``noise``: the seed of the values (the same seed, the same realisation).
    """

    kind: str
    node: int | str = "tip"
    load: str = "force"
    amplitude: float = 1.0
    bandwidth: float = 50.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.kind not in DISTURBANCE_KINDS:
            raise ValueError(f"disturbance: must be one of {', '.join(DISTURBANCE_KINDS)} (got {self.kind!r})")
        if self.load not in ("force", "moment"):
            raise ValueError(f"disturbance.load: must be force or moment (got {self.load!r})")
        a = self.amplitude
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not math.isfinite(a) or a == 0 or abs(a) > 1e12:
            raise ValueError(f"disturbance.amplitude: must be a finite nonzero number of magnitude <= 1e12 "
                             f"(N s, N or N RMS; got {a!r})")
        if self.kind == "noise" and a < 0:
            raise ValueError(f"disturbance.amplitude: a noise's standard deviation must be > 0 N (got {a!r})")
        b = self.bandwidth
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not (0 < b <= 1e6 and math.isfinite(b)):
            raise ValueError(f"disturbance.bandwidth: must be a number in (0, 1e6] Hz (got {b!r})")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"disturbance.seed: must be an integer >= 0 (got {self.seed!r})")

    @property
    def hold(self) -> float:
        """How long each noise value is held (s): ``1 / (2 bandwidth)``."""
        return 0.5 / self.bandwidth

    @property
    def intensity(self) -> float:
        """``noise``: the flat two-sided spectral density below ``bandwidth``, ``amplitude^2 hold``
        (N^2 s): ``E[w(t) w(s)] ~ W delta(t - s)`` for the slow modes."""
        return self.amplitude**2 * self.hold

    def load_vector(self, plant: Plant) -> NDArray[np.float64]:
        """``d`` over ``q`` (a unit load at ``node``); ``ValueError`` naming ``disturbance.node``."""
        try:
            return plant.disturbance_input(self.node, self.load)
        except ValueError as exc:
            raise ValueError("disturbance." + str(exc)) from None

    def jump(self, plant: Plant) -> NDArray[np.float64]:
        """The state change at ``t = 0``: ``e I`` for an impulse, zero otherwise."""
        if self.kind != "impulse":
            return np.zeros(plant.n_states)
        return impulse_state(plant, self.load_vector(plant), self.amplitude)

    def forcing(self, plant: Plant, t_max: float) -> Forcing | None:
        """The input ``e w(t)`` a step or a noise adds over ``[0, t_max]`` s (``None`` for an impulse)."""
        if self.kind == "impulse":
            return None
        d = self.load_vector(plant)
        e = disturbance_matrix(plant, d)[:, 0]
        if self.kind == "step":
            return Forcing(e, d, float(self.amplitude), None, math.inf)
        n = math.ceil(t_max / self.hold) + 1
        if n > MAX_NOISE_SAMPLES:
            raise ValueError(f"disturbance.bandwidth: t_max * 2 * bandwidth = {n:.3g} noise values, above the limit "
                             f"of {MAX_NOISE_SAMPLES:,}; use a narrower band or a shorter run")
        values = self.amplitude * np.random.default_rng(self.seed).standard_normal(n)
        return Forcing(e, d, 0.0, values, self.hold)


@dataclass(frozen=True, eq=False)
class Forcing:
    """The input ``e w(t)`` of a step or noise: ``e = [0; M^-1 d]`` and ``w(t)`` (N or N m),
    a constant ``value`` or the ``values`` held ``hold`` s each."""

    e: NDArray[np.float64]
    d: NDArray[np.float64]
    value: float
    values: NDArray[np.float64] | None
    hold: float

    def w(self, t: float) -> float:
        """The disturbance at time ``t`` (s)."""
        if self.values is None:
            return self.value
        return float(self.values[min(int(t / self.hold), self.values.size - 1)])

    def __call__(self, t: float) -> NDArray[np.float64]:
        return self.e * self.w(t)

    def power(self, t: float, x: NDArray[np.float64]) -> float:
        """The disturbance's power on the structure, ``w d'q'`` (W), at state ``x``."""
        n_q = self.d.size
        return self.w(t) * float(self.d @ x[n_q:2 * n_q])
