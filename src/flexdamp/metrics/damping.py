"""Closed-loop frequency and damping of every beam mode, labelled by the beam mode it is.

The study could not read damping off its saturated, mode-mixing responses by
logarithmic decrement. For the unsaturated loop it is exact: the eigenvalues of
``A - B K``. Each closed-loop eigenvalue (one per conjugate pair) is labelled by
the beam mode (actuators locked) its eigenvector resembles most: the mass-weighted
participation ``|phi_j' M v|^2 / (phi_j' M phi_j  v^H M v)`` of the eigenvector's
absolute beam deflection ``v`` in locked mode ``phi_j`` (``M`` the bare beam's mass), matched one-to-one so the total
participation is largest (Hungarian assignment). Rows also give the open-loop
(motors at ``V = 0``) eigenvalue matched the same way, and the participation, so a
reader can see how clean each label is.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..plant import Plant
from .gramians import BalancedSchur

if TYPE_CHECKING:  # pandas is imported where a table is made: it costs 0.2 s at start-up
    import pandas as pd

__all__ = ["DAMPING_COLUMNS", "modal_damping", "mode_eigenvalue", "closed_loop_zeta", "damping_ratio", "bending_ratio", "rigid_labels",
           "is_rigid", "RIGID_BENDING", "FAST_BENDING"]


def _participation(plant: Plant, vec: NDArray) -> NDArray[np.float64]:
    """``(locked modes, eigenvectors)``: the mass-weighted participation of each eigenvector's absolute
    beam deflection (read on the plant's ``q``, the first rows) in each locked mode."""
    G = plant.nodal_map
    Mb, _ = plant.beam.free_free_matrices()
    phi = G @ plant.locked_modes().shapes
    V = G @ vec[: plant.n_q]
    MV, Mphi = Mb @ V, Mb @ phi
    num = np.abs(phi.T @ MV) ** 2
    # the diagonals of V^H M V and phi' M phi, column by column
    den = np.sum(V.conj() * MV, axis=0).real[None, :] * np.sum(phi * Mphi, axis=0)[:, None]
    return num / np.where(den > 0, den, np.inf)


#: Below this bending ratio a label is a rigid motion that only resembles its mode's shape (the root truss's
#: mode-1 labels: 2e-7 closed, 7e-4 open; the bending labels of the default study: 0.47 and up).
RIGID_BENDING = 0.1
#: Above this bending ratio a label is a much faster motion than its mode (about (omega_eig / omega_locked)^2).
FAST_BENDING = 10.0


def is_rigid(ratio: float | None) -> bool:
    """Whether a label of this bending ratio is a rigid motion (below :data:`RIGID_BENDING`; missing: no)."""
    return ratio is not None and ratio == ratio and ratio < RIGID_BENDING


def rigid_labels(table: "pd.DataFrame", column: str = "bending_ratio") -> list[int]:
    """The modes of a :func:`modal_damping` table whose label (closed loop; ``column="bending_ratio_open"``:
    the open loop's) is a rigid motion (:func:`is_rigid`)."""
    if column not in table:
        return []
    return [int(m) for m, x in zip(table["mode"], table[column].to_numpy(float)) if is_rigid(x)]


def bending_ratio(plant: Plant, q: NDArray, modes: ArrayLike) -> NDArray[np.float64]:
    """How much each column of ``q`` (displacements over the plant's ``q``; complex eigenvector parts) bends
    the structure, against the locked mode it is labelled by: its strain energy ``q^H K q`` over what locked
    mode ``modes[k]`` (0 = first) stores at the same mass-weighted absolute beam deflection,
    ``omega_k^2 v^H M_b v`` (``v`` the deflection, ``M_b`` the bare beam's mass, as the labels weigh it).

    About 1 for a bending mode (somewhat above where actuator masses ride on the beam); near 0 for a motion
    of positions the stiffness does not hold (a root truss's plate carrying the beam rigidly), whose
    deflection can still resemble the mode's shape closely. For an elastic eigenvector it is about
    ``(omega_eig / omega_locked)^2``: well below 1 also for a mode the loop softens a lot (the root truss's
    open-loop mode 2: 0.49), far above 1 for a much faster motion labelled by the mode's shape."""
    q = np.asarray(q)
    q = q[:, None] if q.ndim == 1 else q
    Mb, _ = plant.beam.free_free_matrices()
    v = plant.nodal_map @ q
    strain = np.sum(q.conj() * (plant.K @ q), axis=0).real
    held = plant.locked_modes().omega[np.asarray(modes, dtype=int)] ** 2 * np.sum(v.conj() * (Mb @ v), axis=0).real
    return strain / np.where(held > 0, held, np.inf)


def _label(plant: Plant, A: NDArray, schur: BalancedSchur | None = None,
           vectors: bool = False) -> tuple[NDArray, ...]:
    """Eigenvalue (upper half-plane or real) and participation assigned to each locked mode.

    Shapes are compared as absolute beam deflections (``nodal_map``), weighted by the
    bare beam's mass, so a mode riding on a moving truss plate is still recognised.
    With ``schur`` (a :class:`~.gramians.BalancedSchur` of this very ``A``) the eigenpairs come
    from that Schur form instead of a new eigendecomposition. ``vectors``: also the assigned
    eigenvectors (columns, in the same order).
    """
    if schur is not None and schur.is_of(A):
        lam = schur.eigenvalues
    else:
        schur = None
        lam, vec = np.linalg.eig(A)
    keep = np.nonzero(lam.imag >= -1e-12 * np.abs(lam).max())[0]
    keep = keep[np.abs(lam[keep]) > 1e-9 * np.abs(lam).max()]  # drop rigid-body zeros
    if schur is not None:
        lam_keep, vec_keep = schur.eigenvectors(keep)
    else:
        lam_keep, vec_keep = lam[keep], vec[:, keep]
    part = _participation(plant, vec_keep)
    from scipy.optimize import linear_sum_assignment  # here: importing it costs 0.3 s (the CLI's --help, params)

    rows, cols = linear_sum_assignment(-part)
    order = np.argsort(rows)
    out = (lam_keep[cols[order]], part[rows[order], cols[order]], rows[order])
    return out + (vec_keep[:, cols[order]],) if vectors else out


def mode_eigenvalue(plant: Plant, A: NDArray, mode: int = 1) -> complex | None:
    """The oscillatory eigenvalue of ``A`` (``Im > 0``; over the plant's states, then any compensator's)
    whose eigenvector takes most part in locked beam mode ``mode`` (1 = first); ``None`` if none does.

    A single mode's label without the one-to-one matching of :func:`modal_damping`, for gain searches:
    an overdamped real pair is never taken for the mode.
    """
    lam, vec = np.linalg.eig(A)
    osc = np.nonzero(lam.imag > 1e-9 * np.abs(lam).max())[0]
    if not osc.size:
        return None
    part = _participation(plant, vec[:, osc])[mode - 1]
    j = int(np.argmax(part))
    return complex(lam[osc[j]]) if part[j] > 0 else None


def damping_ratio(lam: ArrayLike) -> NDArray[np.float64]:
    """``zeta = -Re(lambda) / |lambda|`` of each eigenvalue: the zeta of every per-mode damping table
    (:func:`modal_damping`, :func:`closed_loop_zeta`, the collocated laws', the 3-D study's); the plant
    layer's natural frequencies (below this layer) and LQRDesign's summary (guarded at lambda = 0)
    write the same ratio themselves."""
    lam = np.asarray(lam)
    return -np.real(lam) / np.abs(lam)


def closed_loop_zeta(plant: Plant, K: NDArray, schur: BalancedSchur | None = None) -> NDArray[np.float64]:
    """Closed-loop damping ratio of each labelled beam mode, lowest mode first: the ``zeta_closed``
    column of :func:`modal_damping` without its table (a search needs two numbers per placement)."""
    lam, _, _ = _label(plant, plant.A - plant.B @ K, schur)
    return damping_ratio(lam)


#: The columns of :func:`modal_damping` (``damping.csv``: all but ``eigenvalue``), ``{column: (unit,
#: description)}`` for ``damping_columns.csv``.
DAMPING_COLUMNS: dict[str, tuple[str, str]] = {
    "mode": ("-", "beam mode (the locked modes, lowest first) the row's eigenvalues are labelled by"),
    "f_locked_hz": ("Hz", "natural frequency of the mode with the actuators locked"),
    "f_open_hz": ("Hz", "|lambda| / 2 pi of the open-loop eigenvalue labelled by the mode (V = 0: the motors "
                        "shorted through R_a)"),
    "zeta_open": ("-", "its damping ratio, -Re(lambda) / |lambda| (the back-emf's)"),
    "f_closed_hz": ("Hz", "|lambda| / 2 pi of the closed-loop eigenvalue labelled by the mode (unsaturated loop)"),
    "zeta_closed": ("-", "its damping ratio, -Re(lambda) / |lambda| (1: a real, overdamped eigenvalue)"),
    "participation": ("-", "share of the closed-loop eigenvector's beam deflection in the mode it is labelled by "
                           "(mass-weighted; 1: that mode alone)"),
    "bending_ratio": ("-", "the closed-loop eigenvector's strain energy over what the mode stores at the same "
                           "deflection (about 1: a bending mode; near 0: a rigid motion resembling its shape)"),
    "bending_ratio_open": ("-", "the same of the open-loop eigenvector"),
}


def modal_damping(plant: Plant, K: NDArray | None = None, *, open_loop: bool = True,
                  closed_loop: NDArray | None = None, schur: BalancedSchur | None = None) -> pd.DataFrame:
    """One row per beam mode: locked, open-loop and closed-loop frequency (Hz) and damping ratio.

    Parameters
    ----------
    plant : Plant
    K : ndarray, optional
        Feedback gain, ``V = -K x``.
    closed_loop : ndarray, optional
        Instead of ``K``: the closed loop's state matrix over ``[x; x_c]`` (plant states first), for
        a plant under a dynamic compensator; eigenvectors are read on the plant's ``q``.
    open_loop : bool
        Also label the open-loop (``V = 0``) eigenvalues (``f_open_hz``, ``zeta_open``).
    schur : BalancedSchur, optional
        The closed loop's Schur form when the caller has it (``LQRDesign.closed_loop_schur``):
        its eigenpairs are used instead of a new eigendecomposition (ignored unless it is of
        this closed-loop matrix exactly).

    Returns
    -------
    DataFrame
        ``mode, f_locked_hz, f_open_hz, zeta_open, f_closed_hz, zeta_closed,
        participation, bending_ratio, bending_ratio_open, eigenvalue``; ``zeta = -Re(lambda) / |lambda|``;
        ``bending_ratio`` (``_open``): how much the closed-loop (open-loop) eigenvector bends the beam against
        its mode (:func:`bending_ratio`; near 0, the label is a resemblance of shape, not a bending mode).
    """
    import pandas as pd

    locked = plant.locked_modes().frequencies_hz
    if (K is None) == (closed_loop is None):
        raise ValueError("modal_damping: give a gain K or a closed_loop matrix (one of them)")
    lam_c, part_c, modes_c, vec_c = _label(plant, plant.A - plant.B @ K if closed_loop is None else closed_loop, schur,
                                           vectors=True)
    bend_c = bending_ratio(plant, vec_c[: plant.n_q], modes_c)
    open_by_mode, bend_open = {}, {}
    if open_loop:
        lam_o, _, modes_o, vec_o = _label(plant, plant.A, vectors=True)
        open_by_mode = dict(zip(modes_o, lam_o))
        bend_open = dict(zip(modes_o, bending_ratio(plant, vec_o[: plant.n_q], modes_o)))
    cols: dict[str, list] = {k: [] for k in ("mode", "f_locked_hz", "f_open_hz", "zeta_open", "f_closed_hz",
                                              "zeta_closed", "participation", "bending_ratio", "bending_ratio_open",
                                              "eigenvalue")}
    for mode, l1, part, bend in zip(modes_c, lam_c, part_c, bend_c):
        l0 = open_by_mode.get(mode, np.nan)
        for k, v in (("mode", int(mode) + 1), ("f_locked_hz", float(locked[mode])),
                     ("f_open_hz", float(abs(l0) / (2 * np.pi))), ("zeta_open", float(damping_ratio(l0))),
                     ("f_closed_hz", float(abs(l1) / (2 * np.pi))), ("zeta_closed", float(damping_ratio(l1))),
                     ("participation", float(part)), ("bending_ratio", float(bend)),
                     ("bending_ratio_open", float(bend_open.get(mode, np.nan))), ("eigenvalue", complex(l1))):
            cols[k].append(v)
    # built by columns (the same scalars as row by row): a table of dicts costs a search 1 ms per placement
    return pd.DataFrame({k: np.array(v, dtype=complex if k == "eigenvalue" else int if k == "mode" else float)
                         for k, v in cols.items()})
