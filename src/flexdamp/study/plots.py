"""PNG plots: mode shapes, energy and tip deflection versus time, actuator coordinates.

Matplotlib runs on the ``Agg`` backend (files only, no display needed).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..outputs import atomic_path  # noqa: E402
from ..plant import Plant  # noqa: E402
from ..simulate import SimulationResult  # noqa: E402
from ..structure import Modes  # noqa: E402

__all__ = ["plot_mode_shapes", "plot_energy", "plot_tip", "plot_voltage", "plot_actuator_coordinates",
           "coordinate_unit"]

_RIGID_HZ = 1e-6  # modes below this are rigid-body motions of free actuator coordinates


def _shapes_along(plant: Plant, modes: Modes, n: int, x: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """First ``n`` flexible modes as (frequency Hz, deflection along x scaled to max |y| = 1)."""
    out = []
    for i, f in enumerate(modes.frequencies_hz):
        if f < _RIGID_HZ:
            continue
        y = plant.deflection(modes.shapes[:, i], x)
        peak = np.max(np.abs(y))
        # an actuator-dominated mode barely moves the beam: show it flat rather than amplify noise
        y = y / peak if peak > 1e-9 * max(1.0, np.max(np.abs(modes.shapes[:, i]))) else 0 * y
        k = np.argmax(np.abs(y))
        out.append((float(f), y * (np.sign(y[k]) or 1.0)))
        if len(out) == n:
            break
    return out


def plot_mode_shapes(path: str | Path, bare: Plant, plant: Plant | None = None, n_modes: int = 4,
                     title: str = "") -> Path:
    """Mode shapes of the bare beam, and (if ``plant``) with actuators locked and free.

    One panel per mode; deflection normalised to a peak of 1, against the axial
    position (m). Rigid-body (0 Hz) modes of free actuator coordinates are skipped.
    """
    x = np.linspace(0.0, bare.beam.length, 201)
    sets = [("bare beam", bare, bare.locked_modes(), "k--")]
    if plant is not None:
        sets += [("actuators locked", plant, plant.locked_modes(), "C0-"),
                 ("actuators free", plant, plant.modes(), "C3:")]
    shapes = [(label, style, _shapes_along(p, m, n_modes, x)) for label, p, m, style in sets]
    n = max(len(s) for _, _, s in shapes)
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.9 * n + 0.8), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        for label, style, s in shapes:
            if i < len(s):
                f, y = s[i]
                ax.plot(x, y, style, label=f"{label}: {f:.3f} Hz")
        ax.set_ylabel(f"mode {i + 1}\n(normalised)")
        ax.axhline(0, color="0.8", lw=0.5)
        ax.legend(fontsize=7, loc="upper left")
    axes[-1, 0].set_xlabel("position along the beam x (m)")
    fig.suptitle(title or "Mode shapes (lateral deflection)")
    fig.tight_layout()
    return _save(fig, path)


def plot_energy(path: str | Path, result: SimulationResult, title: str = "") -> Path:
    """Total mechanical energy (J) versus time (s), linear and logarithmic."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for ax in (ax1, ax2):
        ax.plot(result.t, result.energy, "C0-", label="system energy E")
        ax.set_ylabel("energy (J)")
        ax.grid(alpha=0.3)
    ax2.set_yscale("log")
    ax2.axhline(0.01 * result.E0, color="C3", ls=":", label="1 % of E(0)")
    ax2.set_xlabel("time t (s)")
    ax1.legend()
    ax2.legend()
    fig.suptitle(title or "System energy")
    fig.tight_layout()
    return _save(fig, path)


def plot_tip(path: str | Path, plant: Plant, result: SimulationResult, title: str = "") -> Path:
    """Absolute tip deflection (m) versus time (s)."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(result.t, result.x[:, : plant.n_q] @ plant.tip_row, "C0-", label="tip deflection")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("tip deflection (m)")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title or "Beam tip deflection")
    fig.tight_layout()
    return _save(fig, path)


def plot_voltage(path: str | Path, plant: Plant, result: SimulationResult, title: str = "") -> Path:
    """Applied motor voltages (V) versus time (s)."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for k, name in enumerate(plant.drive_names):
        ax.plot(result.t, result.V[:, k], lw=0.8, label=name)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("voltage (V)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title or "Applied motor voltages")
    fig.tight_layout()
    return _save(fig, path)


def coordinate_unit(local_name: str) -> str:
    """Unit of an actuator coordinate. Actuators do not declare units; angles are named theta/phi."""
    return "rad" if local_name.startswith(("theta", "phi")) else "m"


def plot_actuator_coordinates(path: str | Path, plant: Plant, result: SimulationResult, title: str = "") -> Path:
    """Each actuator coordinate versus time (s): one panel per local name (e.g. ``Z_x, Z_y, theta``)."""
    names = [c for c in plant.coordinates if not c.startswith("beam.")]
    locals_ = list(dict.fromkeys(c.split(".", 1)[1] for c in names))
    fig, axes = plt.subplots(len(locals_), 1, figsize=(7, 2.2 * len(locals_) + 0.8), sharex=True, squeeze=False)
    for ax, local in zip(axes[:, 0], locals_):
        for c in names:
            if c.split(".", 1)[1] == local:
                ax.plot(result.t, result.x[:, plant.index(c)], lw=0.9, label=c)
        ax.set_ylabel(f"{local} ({coordinate_unit(local)})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("time t (s)")
    fig.suptitle(title or "Actuator coordinates")
    fig.tight_layout()
    return _save(fig, path)


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)
    return path
