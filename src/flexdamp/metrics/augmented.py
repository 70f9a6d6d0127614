"""The indices of a plant under a dynamic compensator: the loop's state is ``z = [x; x_c]`` (plant
and compensator states) and every index is still a form of the plant's ``[x; V]`` only, so its form
over ``[z; V]`` is the plant's padded with zeros for ``x_c`` (``J``, ``J_P``, ``J_D`` are the plant's).

The loop is given as matrices ``z' = A_z z + B_z V``, ``V = -K_z z`` (no saturation here), so these
indices do not depend on how the compensator was designed (:mod:`flexdamp.control.compensator`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..plant import Plant
from .forms import quadratic_forms
from .gramians import loop_gramians

__all__ = ["pad_forms", "augmented_forms", "augmented_gramians", "augmented_indices"]


def pad_forms(forms: dict[str, NDArray], n: int, n_c: int) -> dict[str, NDArray[np.float64]]:
    """Each form over ``[x; V]`` (``x`` of ``n`` states) as a form over ``[x; x_c; V]``: zero rows and
    columns for the ``n_c`` compensator states inserted after ``x``."""
    out = {}
    for k, W in forms.items():
        Wz = np.insert(np.insert(np.asarray(W, float), [n] * n_c, 0.0, axis=0), [n] * n_c, 0.0, axis=1)
        out[k] = Wz
    return out


def augmented_forms(plant: Plant, n_c: int, Q: NDArray, R: NDArray) -> dict[str, NDArray[np.float64]]:
    """:func:`~.forms.quadratic_forms` of ``plant`` (weights ``Q`` over ``x``, ``R``) over ``[x; x_c; V]``."""
    return pad_forms(quadratic_forms(plant, Q, R), plant.n_states, n_c)


def augmented_gramians(plant: Plant, A_z: NDArray, B_z: NDArray, K_z: NDArray, Q: NDArray, R: NDArray,
                       names=None) -> dict[str, NDArray[np.float64]]:
    """``X`` per index with ``int_0^inf w'Ww dt = z0' X z0`` along ``z' = (A_z - B_z K_z) z``."""
    n_c = A_z.shape[0] - plant.n_states
    forms = {k: W for k, W in augmented_forms(plant, n_c, Q, R).items() if names is None or k in names}
    return loop_gramians(A_z - B_z @ K_z, K_z, forms)


def augmented_indices(plant: Plant, A_z: NDArray, B_z: NDArray, K_z: NDArray, z0: NDArray, Q: NDArray,
                      R: NDArray) -> dict[str, float]:
    """``J, J_P`` (net), ``J_D, J_R``, ``P{k}`` (and ``J_S`` on a damped plant) of the unsaturated loop
    from ``z0 = [x0; x_c0]``, integrated to infinity (:func:`~.lyapunov.lyapunov_indices` for a
    compensator)."""
    z0 = np.asarray(z0, dtype=float)
    vals = {k: float(z0 @ X @ z0) for k, X in augmented_gramians(plant, A_z, B_z, K_z, Q, R).items()}
    bad = [k for k, v in vals.items() if not np.isfinite(v)]
    if bad:
        raise ArithmeticError(f"index {bad[0]} is not finite")
    return vals
