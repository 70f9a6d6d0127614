"""The controllers by name: the one list a scenario, a sweep, a search and the CLI accept.

Each controller is a choice of LQR weights for a plant (the Riccati solver is the caller's:
:func:`flexdamp.control.lqr`, or :func:`flexdamp.control.design_fast` in a search), optionally
followed by a *law* that turns the plant (and that LQR design) into a
:class:`~flexdamp.control.Compensator` reading sensors: ``lqg`` (the study's LQR on a Kalman
estimate), ``dvf``, ``iff``, ``ppf`` (collocated laws, gain tuned on the root locus, no LQR). A new
controller is one more entry in :data:`CONTROLLERS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..plant import Plant
from .collocated import tuned
from .compensator import Compensator, lqg
from .energy_lqr import energy_weights
from .lqr import LQRDesign, lqr
from ..plant.sensors import location_sensors

__all__ = ["ControlSettings", "Controller", "CONTROLLERS", "controller_names", "check_controller", "get_controller",
           "check_full_state"]

Weights = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]


@dataclass(frozen=True)
class ControlSettings:
    """The weights a controller may read (a scenario's ``[control]`` section).

    Attributes
    ----------
    Q, R : float
        The study's state and voltage weights (times identity).
    energy_weight : float
        ``energy_lqr``: the copper loss's share, in ``(0, 1)``.
    stroke_weight : float
        ``energy_lqr``: weight on the actuator coordinates (J/m^2), >= 0.
    process_noise : float
        ``lqg``: intensity of each beam mode's modal force (N^2 s/kg), > 0.
    voltage_noise : float
        ``lqg``: intensity of a disturbance on each motor voltage (V^2 s), >= 0.
    noise_scale : float
        ``lqg``: every sensor's noise intensity is its kind's default times this, > 0.
    target_mode : int
        ``dvf``, ``iff``, ``ppf``: the beam mode whose damping the gain maximises (1 = first).
    """

    Q: float = 1e4
    R: float = 1.0
    energy_weight: float = 0.5
    stroke_weight: float = 1.0
    process_noise: float = 1.0
    voltage_noise: float = 1e-2
    noise_scale: float = 1.0
    target_mode: int = 1


@dataclass(frozen=True)
class Controller:
    """A named controller: its LQR weights for a plant.

    Attributes
    ----------
    name : str
    summary : str
        One line for help texts.
    weights : callable
        ``weights(plant, settings) -> (Q, R, N)`` (``N`` may be ``None``).
    minimises_J : bool
        Whether the design minimises the study's ``J`` itself (then ``1/2 x0' S x0`` is ``J``
        of the unsaturated loop).
    law : callable, optional
        ``law(plant, settings, design) -> Compensator``: an output-feedback law (``design`` the LQR
        of ``weights``, or ``None`` when ``weights`` is ``None``).
    """

    name: str
    summary: str
    weights: Callable[[Plant, ControlSettings], Weights] | None
    minimises_J: bool = False
    law: Callable[[Plant, ControlSettings, LQRDesign | None], Compensator] | None = None

    @property
    def full_state(self) -> bool:
        """Whether the design is a full-state gain (an :class:`LQRDesign`), not a compensator."""
        return self.law is None

    def design(self, plant: Plant, settings: ControlSettings = ControlSettings(), *,
               solver: Callable[..., LQRDesign] = lqr) -> LQRDesign | Compensator:
        """The gain for ``plant``: ``solver(A, B, Q, R, N)`` with this controller's weights; a
        :class:`Compensator` for a controller with a ``law``."""
        regulator = None
        if self.weights is not None:
            Q, R, N = self.weights(plant, settings)
            regulator = solver(plant.A, plant.B, Q, R, N)
        return regulator if self.law is None else self.law(plant, settings, regulator)


def _study_weights(plant: Plant, s: ControlSettings) -> Weights:
    return plant.state_weight(s.Q), s.R * np.eye(plant.n_motors), None


def _energy_weights(plant: Plant, s: ControlSettings) -> Weights:
    return energy_weights(plant, s.energy_weight, s.stroke_weight)


def _lqg(plant: Plant, s: ControlSettings, regulator: LQRDesign | None) -> Compensator:
    return lqg(plant, regulator, location_sensors(plant, s.noise_scale), s.process_noise,
               voltage_noise=s.voltage_noise)


def _collocated(name: str):
    return lambda plant, s, _: tuned(plant, name, s.target_mode)


CONTROLLERS: dict[str, Controller] = {
    "lqr": Controller("lqr", "the study's diagonal LQR (Q I, R I)", _study_weights, minimises_J=True),
    "energy_lqr": Controller("energy_lqr", "mechanical energy plus copper loss (Sec. 7.2)", _energy_weights),
    "lqg": Controller("lqg", "the study's LQR on a Kalman estimate (displacement and stroke at each actuator)",
                      _study_weights, law=_lqg),
    "dvf": Controller("dvf", "direct velocity feedback of each motor's shaft speed (root-locus gain)", None,
                      law=_collocated("dvf")),
    "iff": Controller("iff", "integral force (current) feedback of each motor (root-locus gain)", None,
                      law=_collocated("iff")),
    "ppf": Controller("ppf", "positive position feedback tuned to a beam mode (root-locus gain)", None,
                      law=_collocated("ppf")),
}


def controller_names() -> tuple[str, ...]:
    """The registered controller names, in registry order."""
    return tuple(CONTROLLERS)


def check_controller(name: object, field: str = "controller") -> str:
    """``name`` if it is a registered controller, else ``ValueError`` on one line.

    The message is ``controller: must be one of lqr, energy_lqr (got 'x')`` with ``field``
    first (``field=""``: the message alone, for pydantic, which adds the field's path).
    """
    if name not in CONTROLLERS:
        msg = f"must be one of {', '.join(CONTROLLERS)} (got {name!r})"
        raise ValueError(f"{field}: {msg}" if field else msg)
    return name  # type: ignore[return-value]


def get_controller(name: object, field: str = "controller") -> Controller:
    """The registered :class:`Controller` ``name`` (``ValueError`` as :func:`check_controller`)."""
    return CONTROLLERS[check_controller(name, field)]


def check_full_state(name: object, field: str = "controller") -> str:
    """``name`` if it is a registered full-state controller (an LQR design), else ``ValueError`` on one line
    (for the searches, which rank gains by the Lyapunov indices of ``A - B K``)."""
    full = [k for k, c in CONTROLLERS.items() if c.full_state]
    if name not in full:  # one message for an unknown name and a compensator alike
        raise ValueError(f"{field}: must be one of {', '.join(full)}, the full-state controllers (got {name!r})")
    return name  # type: ignore[return-value]
