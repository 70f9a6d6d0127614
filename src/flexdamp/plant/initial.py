"""Initial conditions: beam modes (actuators locked) with prescribed strain energy."""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from .assembly import Plant

__all__ = ["modal_initial_state", "parse_modes", "modal_energies"]


def parse_modes(spec: str | int | Sequence[int], n_modes: int) -> list[int]:
    """``"mode1"``, ``"2"``, ``"all"``, ``"1,3"`` or a list, as 1-based mode numbers."""
    if isinstance(spec, (int, np.integer)):
        modes = [int(spec)]
    elif isinstance(spec, str):
        s = spec.strip().lower()
        if s == "all":
            modes = list(range(1, n_modes + 1))
        else:
            parts = [part.strip().removeprefix("mode") for part in s.split(",")]
            if not all(p.isdigit() for p in parts):
                raise ValueError(f"initial: expected 'all', 'modeN' or a comma-separated list of mode numbers such "
                                 f"as 1,3 (no empty entries), got {spec!r}")
            modes = [int(p) for p in parts]
    else:
        modes = [int(m) for m in spec]
    if not modes:
        raise ValueError("initial: no mode given")
    twice = sorted({m for m in modes if modes.count(m) > 1})
    if twice:
        raise ValueError(f"initial: mode {twice[0]} is given twice (each mode starts with its own energy once)")
    bad = [m for m in modes if not 1 <= m <= n_modes]
    if bad:
        raise ValueError(f"initial: mode {bad[0]} is outside [1, {n_modes}] (the model has {n_modes} beam modes)")
    return modes


def modal_initial_state(
    plant: Plant, modes: str | int | Sequence[int] = 1, energy: float | Sequence[float] | None = None,
    family: str | None = None,
) -> NDArray[np.float64]:
    """State ``x0 = [q0, 0]`` from locked-actuator modes, each holding ``energy`` J of strain energy.

    Modes are numbered among the flexible ones (rigid-body modes of a free
    structure hold no strain and are skipped).

    Parameters
    ----------
    plant : Plant
    modes : mode spec
        1-based mode numbers of the structure with actuator coordinates held fixed.
    energy : float or sequence, optional
        Strain energy per mode (J), > 0. Default 100 J for one mode, 20 J each for several.
    family : str, optional
        Number the modes within one motion of a 3-D beam (``"bending_y"``, ``"bending_z"``,
        ``"torsion"``, ``"axial"``; :meth:`Plant.locked_families`); default all modes, by frequency.

    Notes
    -----
    Each shape is signed so the tip deflection is positive; the modes are
    ``K``-orthogonal, so the strain energies add.
    """
    locked = plant.locked_modes()
    flexible = locked.omega > 1e-6 * max(locked.omega.max(), 1e-300)  # rigid-body modes hold no strain
    if family is not None:
        fams = np.array(plant.locked_families())
        if family not in fams:
            raise ValueError(f"initial.family: must be one of {', '.join(sorted(set(fams)))}, got {family!r}")
        flexible &= fams == family
    locked = type(locked)(locked.omega[flexible], locked.shapes[:, flexible])
    nums = parse_modes(modes, locked.shapes.shape[1])
    if energy is None:
        energy = 100.0 if len(nums) == 1 else 20.0
    try:
        energies = np.broadcast_to(np.asarray(energy, dtype=float), (len(nums),))
    except (TypeError, ValueError):
        raise ValueError(f"initial.energy: expected one number (J) or one per mode ({len(nums)}: modes "
                         f"{', '.join(map(str, nums))}), got {energy!r}") from None
    if np.any(~np.isfinite(energies)) or np.any(energies <= 0):
        raise ValueError(f"initial.energy: must be > 0 J, got {energy!r}")
    q0 = np.zeros(plant.n_q)
    for m, e in zip(nums, energies):
        phi = locked.shapes[:, m - 1]
        tip = plant.tip_row @ phi
        sign = -1.0 if tip < 0 else 1.0
        strain = 0.5 * phi @ plant.K @ phi
        q0 += sign * np.sqrt(e / strain) * phi
    return np.concatenate([q0, np.zeros(plant.n_q)])


def modal_energies(plant: Plant, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The locked modes' natural frequencies (Hz) and the mechanical energy (J) of state ``x`` in each.

    ``eta = phi' M q`` and ``eta' = phi' M q'`` with the mass-normalised locked shapes ``phi``:
    ``1/2 (omega^2 eta^2 + eta'^2)`` per mode. Exact (and summing to the energy) for a state made of
    locked modes, such as :func:`modal_initial_state`'s; a projection for any other.
    """
    modes = plant.locked_modes()
    n = plant.n_q
    x = np.asarray(x, dtype=float)
    eta, deta = modes.shapes.T @ (plant.M @ x[:n]), modes.shapes.T @ (plant.M @ x[n:])
    return modes.frequencies_hz, 0.5 * (modes.omega**2 * eta**2 + deta**2)
