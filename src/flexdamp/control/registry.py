"""The controllers by name: the one list a scenario, a sweep, a search and the CLI accept.

Each controller is a choice of LQR weights for a plant; the Riccati solver is the caller's
(:func:`flexdamp.control.lqr`, or :func:`flexdamp.control.design_fast` in a search). A new
controller is one more entry in :data:`CONTROLLERS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..plant import Plant
from .energy_lqr import energy_weights
from .lqr import LQRDesign, lqr

__all__ = ["ControlSettings", "Controller", "CONTROLLERS", "controller_names", "check_controller", "get_controller"]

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
    """

    Q: float = 1e4
    R: float = 1.0
    energy_weight: float = 0.5
    stroke_weight: float = 1.0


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
    """

    name: str
    summary: str
    weights: Callable[[Plant, ControlSettings], Weights]
    minimises_J: bool = False

    def design(self, plant: Plant, settings: ControlSettings = ControlSettings(), *,
               solver: Callable[..., LQRDesign] = lqr) -> LQRDesign:
        """The gain for ``plant``: ``solver(A, B, Q, R, N)`` with this controller's weights."""
        Q, R, N = self.weights(plant, settings)
        return solver(plant.A, plant.B, Q, R, N)


def _study_weights(plant: Plant, s: ControlSettings) -> Weights:
    return s.Q * np.eye(plant.n_states), s.R * np.eye(plant.n_motors), None


def _energy_weights(plant: Plant, s: ControlSettings) -> Weights:
    return energy_weights(plant, s.energy_weight, s.stroke_weight)


CONTROLLERS: dict[str, Controller] = {
    "lqr": Controller("lqr", "the study's diagonal LQR (Q I, R I)", _study_weights, minimises_J=True),
    "energy_lqr": Controller("energy_lqr", "mechanical energy plus copper loss (Sec. 7.2)", _energy_weights),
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
