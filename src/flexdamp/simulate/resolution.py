"""Whether an output interval resolves the motion it records: the modes that carry energy.

The indices never depend on the output grid (they are accumulated exactly along the run); a
drawn curve does. A mode sampled fewer than :data:`SAMPLES_PER_PERIOD` times a period aliases:
its curve shows a slower, wrong oscillation. ``simulate``'s note and the study's figure
sampling (:data:`flexdamp.study.results.SERIES_DT`) are judged by :func:`aliased_modes`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..plant import Plant, modal_energies

__all__ = ["SAMPLES_PER_PERIOD", "ENERGY_SHARE", "aliased_modes"]

#: Output samples a period needs for a curve drawn through them to follow that mode (fewer: it aliases).
SAMPLES_PER_PERIOD = 4
#: Share of the initial energy above which a mode counts as carrying energy.
ENERGY_SHARE = 0.01


def aliased_modes(plant: Plant, x0: NDArray[np.float64], dt: float) -> tuple[list[int], list[float], float | None]:
    """The locked modes aliased by an output interval.

    Parameters
    ----------
    plant : Plant
    x0 : ndarray
        The run's initial state; a mode carries energy when it holds at least
        :data:`ENERGY_SHARE` of ``x0``'s mechanical energy (:func:`flexdamp.plant.modal_energies`).
    dt : float
        Output interval (s).

    Returns
    -------
    modes : list of int
        Numbers (1 = lowest) of the modes carrying energy that ``dt`` samples fewer than
        :data:`SAMPLES_PER_PERIOD` times a period.
    frequencies : list of float
        Their natural frequencies (Hz).
    suggested : float or None
        A round interval (1, 2 or 5 times a power of ten, s) giving every mode that carries
        energy at least twice :data:`SAMPLES_PER_PERIOD` samples a period; ``None`` when none alias.
        A state without energy (a start from rest) has nothing to alias.
    """
    f, e = modal_energies(plant, x0)
    if not e.sum() > 0:
        return [], [], None
    carry = e >= ENERGY_SHARE * e.sum()
    bad = np.nonzero(carry & (f * dt * SAMPLES_PER_PERIOD > 1.0))[0]
    if not bad.size:
        return [], [], None
    need = 1.0 / (2 * SAMPLES_PER_PERIOD * float(f[carry].max()))  # twice as fine as the limit
    step = 10.0 ** math.floor(math.log10(need))
    suggest = max(m * step for m in (1, 2, 5) if m * step <= need)
    return [int(k) + 1 for k in bad], [float(f[k]) for k in bad], suggest
