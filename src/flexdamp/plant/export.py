"""Hand a plant to other tools: MATLAB/Octave (``.mat`` data or a plain ``.m`` script that
rebuilds and simulates the saturated loop), NumPy (``.npz``), JSON; python-control in
:mod:`flexdamp.plant.pycontrol`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from .assembly import Plant
from .pycontrol import to_nonlinear_iosystem, to_statespace
from .signals import signal_rows, state_units

__all__ = ["to_statespace", "to_nonlinear_iosystem", "plant_arrays", "export_plant", "read_export",
           "EXPORT_FORMATS", "NAME_FIELDS"]

EXPORT_FORMATS = ("mat", "npz", "json", "m")
NAME_FIELDS = ("coordinates", "states", "state_units", "motors", "outputs", "output_units", "initials")


def plant_arrays(
    plant: Plant, K: NDArray | None = None, *, Q: NDArray | None = None, R: NDArray | None = None,
    V_max: NDArray | float | None = None, initial_states: Mapping[str, NDArray] | None = None,
) -> dict[str, object]:
    """Everything needed to rebuild a run of the saturated loop ``x' = A x + B sat(-K x)``.

    ``M, C, K, F, A, B``; ``gain`` (``K``), the weights ``Q, R`` of the index ``J`` and
    ``V_max`` (V per motor, ``inf`` for none: ``null`` in JSON) if given; the motor constants ``K_T``
    (N m/A), ``K_B`` (V s/rad), ``R_a`` (Ohm); ``S_x`` (shaft speeds, rad/s, ``omega = S_x x``),
    ``W_E`` (energy, J, ``E = x' W_E x``); the physical outputs ``y = C_y x + D_y V`` with
    ``outputs``/``output_units``; ``x0`` (one column per named initial state, ``initials``);
    the coordinate, state (with ``state_units``) and motor names.
    """
    out: dict[str, object] = dict(
        M=plant.M, C=plant.C, K=plant.K, F=plant.F, A=plant.A, B=plant.B,
        K_T=np.array([m.K_T for m in plant.motors]), K_B=plant.K_B, R_a=plant.R_a,
        S_x=plant.motor_speed_matrix, W_E=plant.energy_matrix,
        coordinates=list(plant.coordinates), states=list(plant.state_names),
        state_units=list(state_units(plant)), motors=list(plant.drive_names),
    )
    sig = signal_rows(plant, "physical")
    out.update(C_y=sig.C, D_y=sig.D, outputs=list(sig.names), output_units=list(sig.units))
    if K is not None:
        out["gain"] = np.asarray(K, dtype=float)
    if Q is not None:
        out["Q"] = np.asarray(Q, dtype=float)
    if R is not None:
        out["R"] = np.asarray(R, dtype=float)
    if V_max is not None or K is not None:
        vm = plant.V_max if V_max is None else V_max
        out["V_max"] = np.broadcast_to(np.asarray(vm, dtype=float), (plant.n_motors,)).copy()
    if initial_states:
        out["initials"] = list(initial_states)
        out["x0"] = np.column_stack([np.asarray(v, dtype=float) for v in initial_states.values()])
    return out


def export_plant(plant: Plant, path: str | Path, fmt: str | None = None, K: NDArray | None = None, *,
                 design: Any = None, Q: NDArray | None = None, R: NDArray | None = None,
                 V_max: NDArray | float | None = None, initial_states: Mapping[str, NDArray] | None = None,
                 initial: str | None = None, t_final: float | None = None,
                 reference: Mapping[str, float] | None = None) -> Path:
    """Write :func:`plant_arrays` to ``path`` as ``mat``, ``npz``, ``json`` or an Octave/MATLAB
    script ``m`` (:func:`~flexdamp.plant.octave.octave_script`).

    ``design`` (an :class:`~flexdamp.control.LQRDesign`) supplies ``K``, ``Q`` and ``R``
    where they are not given. The ``m`` script needs the gain, the weights and an initial
    state; it simulates ``initial`` (default the first of ``initial_states``) to ``t_final``
    and prints ``reference`` (flexdamp's indices of that run) beside its own.

    The ``json`` file is strict JSON (RFC 8259 has no infinity): an infinite number, such as
    ``V_max = inf`` (no limit), is written as ``null``, which :func:`read_export` reads back as
    ``inf``; a NaN or ``-inf`` has no such meaning and is a ``ValueError``.
    """
    path = Path(path)
    fmt = (fmt or path.suffix.lstrip(".")).lower()
    if fmt not in EXPORT_FORMATS:
        raise ValueError(f"format: must be one of {', '.join(EXPORT_FORMATS)}, got {fmt!r}")
    if design is not None:
        K = design.K if K is None else K
        Q = design.Q if Q is None else Q
        R = design.R if R is None else R
    data = plant_arrays(plant, K, Q=Q, R=R, V_max=V_max, initial_states=initial_states)
    if design is not None and getattr(design, "S", None) is not None:
        data["S"] = np.asarray(design.S, dtype=float)  # Riccati matrix: proves when saturation has ended
    path.parent.mkdir(parents=True, exist_ok=True)
    if fmt == "m":
        from .octave import octave_script

        path.write_text(octave_script(data, initial=initial, t_final=t_final, reference=reference))
    elif fmt == "mat":
        import scipy.io

        scipy.io.savemat(path, {k: (np.array(v, dtype=object) if isinstance(v, list) else v) for k, v in data.items()})
    elif fmt == "npz":
        np.savez(path, **{k: (np.array(v) if isinstance(v, list) else v) for k, v in data.items()})
    else:
        path.write_text(json.dumps({k: _json_inf(v.tolist() if isinstance(v, np.ndarray) else v) for k, v in data.items()},
                                   indent=1, allow_nan=False))
    return path


def _json_inf(v, back: bool = False):
    """``v`` (nested lists) with ``inf`` as ``null`` (``back``: ``null`` as ``inf``), JSON's
    spelling of "no limit" (strict parsers reject the bare ``Infinity`` Python writes)."""
    if isinstance(v, list):
        return [_json_inf(u, back) for u in v]
    if back:
        return np.inf if v is None else v
    return None if isinstance(v, float) and v == np.inf else v


def read_export(path: str | Path) -> dict[str, object]:
    """Read back what :func:`export_plant` wrote (arrays as ``ndarray``, names as lists of str)."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    if fmt == "mat":
        import scipy.io

        raw = scipy.io.loadmat(path)
        def text(cell) -> list[str]:  # a MATLAB cell array of strings
            return [str(np.ravel(s)[0]) if np.size(s) else "" for s in np.ravel(cell)]

        return {k: (text(v) if k in NAME_FIELDS else np.asarray(v, float)) for k, v in raw.items() if not k.startswith("__")}
    if fmt == "npz":
        with np.load(path) as raw:
            return {k: ([str(s) for s in raw[k]] if k in NAME_FIELDS else raw[k]) for k in raw.files}
    if fmt == "json":
        raw = json.loads(path.read_text())
        return {k: (v if k in NAME_FIELDS else np.asarray(_json_inf(v, back=True), float)) for k, v in raw.items()}
    raise ValueError(f"format: must be one of mat, npz, json to read back, got {fmt!r}")
