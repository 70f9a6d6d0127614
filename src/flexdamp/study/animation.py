"""Animations of controlled 3-D responses (issue 18, item 6): a GIF per actuator case, via matplotlib and Pillow.

Opt-in (``flexdamp study --dimensions 3 --animate``): each case runs once more from ``all`` (20 J in every
mode its units reach) with the scenario's controller and voltage limit, and the first seconds of the
response are drawn frame by frame: the deflected axis (lateral motion scaled up, axial motion as it is),
the section at each node turned by the torsion (the truss's triangle of joints on the truss model, a bar
on the beam), the motors' voltages as a strip below.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..plant import Plant
from ..simulate import SimulationResult

__all__ = ["response_gif", "animation_frames"]


def _section(plant: Plant) -> NDArray[np.float64]:
    """Points ``(k, 2)`` in ``(y, z)`` (m) drawn across the axis at every node: the truss's triangle of joints
    (closed) on the truss model, a bar 2 m across on the beam."""
    truss = getattr(plant.beam, "truss", None)
    if truss is not None:
        tri = truss.section[:, 1:]
        return np.vstack([tri, tri[:1]])
    return np.array([[-1.0, 0.0], [1.0, 0.0]])


def animation_frames(plant: Plant, result: SimulationResult, *, seconds: float = 8.0,
                     frames: int = 60) -> dict:
    """What :func:`response_gif` draws, at ``frames`` samples of the first ``seconds`` (s) of ``result``.

    Returns ``t`` (s, the frames' times), ``span`` (the samples within ``seconds``), ``axis``
    ``(frame, node, 3)`` (m: the node's axial position plus its axial motion as it is, lateral ``y, z``
    times ``scale``), ``section`` ``(frame, node, k, 3)``: the section's points around the drawn axis,
    turned by the node's torsion times ``turn``; ``scale`` makes the largest lateral displacement 15 % of
    the length, ``turn`` the largest torsion 0.6 rad (1 when there is none).
    """
    beam, G = plant.beam, plant.nodal_map
    t = np.asarray(result.t)
    span = t <= min(seconds, float(t[-1]))
    pick = np.unique(np.linspace(0, int(np.count_nonzero(span)) - 1, frames).round().astype(int))
    q = result.x[pick, : plant.n_q]
    nodal = (q @ G.T).reshape(len(pick), beam.n_nodes, 6)  # u, y, z, phi, beta, gamma
    lateral = max(np.abs(nodal[:, :, 1:3]).max(), 1e-300)
    twist = np.abs(nodal[:, :, 3]).max()
    scale = 0.15 * beam.length / lateral
    turn = 0.6 / twist if twist > 1e-12 else 1.0
    # axial motion as it is: scaled like the lateral one it would slide the nodes along the axis by metres
    axis = np.stack([beam.node_positions + nodal[:, :, 0], scale * nodal[:, :, 1], scale * nodal[:, :, 2]],
                    axis=-1)
    pts = _section(plant)
    phi = turn * nodal[:, :, 3]
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
    # turned by phi about the axis: (y, z) -> (c y - s z, s y + c z)
    ys, zs = c * pts[:, 0] - s * pts[:, 1], s * pts[:, 0] + c * pts[:, 1]
    section = np.stack([np.broadcast_to(axis[..., :1], ys.shape), axis[..., 1:2] + ys, axis[..., 2:3] + zs],
                       axis=-1)
    return dict(t=t[pick], span=span, axis=axis, section=section, scale=float(scale), turn=float(turn))


def response_gif(plant: Plant, result: SimulationResult, path: str | Path, *, title: str = "",
                 seconds: float = 8.0, frames: int = 60, fps: int = 8) -> Path:
    """Write the first ``seconds`` (s) of ``result`` on 3-D ``plant`` as a GIF of ``frames`` frames to ``path``.

    Lateral displacements are drawn scaled so that the largest over the span is 15 % of the length,
    axial ones as they are; a section's largest torsion is drawn at 0.6 rad (both factors printed in
    the title). The sections are the truss's triangles of joints on the truss model, bars on the beam
    (:func:`animation_frames`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    beam = plant.beam
    f = animation_frames(plant, result, seconds=seconds, frames=frames)
    t, span, tp, scale, turn = np.asarray(result.t), f["span"], f["t"], f["scale"], f["turn"]
    x = beam.node_positions

    fig = plt.figure(figsize=(7.5, 6))
    ax = fig.add_axes([0.0, 0.28, 1.0, 0.68], projection="3d")
    strip = fig.add_axes([0.1, 0.07, 0.85, 0.16])
    strip.plot(t[span], np.asarray(result.V)[span], lw=0.6)
    strip.set_xlabel("t (s)")
    strip.set_ylabel("V (V)")
    cursor = strip.axvline(tp[0], color="k", lw=0.8)
    lim = 0.2 * beam.length
    ax.plot(x, 0 * x, 0 * x, "k--", lw=0.6)
    (axis,) = ax.plot([], [], [], "C0-o", ms=3)
    bars = [ax.plot([], [], [], "C1-", lw=1)[0] for _ in range(beam.n_nodes)]
    ax.set_xlim(0, beam.length)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    label = ax.set_title("")
    twist = "" if turn == 1.0 else f", torsion x {turn:.3g}"

    def draw(i: int):
        a = f["axis"][i]
        axis.set_data_3d(a[:, 0], a[:, 1], a[:, 2])
        for k, bar in enumerate(bars):
            sec = f["section"][i, k]
            bar.set_data_3d(sec[:, 0], sec[:, 1], sec[:, 2])
        cursor.set_xdata([tp[i]] * 2)
        label.set_text(f"{title}  t = {tp[i]:.2f} s  (lateral x {scale:.3g}{twist})")
        return [axis, cursor, label, *bars]

    anim = FuncAnimation(fig, draw, frames=len(tp), blit=False)
    path = Path(path)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=70)
    plt.close(fig)
    return path
