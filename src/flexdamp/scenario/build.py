"""Building the engine's objects from a validated scenario: beam, motor, actuators, plant, control settings.

:mod:`flexdamp.scenario.schema` validates a scenario from its data; this module turns a
valid one into :class:`~flexdamp.structure.Beam`, :class:`~flexdamp.actuators.DCMotor`,
actuators and :class:`~flexdamp.plant.Plant` objects, on request. Node checks are the
actuator classes' own and the plant's (:func:`flexdamp.plant.check_placement`), so an
error names the field the same way whether it comes from a scenario file, a sweep or
the command line.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..actuators import Actuator, DCMotor, SpatialActuator, actuator_class, spatial_actuator_class
from ..control import ControlSettings
from ..plant import Plant, assemble, assemble_spatial, check_placement, reduce_below
from ..structure import Beam, Beam3D, SpaceTruss, TrussBeam, TrussBeam3D
from .params import ScenarioError

if TYPE_CHECKING:  # pragma: no cover
    from .schema import Scenario

__all__ = ["ScenarioBuilder"]


class ScenarioBuilder:
    """The objects of one validated :class:`~flexdamp.scenario.Scenario`.

    Parameters
    ----------
    scenario : Scenario

    Examples
    --------
    >>> from flexdamp.scenario import load_scenario
    >>> plant = ScenarioBuilder(load_scenario()).plant("proof_mass")  # the study's nodes 2, 3, 4
    """

    def __init__(self, scenario: "Scenario") -> None:
        self.scenario = scenario

    @property
    def boundary(self) -> str:
        """``"clamped"`` or ``"free"`` (``beam.boundary``)."""
        return self.scenario.beam_params.boundary.value

    def beam(self) -> Beam:
        """The :class:`~flexdamp.structure.Beam` (m, N m^2, kg/m)."""
        b = self.scenario.beam_params
        as_arg = lambda v: tuple(v) if isinstance(v, list) else v  # noqa: E731
        return Beam(b.length.value, as_arg(b.EI.value), as_arg(b.mass_per_length.value), b.n_elements.value)

    @property
    def truss_model(self) -> bool:
        """Whether the structure is the bar-by-bar truss (``structure.model = "truss"``)."""
        return self.scenario.structure.truss

    def truss(self) -> SpaceTruss:
        """The :class:`~flexdamp.structure.SpaceTruss` of ``[structure]`` (its zeros derived from ``[beam]``:
        see :data:`~.params.TRUSS_DEFAULTS`). ``ScenarioError`` naming the field when it cannot be built."""
        b, s = self.scenario.beam_params, self.scenario.structure
        for name in ("EI", "mass_per_length"):
            if isinstance(getattr(b, name).value, list) and len(set(getattr(b, name).value)) > 1:
                raise ScenarioError(f"beam.{name}: structure.model = \"truss\" needs one value (a uniform truss)")
        one = lambda v: float(v[0] if isinstance(v, list) else v)  # noqa: E731
        EI, rho = one(b.EI.value), one(b.mass_per_length.value)
        R, n = s.truss_radius.value, s.truss_bays.value
        h = b.length.value / n
        EA_l = s.longeron_EA.value or 2.0 * EI / (3.0 * R**2)
        EA = {"longeron": EA_l, "batten": s.batten_EA.value or EA_l, "diagonal": s.diagonal_EA.value or EA_l}
        rho_m = {k: v / s.member_specific_modulus.value for k, v in EA.items()}
        lengths = {"longeron": h, "batten": np.sqrt(3) * R, "diagonal": float(np.hypot(h, np.sqrt(3) * R))}
        members = 3 * sum(rho_m[k] * lengths[k] for k in EA)  # kg per bay
        joint = s.joint_mass.value
        if joint == 0:
            joint = (rho * h - members) / 3.0
            if joint <= 0:
                raise ScenarioError(f"structure.joint_mass: the members alone weigh {members:.4g} kg a bay, more than "
                                    f"beam.mass_per_length x bay height = {rho * h:.4g} kg; raise "
                                    "structure.member_specific_modulus or give joint_mass")
        try:
            return SpaceTruss(n, h, R, EA["longeron"], EA["batten"], EA["diagonal"], rho_m["longeron"],
                              rho_m["batten"], rho_m["diagonal"], joint, s.diagonal_pattern.value)
        except ValueError as exc:
            raise ScenarioError(f"structure.{exc}") from None

    def structure(self) -> Beam | TrussBeam:
        """The planar structure: the :meth:`beam`, or the truss in the x-y plane (:class:`~flexdamp.structure.TrussBeam`)."""
        return TrussBeam(self.truss()) if self.truss_model else self.beam()

    def structure_node(self, node: int) -> int:
        """The structure's node of beam node ``node`` (of ``beam.n_elements``): itself on the beam; on the
        truss the nearest bay level, ``floor(node x truss_bays / n_elements + 1/2)`` (so the study's node 3
        of 4, 3L/4 = 15.12 m, mid-bay on 18 bays, is level 14 at 15.68 m)."""
        if not self.truss_model or isinstance(node, bool) or not isinstance(node, (int, np.integer)):
            return node
        n_el, bays = self.scenario.beam_params.n_elements.value, self.scenario.structure.truss_bays.value
        return int(np.floor(node * bays / n_el + 0.5))

    def structural_damping(self) -> float | list[float] | None:
        """``beam.damping_ratio`` for :func:`~flexdamp.plant.assemble`; ``None`` when all zero (the study's
        undamped beam, assembled exactly as before the field existed)."""
        z = self.scenario.beam_params.damping_ratio.value
        values = z if isinstance(z, list) else [z]
        return None if all(v == 0 for v in values) else (list(map(float, z)) if isinstance(z, list) else float(z))

    def motor(self, V_max: float | None = None) -> DCMotor:
        """The DC motor; ``V_max`` (V) overrides the scenario's, ``inf`` for no limit."""
        m = self.scenario.motor_params
        vmax = m.V_max.value if V_max is None else V_max
        return DCMotor(m.K_T.value, m.K_B.value, m.R_a.value, m.rotor_inertia.value,
                       None if math.isinf(vmax) else float(vmax))

    def actuators(self, kind: str, nodes: list[int] | None = None, *, where: str = "nodes",
                  V_max: float | None = None, beam: Beam | None = None) -> list[Actuator]:
        """The actuators of type ``kind`` on ``nodes``, checked against the beam (no plant is assembled).

        ``nodes=None`` takes the nodes of the study case of that type, else the
        class's own placement (e.g. the tip, the root). Types without a ``node``
        field take no nodes. Raises :class:`ScenarioError` naming ``where`` on bad nodes.
        """
        try:
            cls = actuator_class(kind)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        beam = beam if beam is not None else self.structure()
        if nodes is None:
            nodes = next((c.nodes for c in self.scenario.study.cases if c.actuator == kind), None)
        if nodes and isinstance(beam, TrussBeam):
            nodes = [self.structure_node(k) for k in nodes]
        rule = cls.node_rule()
        if rule == "none" and nodes:
            raise ScenarioError(f"{where}: {kind} sits at a fixed place on the beam and takes no nodes (got {nodes})")
        if rule == "required" and not nodes:
            raise ScenarioError(f"{where}: {kind} needs one or more beam nodes in [1, {beam.n_elements}]")
        motor = self.motor(V_max)
        values = self.scenario.actuator_values(kind)
        try:
            units = [cls(motor=motor, **values)] if not nodes else [cls(node=n, motor=motor, **values) for n in nodes]
            check_placement(beam, units, self.boundary)
        except ValueError as exc:
            msg = str(exc)
            if ".node:" in msg.split(" ", 1)[0]:  # "proof_mass.node: ..." is the caller's field
                msg = f"{where}: {msg.split(': ', 1)[1]}"
            raise ScenarioError(msg) from None
        return units

    def plant(self, kind: str, nodes: list[int] | None = None, *, where: str = "nodes",
              V_max: float | None = None) -> Plant:
        """The plant of the beam carrying :meth:`actuators` (the scenario's boundary; not deflated)."""
        beam = self.structure()
        plant = assemble(beam, self.actuators(kind, nodes, where=where, V_max=V_max, beam=beam),
                         boundary=self.boundary, structural_damping=self.structural_damping())
        _check_matrices(plant)
        return self.modal_reduction(plant)

    def modal_reduction(self, plant: Plant, needed: int | None = None) -> Plant:
        """``plant`` itself, or on the truss with ``structure.truss_modal_cutoff > 0`` its reduction to the
        locked modes below the cut-off, every actuator coordinate kept (:func:`~flexdamp.plant.reduce_below`).
        A 3-D plant is reduced after its unreached motions are dropped (the study's ``_case_plant``).
        ``needed``: the modes the initial conditions start (default the planar ``all``'s, ``2 n_elements``);
        a cut-off keeping fewer is a field error."""
        cutoff = self.scenario.structure.truss_modal_cutoff.value
        if not (self.truss_model and cutoff > 0):
            return plant
        if plant.boundary != "clamped":
            raise ScenarioError("structure.truss_modal_cutoff: the modal reduction needs a clamped truss "
                                "(beam.boundary = \"clamped\"); set it to 0 on a free one")
        reduced = reduce_below(plant, cutoff)
        needed = 2 * self.scenario.beam_params.n_elements.value if needed is None else needed
        if reduced.n_modes < min(needed, len(plant.beam_coordinates)):
            omega = plant.locked_modes().omega
            f = omega[min(needed, len(omega)) - 1] / (2 * np.pi)
            raise ScenarioError(f"structure.truss_modal_cutoff: {cutoff:g} Hz keeps {reduced.n_modes} modes, the "
                                f"initial conditions start {needed} (up to {f:.4g} Hz); raise it above that or set 0")
        return reduced

    def beam3d(self) -> Beam3D | TrussBeam3D:
        """The :class:`~flexdamp.structure.Beam3D`: ``[beam]`` in both bending planes (``EI_z`` if set)
        and ``[structure]``'s axial and torsional constants; on the truss, the truss between rigid plates
        at its levels (:class:`~flexdamp.structure.TrussBeam3D`)."""
        if self.truss_model:
            return TrussBeam3D(self.truss())
        b, s = self.scenario.beam_params, self.scenario.structure
        as_arg = lambda v: tuple(v) if isinstance(v, list) else v  # noqa: E731
        EI_z = s.EI_z.value or None
        return Beam3D(b.length.value, as_arg(b.EI.value), as_arg(b.mass_per_length.value), s.EA.value, s.GJ.value,
                      s.polar_inertia.value, EI_z, b.n_elements.value)

    def spatial_actuators(self, kind: str, nodes: list[int], axes: str, *, spin_rate: float = 0.0,
                          spin_axes: str = "x") -> list[SpatialActuator]:
        """3-D units of ``kind`` (e.g. ``"proof_mass_3d"``, ``"spatial_truss"``), one per node and axis (one per
        node for a type without an axis, the truss bays), with the planar sibling's scenario parameters
        (:attr:`~flexdamp.actuators.SpatialActuator.planar_kind`: ``[proof_mass]``, ``[planar_truss]``, ...);
        wheels about ``spin_axes`` spin at ``spin_rate`` (rad/s)."""
        cls = spatial_actuator_class(kind)
        values = self.scenario.actuator_values(cls.planar_kind)
        motor = self.motor()
        out = []
        for n in (self.structure_node(k) for k in nodes):
            for a in (axes if cls.takes_axis() else [None]):
                extra = {} if a is None else {"axis": a}
                if spin_rate and a is not None and a in spin_axes:
                    extra["spin_rate"] = spin_rate
                out.append(cls(node=n, motor=motor, **values, **extra))
        return out

    def spatial_plant(self, units: list[SpatialActuator]) -> Plant:
        """The 3-D plant of :meth:`beam3d` carrying ``units`` (the scenario's boundary and damping)."""
        plant = assemble_spatial(self.beam3d(), units, boundary=self.boundary,
                                 structural_damping=self.structural_damping())
        _check_matrices(plant)
        return plant

    def control_settings(self) -> ControlSettings:
        """The ``[control]`` weights for a :class:`flexdamp.control.Controller`."""
        c = self.scenario.control
        return ControlSettings(c.Q.value, c.R.value, c.energy_weight.value, c.stroke_weight.value)


def _check_matrices(plant: Plant) -> None:
    """A field error when the plant's matrices overflowed (values far apart in magnitude)."""
    import numpy as np

    from ..control import PlantScaleError
    from ..control.lqr import check_scale

    with np.errstate(all="ignore"):
        for what, X, field in (("stiffness", plant.K, "beam.EI"), ("mass", plant.M, "beam.mass_per_length"),
                               ("damping", plant.C, "motor.K_T"), ("input", plant.F, "motor.K_T")):
            if not np.all(np.isfinite(X)):
                raise ScenarioError(f"{field}: gives a non-finite {what} matrix (overflow); use values of less "
                                    "extreme magnitude")
        A, B, n = plant.A, plant.B, plant.n_q
        for field, why, X in (("beam", "beam.EI against beam.mass_per_length", A[n:, :n]),
                              ("motor", "the back-emf damping K_T K_B / R_a against the masses", A[n:, n:]),
                              ("motor", "the torque per volt K_T / R_a against the masses", B)):
            try:
                check_scale(**{"the plant's state matrix A" if X is not B else "the plant's input matrix B": X})
            except PlantScaleError as exc:
                raise ScenarioError(f"{field}: {exc} ({why})") from None
