"""The plant as python-control systems with named physical outputs: open loop, the linear
closed loop, and the saturated closed loop ``x' = A x + B sat(-K x + u)`` as a
``NonlinearIOSystem``.

Signal labels are flexdamp's names with ``.`` and brackets spelled out
(:func:`~flexdamp.plant.signals.signal_label`: ``beam.y3`` -> ``beam_y3``,
``proof_mass[1].motor.V`` -> ``proof_mass1_motor_V``), since python-control reads ``.`` as
``subsystem.signal`` in interconnections.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .assembly import Plant
from .signals import signal_label, signal_rows

__all__ = ["to_statespace", "to_nonlinear_iosystem"]


def _control():
    try:
        import control
    except ImportError as exc:  # pragma: no cover - optional dependency
        raise ImportError("python-control is needed here: pip install 'flexdamp[control]'") from exc
    return control


def _gain(plant: Plant, controller: Any) -> NDArray[np.float64] | None:
    """``K`` from an :class:`~flexdamp.control.LQRDesign` (anything with ``.K``) or an array."""
    if controller is None:
        return None
    K = np.asarray(getattr(controller, "K", controller), dtype=float)
    if K.shape != (plant.n_motors, plant.n_states):
        raise ValueError(f"controller: gain must have shape ({plant.n_motors}, {plant.n_states}), got {K.shape}")
    return K


def to_statespace(plant: Plant, controller: Any = None, outputs: str | Sequence[str] | None = None, *,
                  name: str | None = None):
    """A python-control ``StateSpace`` with named states, inputs and physical outputs.

    Parameters
    ----------
    plant : Plant
    controller : LQRDesign or ndarray, optional
        Without it: the open loop, inputs the motor voltages ``V``. With it: the linear
        (unsaturated) closed loop ``A - B K``, inputs voltages ``u`` added to the feedback
        (``V = -K x + u``).
    outputs : str or sequence of str, optional
        Signal names of :func:`~flexdamp.plant.signals.available_signals` (``"tip"``,
        ``"beam.y3"``, ``"beam.beta3"``, ``"proof_mass[1].x"``, ``"proof_mass[1].motor.i"``,
        ...), or ``"physical"``; default every state.
    name : str, optional
        System name (for interconnections).
    """
    control = _control()
    K = _gain(plant, controller)
    sig = signal_rows(plant, outputs)
    A, B, C, D = plant.A, plant.B, sig.C, sig.D
    if K is not None:  # V = -K x + u
        A, C = A - B @ K, C - D @ K
    inputs = [signal_label(d) + ("_u" if K is not None else "_V") for d in plant.drive_names]
    states = [signal_label(s) for s in plant.state_names]
    kw = {} if name is None else {"name": name}
    return control.ss(A, B, C, D, states=states, inputs=inputs, outputs=list(sig.labels), **kw)


def saturate(V: NDArray, V_max: NDArray) -> NDArray:
    """``V`` clipped to ``[-V_max, V_max]`` per motor."""
    return np.clip(V, -V_max, V_max)


def to_nonlinear_iosystem(plant: Plant, design: Any, outputs: str | Sequence[str] | None = None, *,
                          V_max: float | ArrayLike | None = None, name: str | None = None):
    """The saturated closed loop as a python-control ``NonlinearIOSystem``.

    ``x' = A x + B V`` with ``V = sat(-K x + u)``: the amplifier clips the command, ``u``
    (inputs ``{drive}_u``, V) is added before the limit. Outputs as in :func:`to_statespace`,
    computed with the applied (clipped) voltages. ``control.input_output_response`` of it
    from ``x0`` with ``u = 0`` is the run :func:`flexdamp.simulate.simulate` computes.

    Parameters
    ----------
    plant : Plant
    design : LQRDesign or ndarray
        The gain ``K`` (``design.K``).
    outputs : str or sequence of str, optional
        Signal names (default every state).
    V_max : float or array_like, optional
        Limit per motor (V); default the motors' own; ``numpy.inf`` for none.
    """
    control = _control()
    K = _gain(plant, design)
    if K is None:
        raise ValueError("design: the saturated loop needs a gain (an LQRDesign or a (n_motors, n_states) array)")
    vmax = plant.V_max if V_max is None else np.broadcast_to(np.asarray(V_max, dtype=float), (plant.n_motors,))
    if np.any(~(vmax > 0)):
        raise ValueError(f"V_max: must be > 0 V per motor (or inf), got {V_max!r}")
    sig = signal_rows(plant, outputs)
    A, B, C, D = plant.A, plant.B, sig.C, sig.D

    def applied(x, u):
        return saturate(-K @ x + np.asarray(u, dtype=float).reshape(-1), vmax)

    def update(t, x, u, params):
        return A @ x + B @ applied(x, u)

    def output(t, x, u, params):
        return C @ x + D @ applied(x, u)

    kw = {} if name is None else {"name": name}
    return control.nlsys(
        update, output, states=[signal_label(s) for s in plant.state_names],
        inputs=[signal_label(d) + "_u" for d in plant.drive_names], outputs=list(sig.labels), **kw,
    )
