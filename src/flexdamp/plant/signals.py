"""Named physical signals of a plant as linear maps of the state and the motor voltages.

Every signal is ``y = C x + D V`` with ``x = [q, qdot]`` and ``V`` the applied motor
voltages. Names (see :func:`available_signals`):

* ``beam.y{k}``, ``beam.beta{k}``: absolute displacement (m) and slope (rad) of beam node
  ``k`` (``0 .. n_elements``), ``tip``: the tip's displacement (m);
* every generalized coordinate (e.g. ``proof_mass[1].x``, a stroke) and its rate
  ``d(...)/dt``; a coordinate named like a beam node gives the node's absolute motion;
* the actuators' declared outputs (``plant.outputs``, e.g. a truss's
  ``planar_truss[1].link1.length_change``, m);
* per motor drive ``{drive}.V`` (V), ``{drive}.i`` (armature current, A) and
  ``{drive}.omega`` (shaft speed, rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from .assembly import Plant

__all__ = ["Signals", "available_signals", "signal_rows", "coordinate_unit", "state_units", "signal_label"]


def coordinate_unit(name: str) -> str:
    """Unit of a generalized coordinate from its name: ``rad`` for slopes and angles, ``m``
    for displacements and strokes, ``""`` for modal coordinates of a reduced plant."""
    local = name.rsplit(".", 1)[-1]
    if local.startswith("beta") or local in ("theta", "phi"):
        return "rad"
    if local.startswith("y") or local in ("x", "Z_x", "Z_y", "axial") or local.endswith("length_change"):
        return "m"
    return ""


def state_units(plant: Plant) -> tuple[str, ...]:
    """Units of ``plant.state_names`` (coordinates, then their rates per second)."""
    u = [coordinate_unit(c) for c in plant.coordinates]
    return tuple(u) + tuple(f"{x}/s" if x else "1/s" for x in u)


def signal_label(name: str) -> str:
    """``name`` as a python-control signal label: ``.`` (python-control's subsystem
    separator) becomes ``_``, brackets and ``d(...)/dt`` are spelled out."""
    if name.startswith("d(") and name.endswith(")/dt"):
        name = name[2:-4] + "_dot"
    return name.replace("[", "").replace("]", "").replace(".", "_").replace("(", "_").replace(")", "").replace("/", "_")


@dataclass(frozen=True)
class Signals:
    """Rows ``y = C x + D V`` of the named signals, with units and descriptions."""

    names: tuple[str, ...]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    units: tuple[str, ...]
    long_names: tuple[str, ...]

    @property
    def labels(self) -> tuple[str, ...]:
        """python-control labels of the names (see :func:`signal_label`)."""
        return tuple(signal_label(n) for n in self.names)


def _catalogue(plant: Plant) -> dict[str, tuple[NDArray, NDArray, str, str]]:
    n, m, nq = plant.n_states, plant.n_motors, plant.n_q
    zero_x, zero_v = np.zeros(n), np.zeros(m)
    out: dict[str, tuple[NDArray, NDArray, str, str]] = {}

    def pos(row: NDArray) -> NDArray:
        return np.concatenate([row, np.zeros(nq)])

    for i, c in enumerate(plant.coordinates):
        e = np.zeros(n)
        e[i] = 1.0
        u = coordinate_unit(c)
        out[c] = (e, zero_v, u, f"coordinate {c}")
        e = np.zeros(n)
        e[nq + i] = 1.0
        out[f"d({c})/dt"] = (e, zero_v, f"{u}/s" if u else "1/s", f"rate of coordinate {c}")
    for k in range(plant.beam.n_nodes):  # absolute nodal motion (overrides relative coordinates)
        out[f"beam.y{k}"] = (pos(plant.nodal_map[2 * k]), zero_v, "m", f"displacement of beam node {k}")
        out[f"beam.beta{k}"] = (pos(plant.nodal_map[2 * k + 1]), zero_v, "rad", f"slope of beam node {k}")
    out["tip"] = (pos(plant.tip_row), zero_v, "m", "tip displacement")
    for name, row in plant.outputs.items():
        out[name] = (pos(row), zero_v, coordinate_unit(name), name.replace(".", " ").replace("_", " "))
    G = plant.current_matrix
    for k, d in enumerate(plant.drive_names):
        e = np.zeros(m)
        e[k] = 1.0
        out[f"{d}.V"] = (zero_x, e, "V", f"voltage of motor {d}")
        out[f"{d}.i"] = (G[k, :n], G[k, n:], "A", f"armature current of motor {d}")
        out[f"{d}.omega"] = (plant.motor_speed_matrix[k], zero_v, "rad/s", f"shaft speed of motor {d}")
    return out


@lru_cache(maxsize=8)
def _cached(plant: Plant) -> dict[str, tuple[NDArray, NDArray, str, str]]:
    return _catalogue(plant)


def available_signals(plant: Plant) -> tuple[str, ...]:
    """Every signal name the plant offers (see the module docstring)."""
    return tuple(_cached(plant))


def signal_rows(plant: Plant, names: str | list[str] | tuple[str, ...] | None = None) -> Signals:
    """The signals ``names`` (default: every state) as ``y = C x + D V``.

    ``"states"`` selects all states; ``"physical"`` the tip, every node's displacement and
    every motor's voltage, current and speed. An unknown name raises ``KeyError`` naming it
    and listing the available ones.
    """
    cat = _cached(plant)
    if names is None or names == "states":
        n = plant.n_states
        units = state_units(plant)
        return Signals(plant.state_names, np.eye(n), np.zeros((n, plant.n_motors)), units,
                       tuple(f"state {s}" for s in plant.state_names))
    if names == "physical":
        names = ["tip"] + [f"beam.y{k}" for k in range(1, plant.beam.n_nodes)] + list(plant.outputs) + [
            f"{d}.{s}" for d in plant.drive_names for s in ("V", "i", "omega")]
    elif isinstance(names, str):
        names = [names]
    bad = [s for s in names if s not in cat]
    if bad:
        raise KeyError(f"outputs: no signal {bad[0]!r}; available: {', '.join(cat)}")
    rows = [cat[s] for s in names]
    n, m = plant.n_states, plant.n_motors
    C = np.array([r[0] for r in rows]).reshape(len(rows), n)
    D = np.array([r[1] for r in rows]).reshape(len(rows), m)
    return Signals(tuple(names), C, D, tuple(r[2] for r in rows), tuple(r[3] for r in rows))
