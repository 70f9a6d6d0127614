"""Hand a plant to other tools: python-control, MATLAB/Octave (``.mat``), NumPy (``.npz``), JSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .assembly import Plant

__all__ = ["to_statespace", "plant_arrays", "export_plant", "read_export", "EXPORT_FORMATS"]

EXPORT_FORMATS = ("mat", "npz", "json")


def to_statespace(plant: Plant, K: NDArray | None = None):
    """A python-control ``StateSpace`` with named states and inputs (outputs = states).

    With a gain ``K`` the closed loop ``A - B K`` is returned, its inputs being
    voltages added to the feedback.
    """
    try:
        import control
    except ImportError as exc:  # pragma: no cover - optional dependency
        raise ImportError("to_statespace needs python-control: pip install 'flexdamp[control]'") from exc
    A = plant.A if K is None else plant.A - plant.B @ K
    n = plant.n_states
    names = [s.replace("(", "_").replace(")", "").replace("/", "_").replace(".", "_") for s in plant.state_names]
    inputs = [d.replace(".", "_") for d in plant.drive_names]
    return control.ss(A, plant.B, np.eye(n), np.zeros((n, plant.n_motors)), states=names, inputs=inputs, outputs=names)


def plant_arrays(plant: Plant, K: NDArray | None = None) -> dict[str, object]:
    """``M, C, K, F, A, B`` (and ``gain`` if given), plus coordinate, state and motor names."""
    out: dict[str, object] = dict(
        M=plant.M, C=plant.C, K=plant.K, F=plant.F, A=plant.A, B=plant.B,
        coordinates=list(plant.coordinates), states=list(plant.state_names), motors=list(plant.drive_names),
    )
    if K is not None:
        out["gain"] = np.asarray(K)
    return out


def export_plant(plant: Plant, path: str | Path, fmt: str | None = None, K: NDArray | None = None) -> Path:
    """Write the plant's matrices and names to ``path`` as ``mat``, ``npz`` or ``json``."""
    path = Path(path)
    fmt = (fmt or path.suffix.lstrip(".")).lower()
    if fmt not in EXPORT_FORMATS:
        raise ValueError(f"format: must be one of {', '.join(EXPORT_FORMATS)}, got {fmt!r}")
    data = plant_arrays(plant, K)
    path.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "mat":
        import scipy.io

        scipy.io.savemat(path, {k: (np.array(v, dtype=object) if isinstance(v, list) else v) for k, v in data.items()})
    elif fmt == "npz":
        np.savez(path, **{k: (np.array(v) if isinstance(v, list) else v) for k, v in data.items()})
    else:
        path.write_text(json.dumps({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in data.items()}, indent=1))
    return path


def read_export(path: str | Path) -> dict[str, object]:
    """Read back what :func:`export_plant` wrote (arrays as ``ndarray``, names as lists of str)."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    names = ("coordinates", "states", "motors")
    if fmt == "mat":
        import scipy.io

        raw = scipy.io.loadmat(path)
        def text(cell) -> list[str]:  # a MATLAB cell array of strings
            return [str(np.ravel(s)[0]) if np.size(s) else "" for s in np.ravel(cell)]

        return {k: (text(v) if k in names else np.asarray(v, float)) for k, v in raw.items() if not k.startswith("__")}
    if fmt == "npz":
        with np.load(path) as raw:
            return {k: ([str(s) for s in raw[k]] if k in names else raw[k]) for k in raw.files}
    if fmt == "json":
        raw = json.loads(path.read_text())
        return {k: (v if k in names else np.asarray(v, float)) for k, v in raw.items()}
    raise ValueError(f"format: must be one of {', '.join(EXPORT_FORMATS)}, got {fmt!r}")
