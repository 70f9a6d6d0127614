"""Assemble ``M q'' + C q' + K q = F V`` from a beam and any set of actuators."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..actuators.base import Actuator, Drive, Frame
from ..actuators.motor import DCMotor, armature_current
from ..structure import Beam, Modes, hermite_shape_functions, normal_modes
from ..actuators.kinematics import Kinematics

__all__ = ["Plant", "assemble", "check_placement", "structural_damping_matrix"]


@dataclass(frozen=True, eq=False)
class Plant:
    """The linear beam/actuator system with named coordinates.

    ``q`` holds the beam's nodal displacements ``beam.y{k}`` (m) and slopes
    ``beam.beta{k}`` (rad), relative to the root frame, and each actuator's own
    coordinates ``{kind}[{i}].{name}``. The state is ``x = [q, qdot]`` and the
    input the vector of motor voltages ``V`` (one per drive).

    Attributes
    ----------
    M, C, K : ndarray, ``(n_q, n_q)``
        Mass (kg...), damping (back-emf only) and stiffness matrices.
    F : ndarray, ``(n_q, n_motors)``
        Generalized force per volt.
    shaft_speed : ndarray, ``(n_motors, n_q)``
        Motor shaft speed (rad/s) per unit ``qdot``.
    nodal_map : ndarray, ``(2(n+1), n_q)``
        Absolute beam nodal displacements and slopes from ``q``.
    element_map : ndarray, ``(n_e, 4, n_q)``
        Absolute end displacements and slopes of each element (a segment carried
        by a truss bay starts on the bay's plate).
    """

    beam: Beam
    actuators: tuple[Actuator, ...]
    labels: tuple[str, ...]
    coordinates: tuple[str, ...]
    M: NDArray[np.float64]
    C: NDArray[np.float64]
    K: NDArray[np.float64]
    F: NDArray[np.float64]
    shaft_speed: NDArray[np.float64]
    drive_names: tuple[str, ...]
    motors: tuple[DCMotor, ...]
    nodal_map: NDArray[np.float64]
    element_map: NDArray[np.float64]
    mass_parts: dict[str, NDArray[np.float64]] = field(repr=False)
    frames: dict[str, Frame] = field(repr=False)
    boundary: str = "clamped"
    outputs: dict[str, NDArray[np.float64]] = field(default_factory=dict, repr=False)
    #: the structural part of ``C`` (N s/m...; ``None``: an undamped structure, the study's)
    structural_C: NDArray[np.float64] | None = field(default=None, repr=False)
    #: skew-symmetric gyroscopic matrix (N m s...) of spinning rotors, in
    #: ``M q'' + (C + G) q' + K q = F V``; ``None``: none (every planar plant)
    G: NDArray[np.float64] | None = field(default=None, repr=False)

    # ---- summaries (notebooks) -------------------------------------------
    def _summary(self) -> list[tuple[str, object]]:
        try:
            f = self.locked_modes().omega[:3] / (2 * np.pi)
            freqs = ", ".join(f"{v:.4g}" for v in f) + " Hz"
        except (np.linalg.LinAlgError, ValueError):  # pragma: no cover - singular reduced models
            freqs = "n/a"
        return [
            ("beam", f"{self.beam.n_elements} elements, {self.beam.length:g} m, {self.boundary}"),
            ("actuators", ", ".join(self.labels) or "none"),
            ("states", self.n_states),
            ("motors", self.n_motors),
            ("first locked modes", freqs),
        ]

    def __repr__(self) -> str:
        from .._repr import text_line

        return text_line("Plant", [("actuators", "+".join(self.labels) or "none"), ("beam_elements", self.beam.n_elements),
                                   ("states", self.n_states), ("motors", self.n_motors), ("boundary", self.boundary)])

    def _repr_html_(self) -> str:
        from .._repr import html_table

        return html_table("Plant", self._summary())

    # ---- sizes and names -------------------------------------------------
    @property
    def n_q(self) -> int:
        return len(self.coordinates)

    @property
    def n_states(self) -> int:
        return 2 * self.n_q

    @property
    def n_motors(self) -> int:
        return len(self.drive_names)

    @property
    def actuator_nodes(self) -> tuple[int, ...]:
        """The beam nodes the actuators occupy, sorted, their defaults resolved (the tip, the root)."""
        return tuple(sorted({k for a in self.actuators for k in a.nodes_on(self.beam)}))

    def state_weight(self, Q: float) -> NDArray[np.float64]:
        """The study's state weight ``Q I`` over this plant's state (a reduced plant maps it from the
        full model's state, so that ``J`` stays the full model's index)."""
        return float(Q) * np.eye(self.n_states)

    @cached_property
    def state_names(self) -> tuple[str, ...]:
        return self.coordinates + tuple(f"d({c})/dt" for c in self.coordinates)

    def index(self, name: str) -> int:
        """Position of coordinate ``name`` in ``q``."""
        try:
            return self.coordinates.index(name)
        except ValueError:
            raise KeyError(f"coordinate: no {name!r}; the plant has {', '.join(self.coordinates)}") from None

    @cached_property
    def beam_coordinates(self) -> NDArray[np.intp]:
        """Indices of the beam's own (relative nodal) coordinates."""
        return np.array([i for i, c in enumerate(self.coordinates) if c.startswith("beam.")], dtype=np.intp)

    @cached_property
    def actuator_coordinates(self) -> NDArray[np.intp]:
        return np.array([i for i, c in enumerate(self.coordinates) if not c.startswith("beam.")], dtype=np.intp)

    # ---- state space -----------------------------------------------------
    @cached_property
    def _state_space(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = self.n_q
        Minv_K = np.linalg.solve(self.M, self.K)
        Minv_C = np.linalg.solve(self.M, self.C if self.G is None else self.C + self.G)
        Minv_F = np.linalg.solve(self.M, self.F)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv_K, -Minv_C]])
        B = np.vstack([np.zeros((n, self.n_motors)), Minv_F])
        return A, B

    @property
    def A(self) -> NDArray[np.float64]:
        """State matrix for ``x = [q, qdot]``."""
        return self._state_space[0]

    @property
    def B(self) -> NDArray[np.float64]:
        """Input matrix (per volt)."""
        return self._state_space[1]

    # ---- energies and motor quantities as quadratic/linear forms of x ----
    @cached_property
    def kinetic_energy_matrix(self) -> NDArray[np.float64]:
        """``W_T`` with kinetic energy ``T = x' W_T x`` (J), all bodies."""
        n = self.n_q
        W = np.zeros((2 * n, 2 * n))
        W[n:, n:] = 0.5 * self.M
        return W

    @cached_property
    def strain_energy_matrix(self) -> NDArray[np.float64]:
        """``W_V`` with strain energy ``V = x' W_V x`` (J)."""
        n = self.n_q
        W = np.zeros((2 * n, 2 * n))
        W[:n, :n] = 0.5 * self.K
        return W

    @cached_property
    def energy_matrix(self) -> NDArray[np.float64]:
        """``W_E = W_T + W_V``: total mechanical energy ``E = x' W_E x`` (J)."""
        return self.kinetic_energy_matrix + self.strain_energy_matrix

    @cached_property
    def motor_speed_matrix(self) -> NDArray[np.float64]:
        """``omega = S_x x``: motor shaft speeds (rad/s) from the state."""
        return np.hstack([np.zeros_like(self.shaft_speed), self.shaft_speed])

    @cached_property
    def K_B(self) -> NDArray[np.float64]:
        return np.array([m.K_B for m in self.motors])

    @cached_property
    def R_a(self) -> NDArray[np.float64]:
        return np.array([m.R_a for m in self.motors])

    @cached_property
    def V_max(self) -> NDArray[np.float64]:
        """Voltage limit per motor (V); ``inf`` where unsaturated."""
        return np.array([np.inf if m.V_max is None else m.V_max for m in self.motors])

    def currents(self, x: NDArray[np.float64], V: NDArray[np.float64]) -> NDArray[np.float64]:
        """Armature currents (A, :func:`~flexdamp.actuators.motor.armature_current`); ``x``
        ``(n_x, ...)``, ``V`` ``(n_m, ...)``."""
        omega = np.tensordot(self.motor_speed_matrix, x, axes=1)
        shape = (-1,) + (1,) * (omega.ndim - 1)
        return armature_current(V, omega, self.K_B.reshape(shape), self.R_a.reshape(shape))

    @cached_property
    def current_matrix(self) -> NDArray[np.float64]:
        """``G`` with currents ``i = G [x; V]`` (A), shape ``(n_m, n_x + n_m)``: the law of
        :func:`~flexdamp.actuators.motor.armature_current` as a linear map,
        ``G = [-R_a^-1 K_B S_x, R_a^-1]``."""
        D = np.diag(1.0 / self.R_a)
        # as products with D (not a division), the arithmetic every index has been computed with
        return np.hstack([-D @ np.diag(self.K_B) @ self.motor_speed_matrix, D])

    def energy(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Total mechanical energy (J) of state(s) ``x`` ``(n_x,)`` or ``(n_x, n_t)``."""
        return np.einsum("i...,ij,j...->...", x, self.energy_matrix, x)

    # ---- modes ------------------------------------------------------------
    def locked_modes(self) -> Modes:
        """Modes with every actuator coordinate held fixed, expanded to all of ``q``.

        On a 3-D beam the motions that do not couple (axial, torsion, each bending plane) are
        solved apart, so a degenerate bending pair comes out as one mode per plane, not as an
        arbitrary mix of the two (:meth:`locked_families`).
        """
        return self._locked[0]

    def locked_families(self) -> tuple[str, ...]:
        """The motion of each locked mode (``"axial"``, ``"bending_y"``, ``"bending_z"``, ``"torsion"``;
        where families couple (a space truss), each mode is named by the one holding most of its kinetic
        energy); ``"bending"`` for every mode of a planar beam."""
        return self._locked[1]

    @cached_property
    def _locked(self) -> tuple[Modes, tuple[str, ...]]:
        b = self.beam_coordinates
        Mb, Kb = self.M[np.ix_(b, b)], self.K[np.ix_(b, b)]
        groups = _family_groups([self.coordinates[i] for i in b], Mb, Kb, getattr(self.beam, "dofs_per_node", 2) == 6)
        omegas, cols, fams = [], [], []
        names = [self.coordinates[i] for i in b]
        for fam, idx in groups:
            m = normal_modes(Mb[np.ix_(idx, idx)], Kb[np.ix_(idx, idx)])
            block = np.zeros((len(b), len(idx)))
            block[idx] = m.shapes
            if "+" in fam:  # families that couple (a space truss): each mode named by its largest share
                block, labels = _dominant_families(block, m.omega, Mb, names, fam.split("+"))
                fams += labels
            else:
                fams += [fam] * len(idx)
            omegas.append(m.omega)
            cols.append(block)
        omega = np.concatenate(omegas)
        order = np.argsort(omega, kind="stable")
        shapes = np.zeros((self.n_q, len(b)))
        shapes[b] = np.hstack(cols)[:, order]
        return Modes(omega[order], shapes), tuple(np.array(fams, dtype=object)[order])

    def modes(self) -> Modes:
        """Modes of the whole undamped system, actuators free (rigid-body modes at 0 Hz)."""
        return normal_modes(self.M, self.K)

    def disturbance_input(self, node: int | str = "tip", kind: str = "force") -> NDArray[np.float64]:
        """Load vector ``d`` over ``q`` of a unit force (N) or moment (N m) at a beam node:
        ``M q'' + C q' + K q = F V + d w`` (:func:`flexdamp.plant.frequency.disturbance_input`)."""
        from .frequency import disturbance_input

        return disturbance_input(self, node, kind)

    @cached_property
    def tip_row(self) -> NDArray[np.float64]:
        """Row mapping ``q`` to the absolute tip deflection (m)."""
        return self.nodal_map[self.beam.lateral_row(self.beam.n_elements)]

    def deflection(self, q: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Absolute lateral deflection (m) at beam stations ``x`` (m from the root, bays not
        counted) for ``q`` of shape ``(n_q,)`` or ``(n_q, m)``."""
        beam = self.beam
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if np.any(x < -1e-12) or np.any(x > beam.length * (1 + 1e-12)):
            raise ValueError(f"x: positions must lie in [0, {beam.length}] m")
        h = beam.element_length
        e = np.clip((x // h).astype(int), 0, beam.n_elements - 1)
        L = hermite_shape_functions((x - e * h) / h, h)  # (len(x), 4)
        ends = np.tensordot(self.element_map, np.asarray(q, dtype=float), axes=1)  # (n_e, 4, ...)
        return np.einsum("ij,ij...->i...", L, ends[e])

    def transformed(self, T: NDArray[np.float64], coordinates: Sequence[str]) -> "Plant":
        """The same system in new coordinates ``r`` with ``q = T r`` (a reduction or a constraint).

        Every matrix and map is carried over (``T' M T``, ``T' F``, ``S T``, ...), so
        ``lqr``, ``simulate`` and the indices work on the result unchanged.
        """
        T = np.asarray(T, dtype=float)
        if T.shape != (self.n_q, len(coordinates)):
            raise ValueError(f"T: expected shape ({self.n_q}, {len(coordinates)}), got {T.shape}")
        sym = lambda X: 0.5 * (T.T @ X @ T + (T.T @ X @ T).T)  # noqa: E731
        return replace(
            self,
            coordinates=tuple(coordinates),
            M=sym(self.M),
            C=sym(self.C),
            K=sym(self.K),
            F=T.T @ self.F,
            shaft_speed=self.shaft_speed @ T,
            nodal_map=self.nodal_map @ T,
            element_map=self.element_map @ T,
            mass_parts={k: sym(v) for k, v in self.mass_parts.items()},
            frames={k: f.mapped(T) for k, f in self.frames.items()},
            outputs={k: row @ T for k, row in self.outputs.items()},
            structural_C=None if self.structural_C is None else sym(self.structural_C),
            G=None if self.G is None else 0.5 * (T.T @ self.G @ T - (T.T @ self.G @ T).T),
        )


def _family_groups(names: list[str], M: NDArray, K: NDArray, spatial: bool) -> list[tuple[str, NDArray[np.intp]]]:
    """Beam coordinates split into uncoupled motions (a 3-D beam), else one group of all."""
    if not spatial:
        return [("bending", np.arange(len(names)))]
    from ..structure.frame3d import family_of

    fam = np.array([family_of(n.removeprefix("beam.").rstrip("0123456789")) for n in names])
    groups = [(f, np.nonzero(fam == f)[0]) for f in ("axial", "bending_y", "bending_z", "torsion")]
    groups = [(f, idx) for f, idx in groups if idx.size]
    scale = max(np.abs(M).max(), 1e-300), max(np.abs(K).max(), 1e-300)
    coupled = lambda a, b: any(np.abs(X[np.ix_(a, b)]).max() > 1e-13 * s  # noqa: E731
                               for X, s in ((M, scale[0]), (K, scale[1])))
    # families that couple are solved together (a space truss's chiral diagonals couple axial motion with
    # torsion and one bending plane with the other); a beam's never couple
    merged: list[tuple[str, NDArray[np.intp]]] = []
    for f, idx in groups:
        hits = [i for i, (_, jdx) in enumerate(merged) if coupled(idx, jdx)]
        for i in reversed(hits):
            g, jdx = merged.pop(i)
            f, idx = f"{g}+{f}", np.sort(np.concatenate([jdx, idx]))
        merged.append((f, idx))
    order = {f: i for i, f in enumerate(("axial", "bending_y", "bending_z", "torsion"))}
    return [("+".join(sorted(f.split("+"), key=order.get)), idx) for f, idx in merged]


def _dominant_families(shapes: NDArray, omega: NDArray, M: NDArray, names: list[str],
                       families: list[str]) -> tuple[NDArray, list[str]]:
    """Coupled families' modes, each labelled by the family holding the largest share of its kinetic
    energy (``phi_f' M_ff phi_f`` over the family's coordinates); the two modes of a degenerate pair
    (equal frequencies to 1e-8) are first turned within the pair so that each lies most in one family."""
    from ..structure.frame3d import family_of

    fam = np.array([family_of(n.removeprefix("beam.").rstrip("0123456789")) for n in names])
    masks = {f: fam == f for f in families}

    def share(v: NDArray, f: str) -> float:
        m = masks[f]
        return float(v[m] @ M[np.ix_(m, m)] @ v[m])

    shapes = shapes.copy()
    j = 0
    while j < len(omega) - 1:
        if abs(omega[j + 1] - omega[j]) <= 1e-8 * max(omega[j + 1], 1e-300):
            pair = shapes[:, [j, j + 1]]
            f = max(families, key=lambda g: share(pair[:, 0], g) + share(pair[:, 1], g))
            m = masks[f]
            A = pair[m].T @ M[np.ix_(m, m)] @ pair[m]
            _, rot = np.linalg.eigh(0.5 * (A + A.T))
            shapes[:, [j, j + 1]] = pair @ rot[:, ::-1]  # the mode most in family f first
            j += 2
        else:
            j += 1
    labels = [max(families, key=lambda g: share(shapes[:, c], g)) for c in range(shapes.shape[1])]
    return shapes, labels


def _add_drives(new, lab: str, Ma: NDArray, C: NDArray, drives: list, drive_names: list[str]) -> None:
    """Each motor drive of actuator ``lab`` into its mass block ``Ma`` and the damping ``C`` (in
    place), and onto the lists of drives and their names: the rotor inertia (kinetic energy
    1/2 J_r omega^2) and the back-emf damping along the shaft speed row, the same for every motor,
    planar or spatial."""
    for d in new:
        w = np.outer(d.shaft_speed, d.shaft_speed)
        Ma += d.motor.rotor_inertia * w
        C += d.motor.damping * w
        drives.append(d)
        drive_names.append(f"{lab}.{d.name}")


def _labels(actuators: Sequence[Actuator]) -> list[str]:
    seen: Counter[str] = Counter()
    out = []
    for a in actuators:
        seen[a.kind] += 1
        out.append(f"{a.kind}[{seen[a.kind]}]")
    return out


def check_placement(beam: Beam, actuators: Sequence[Actuator], boundary: str = "clamped") -> dict[int, Actuator]:
    """Every fit and clash check of :func:`assemble`, without building any matrix.

    Raises ``ValueError`` naming the field (``proof_mass.node: ...``); returns the
    actuators that carry the beam, by node.
    """
    if boundary not in ("clamped", "free"):
        raise ValueError(f"boundary: must be 'clamped' or 'free', got {boundary!r}")
    for a in actuators:
        if not isinstance(a, Actuator):
            raise TypeError(f"actuators: expected Actuator instances, got {type(a).__name__}")
        a.check_fits(beam)
    carriers: dict[int, Actuator] = {}
    for a in actuators:
        k = a.carries_beam_from(beam)
        if k is None:
            continue
        if not 0 <= k < beam.n_elements:
            raise ValueError(f"{a.kind}.node: a bay carrying the beam must sit at a node in [0, {beam.n_elements - 1}], got {k}")
        if k == 0 and boundary == "free":
            raise ValueError(f"{a.kind}.node: a bay at the root reacts against the ground; a free-floating beam has none")
        if k in carriers:
            raise ValueError(f"{a.kind}.node: node {k} already carries a {carriers[k].kind} (one per node)")
        carriers[k] = a
    taken: dict[tuple[str, int], str] = {}
    for a in actuators:
        if boundary == "clamped" and 0 in a.nodes_on(beam) and a.carries_beam_from(beam) != 0:
            raise ValueError(f"{a.kind}.node: node 0 is clamped to the ground; use 1..{beam.n_elements} (or boundary='free')")
        for node in a.nodes_on(beam):
            key = ("exclusive" if a.exclusive_node else a.kind, node)
            if key in taken:
                raise ValueError(f"{a.kind}.node: node {node} already carries a {taken[key]} (one per node)")
            taken[key] = a.kind
    return carriers


def structural_damping_matrix(M_bb: NDArray[np.float64], K_bb: NDArray[np.float64], ratios=None,
                               rayleigh: tuple[float, float] | None = None) -> NDArray[np.float64]:
    """Structural damping on the beam's coordinates, from its mass and stiffness ``M_bb, K_bb``.

    ``ratios``: a modal damping ratio for every mode (a number), or per mode from the lowest
    (a sequence; the modes past its end take its last value): ``C_s = M Phi diag(2 zeta omega)
    Phi' M`` with ``Phi`` the mass-normalised modes of ``(M_bb, K_bb)``, so each of those modes
    has exactly its ratio. ``rayleigh=(alpha, beta)`` adds ``alpha M_bb + beta K_bb``.
    """
    n = M_bb.shape[0]
    C = np.zeros((n, n))
    if ratios is not None:
        z = np.atleast_1d(np.asarray(ratios, dtype=float))
        if z.ndim != 1 or z.size == 0 or not np.all(np.isfinite(z)) or np.any(z < 0) or np.any(z >= 1):
            raise ValueError(f"structural_damping: modal damping ratios must lie in [0, 1), got {ratios!r}")
        m = normal_modes(M_bb, K_bb)
        k = len(m.omega)
        zeta = np.concatenate([z[:k], np.full(max(k - z.size, 0), z[-1])])
        MP = M_bb @ m.shapes
        C += MP @ np.diag(2.0 * zeta * m.omega) @ MP.T
    if rayleigh is not None:
        alpha, beta = (float(v) for v in rayleigh)
        if not (np.isfinite(alpha) and np.isfinite(beta) and alpha >= 0 and beta >= 0):
            raise ValueError(f"rayleigh: alpha and beta must be finite and >= 0, got {rayleigh!r}")
        C += alpha * M_bb + beta * K_bb
    return 0.5 * (C + C.T)


def assemble(beam: Beam, actuators: Sequence[Actuator] = (), *, boundary: str = "clamped",
             structural_damping=None, rayleigh: tuple[float, float] | None = None) -> Plant:
    """Build the plant of ``beam`` carrying ``actuators``.

    Parameters
    ----------
    beam : Beam
    actuators : sequence of Actuator
        Any number and mix. An actuator that carries the beam (a truss bay) makes
        the elements above its node hang on its plate.
    boundary : {"clamped", "free"}
        ``"clamped"``: node 0 fixed to the ground (or to a root bay's plate).
        ``"free"``: a free-floating beam; node 0's displacement, slope and the
        beam's axial translation are coordinates (``beam.y0, beam.beta0,
        beam.axial``). Its rigid-body modes cannot be controlled by internal
        actuators: see :func:`flexdamp.plant.deflate_rigid_body`.
    structural_damping : float or sequence of float, optional
        Modal damping ratio(s) of the structure (default none, the study's undamped beam),
        applied to the modes with every actuator coordinate locked (:meth:`Plant.locked_modes`:
        the whole mass on the beam's coordinates), so those modes have exactly these ratios;
        see :func:`structural_damping_matrix`.
    rayleigh : (alpha, beta), optional
        Rayleigh damping ``alpha M + beta K`` on the beam's coordinates (same masses).

    Notes
    -----
    Nothing here knows which actuator kinds exist.
    """
    actuators = tuple(actuators)
    carriers = check_placement(beam, actuators, boundary)
    labels = _labels(actuators)
    label_of = {id(a): lab for a, lab in zip(actuators, labels)}
    first = [a for a in actuators if a.carries_beam_from(beam) == 0]
    names: list[str] = []
    for a in first:
        names += [f"{label_of[id(a)]}.{c}" for c in a.coordinate_names()]
    if boundary == "free":
        names += ["beam.y0", "beam.beta0", "beam.axial"]
    for k in range(1, beam.n_nodes):
        names += [f"beam.y{k}", f"beam.beta{k}"]
    for a in actuators:
        if a not in first:
            names += [f"{label_of[id(a)]}.{c}" for c in a.coordinate_names()]

    kin = Kinematics(beam=beam, coordinates=tuple(names), labels=label_of, carriers=carriers, boundary=boundary)
    E = kin.element_map()
    M_beam = np.zeros((kin.n_q, kin.n_q))
    K = np.zeros((kin.n_q, kin.n_q))
    for e in range(beam.n_elements):
        me, ke = beam.element_matrices(e)
        M_beam += E[e].T @ me @ E[e]
        K += E[e].T @ ke @ E[e]
        axial = kin.element_start(e).axial  # the element translates axially with its segment
        M_beam += beam.element_mass_total(e) * np.outer(axial, axial)
    G = kin.nodal_map()
    mass_parts = {"beam": M_beam}
    frames = {f"beam.node{k}": kin.node(k) for k in range(beam.n_nodes)}

    C = np.zeros((kin.n_q, kin.n_q))
    outputs: dict[str, NDArray[np.float64]] = {}
    drives: list[Drive] = []
    drive_names: list[str] = []
    for a, lab in zip(actuators, labels):
        Ma = np.zeros((kin.n_q, kin.n_q))
        for body in a.bodies(kin):
            Ma += body.mass_matrix()
            frames[f"{lab}.{body.name}"] = body.frame
        extra = a.extra_mass(kin)
        if extra is not None:
            Ma += extra
        _add_drives(a.drives(kin), lab, Ma, C, drives, drive_names)
        mass_parts[lab] = Ma
        outputs.update({f"{lab}.{name}": row for name, row in a.outputs(kin).items()})

    M = sum(mass_parts.values())
    C_s = None
    if structural_damping is not None or rayleigh is not None:
        b = np.array([i for i, c in enumerate(kin.coordinates) if c.startswith("beam.")], dtype=np.intp)
        Mf = 0.5 * (M + M.T)
        C_s = np.zeros((kin.n_q, kin.n_q))
        C_s[np.ix_(b, b)] = structural_damping_matrix(Mf[np.ix_(b, b)], 0.5 * (K + K.T)[np.ix_(b, b)],
                                                      structural_damping, rayleigh)
        C = C + C_s
    S = np.array([d.shaft_speed for d in drives]).reshape(len(drives), kin.n_q)
    F = np.array([d.motor.torque_per_volt * d.shaft_speed for d in drives]).reshape(len(drives), kin.n_q).T
    return Plant(
        beam=beam,
        actuators=actuators,
        labels=tuple(labels),
        coordinates=kin.coordinates,
        M=0.5 * (M + M.T),
        C=0.5 * (C + C.T),
        K=0.5 * (K + K.T),
        F=F,
        shaft_speed=S,
        drive_names=tuple(drive_names),
        motors=tuple(d.motor for d in drives),
        nodal_map=G,
        element_map=E,
        mass_parts=mass_parts,
        frames=frames,
        boundary=boundary,
        outputs=outputs,
        structural_C=C_s,
    )
