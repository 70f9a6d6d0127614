"""Scenario files: the study's parameters with provenance, validated, overridable.

The default scenario (``flexdamp/data/default.toml``) holds the study's
parameters. :func:`load_scenario` overlays a user file on it (any subset) and
validates the result. Actuator sections are named after the registered
actuator types (:attr:`flexdamp.actuators.Actuator.registry`) and their keys are
the actuator classes' dataclass fields, so a new actuator type needs no change
here: its parameters default to the class's own defaults.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import tomllib
import typing
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

from pydantic import (
    AfterValidator, BaseModel, ConfigDict, Field, StrictInt, StrictStr, ValidationError, field_validator, model_validator,
)

from ..actuators import Actuator, DCMotor, actuator_class
from ..control import check_controller
from ..plant import parse_modes
from ..simulate import DISTURBANCE_KINDS, INTEGRATORS
from ..simulate.api import check_output_grid
from ..structure import Beam
from .build import ScenarioBuilder
from .params import (
    SPATIAL_DEFAULTS, TRUSS_DEFAULTS, BayCount, DampingRatio, Dimensions, ElementCount, Finite, Fraction, NonNegative, OptionalPositive, Param,
    Positive, PositiveOrInf, PositiveOrList, ScenarioError, SpinRates, Text, deep_merge, in_range, one_line,
)

if TYPE_CHECKING:  # pandas is imported where a table is made: it costs 0.2 s at start-up
    import pandas as pd

__all__ = ["Scenario", "CaseSpec", "load_scenario", "read_toml", "default_scenario_path", "actuator_fields",
           "scenario_from_dict", "DT_OPTION", "dt_options", "method_options", "allowed_keys"]

_INITIAL = re.compile(r"^(all|(mode)?\d+(\s*,\s*(mode)?\d+)*)$")


BOUNDARIES = ("clamped", "free")


def OneOf(allowed: tuple[str, ...]):  # noqa: N802 - used as a type
    """A text parameter restricted to ``allowed`` values."""

    def check(p: Param) -> Param:
        if p.value not in allowed:
            raise ValueError(f"must be one of {', '.join(allowed)} (got {p.value!r})")
        return p

    return Annotated[Text, AfterValidator(check)]


#: The option a scenario's (or the command line's) ``dt`` sets, per method: the exact
#: engine's switch-detection step, RK2's fixed step. Radau has no step.
DT_OPTION = {"exact": "switch_step", "rk2": "step"}


def dt_options(method: str, dt: float | None, field: str = "simulation.dt") -> dict[str, float]:
    """The options of ``simulate(method=method)`` that a step ``dt`` (s) sets: ``{}`` when
    ``dt`` is ``None``; ``ScenarioError`` naming ``field`` for a method without a step."""
    if dt is None:
        return {}
    if method not in DT_OPTION:
        raise ScenarioError(f"{field}: the {method} integrator has no step (dt is used by "
                            f"{' and '.join(DT_OPTION)}); leave it out")
    return {DT_OPTION[method]: dt}


def method_options(method: str, dt: float | None, field: str = "simulation.dt") -> dict[str, float]:
    """:func:`dt_options`, checked the way ``simulate(method=method)`` will check them (a required
    step, its range), so that a run cannot fail on its options: ``ScenarioError`` naming ``field``."""
    from ..simulate import make_options

    options = dt_options(method, dt, field)
    try:
        make_options(method, options)
    except ValueError as exc:
        msg, prefix = str(exc), f"options.{DT_OPTION.get(method)}: "
        if not msg.startswith(prefix):
            raise ScenarioError(f"{field}: {msg}") from None
        if dt is None:
            raise ScenarioError(f"{field}: required by the {method} integrator (its fixed step): give a finite "
                                "number > 0 s, e.g. 5e-05") from None
        raise ScenarioError(f"{field}: {msg[len(prefix):]}") from None
    return options


def _controller(p: Param) -> Param:
    check_controller(p.value, field="")  # the registry's names and message; pydantic adds the path
    return p


ControllerName = Annotated[Text, AfterValidator(_controller)]
BoundaryName = OneOf(BOUNDARIES)
IntegratorName = OneOf(INTEGRATORS)


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid")


class MetaSection(_Section):
    name: str = "scenario"
    description: str = ""


#: ``[structure]`` constants of the 3-D beam that the truss derives itself (unused with ``model = "truss"``)
_BEAM3D_ONLY = ("EA", "GJ", "polar_inertia", "EI_z")

#: Effects beyond the study, at their "off" value: the parameter table lists them only when set,
#: so the study's tables stay what they were.
_OFF_BY_DEFAULT = {("beam", "damping_ratio", 0.0)}


class BeamSection(_Section):
    """Uniform (or per-element) clamped-free beam."""

    length: Positive
    EI: PositiveOrList
    mass_per_length: PositiveOrList
    n_elements: ElementCount
    boundary: BoundaryName = Param(value="clamped", source="study", note="clamped-free; 'free' = free-floating (Sec. 7.4)")
    damping_ratio: DampingRatio = Param(value=0.0, unit="", source="assumed",
                                        note="modal structural damping ratio (one, or per mode from the lowest; "
                                             "the rest take the last); 0 = undamped, as in the study; "
                                             "real truss-beams about 0.01-0.02")


    @model_validator(mode="after")
    def _per_element_lengths(self) -> "BeamSection":
        n = self.n_elements.value
        for name in ("EI", "mass_per_length"):
            v = getattr(self, name).value
            if isinstance(v, list) and len(v) not in (1, n):
                raise ValueError(f"beam.{name}: expected one value or n_elements = {n} values (got {len(v)})")
        return self


class StructureSection(_Section):
    """The structural model: the study's planar beam, or the 3-D frame beam and its extra constants
    (defaults and provenance: :data:`~.params.SPATIAL_DEFAULTS`; used only with ``dimensions = 3``), and the
    bar-by-bar truss in place of either beam (``model = "truss"``, :data:`~.params.TRUSS_DEFAULTS`)."""

    dimensions: Dimensions = SPATIAL_DEFAULTS["dimensions"]
    EA: Positive = SPATIAL_DEFAULTS["EA"]
    GJ: Positive = SPATIAL_DEFAULTS["GJ"]
    polar_inertia: Positive = SPATIAL_DEFAULTS["polar_inertia"]
    EI_z: NonNegative = SPATIAL_DEFAULTS["EI_z"]
    spin_rate: Finite = SPATIAL_DEFAULTS["spin_rate"]
    spin_rates: SpinRates = SPATIAL_DEFAULTS["spin_rates"]
    model: OneOf(("beam", "truss")) = TRUSS_DEFAULTS["model"]
    truss_bays: BayCount = TRUSS_DEFAULTS["truss_bays"]
    truss_radius: Positive = TRUSS_DEFAULTS["truss_radius"]
    longeron_EA: NonNegative = TRUSS_DEFAULTS["longeron_EA"]
    batten_EA: NonNegative = TRUSS_DEFAULTS["batten_EA"]
    diagonal_EA: NonNegative = TRUSS_DEFAULTS["diagonal_EA"]
    member_specific_modulus: Positive = TRUSS_DEFAULTS["member_specific_modulus"]
    joint_mass: NonNegative = TRUSS_DEFAULTS["joint_mass"]
    diagonal_pattern: OneOf(("alternating", "helical")) = TRUSS_DEFAULTS["diagonal_pattern"]
    truss_modal_cutoff: NonNegative = TRUSS_DEFAULTS["truss_modal_cutoff"]

    @property
    def truss(self) -> bool:
        return self.model.value == "truss"


class MotorSection(_Section):
    """The DC motor shared by every actuator (all motors identical, Sec. 5.1)."""

    K_T: Positive
    K_B: Positive
    R_a: Positive
    rotor_inertia: NonNegative
    V_max: PositiveOrInf




#: ``[hardware]`` fields and the value at which each is off (the study's ideal actuators).
HARDWARE_OFF = {"current_limit": math.inf, "stroke_limit": math.inf, "slew_rate": math.inf, "inductance": 0.0}
#: Settings that only mean something with their effect on (listed with it).
_HARDWARE_SETTINGS = {"stop_stiffness": "stroke_limit", "stop_damping_ratio": "stroke_limit", "slew_tau": "slew_rate"}


class HardwareSection(_Section):
    """The actuators as built (:class:`flexdamp.simulate.Hardware`); every effect off by default,
    as in the study. Only the general-purpose integrators (``radau``, ``rk2``) model them."""

    current_limit: PositiveOrInf = Param(value=math.inf, unit="A", source="assumed",
                                         note="amplifier current limit per motor; inf = none (the study's)")
    stroke_limit: PositiveOrInf = Param(value=math.inf, unit="m", source="assumed",
                                        note="proof-mass travel from centre to its end stops; inf = none")
    stop_stiffness: Positive = Param(value=1e8, unit="N/m", source="assumed",
                                     note="end-stop contact stiffness (penalty spring-damper): 0.2 mm under the "
                                          "motor's 23 kN stall thrust")
    stop_damping_ratio: Fraction = Param(value=0.5, unit="", source="assumed",
                                         note="of the stop against the coordinate's mass; restitution 0.16")
    slew_rate: PositiveOrInf = Param(value=math.inf, unit="V/s", source="assumed",
                                     note="amplifier voltage slew-rate limit; inf = none")
    slew_tau: Positive = Param(value=1e-6, unit="s", source="assumed",
                               note="amplifier tracking time constant under the slew limit (1/75 of the motor pole)")
    inductance: NonNegative = Param(value=0.0, unit="H", source="assumed",
                                    note="armature inductance L_a (a current state per motor); 0 = none (the study's)")

    @field_validator("stop_stiffness", "slew_tau")
    @classmethod
    def _bounded(cls, p: Param, info) -> Param:
        top, unit = {"stop_stiffness": (1e12, "N/m"), "slew_tau": (1e-2, "s")}[info.field_name]
        if p.value > top:
            raise ValueError(f"must be at most {top:g} {unit} (got {p.value:g}; stiffer stops or slower "
                             "amplifiers than this are outside what the integrators resolve)")
        return p

    @property
    def active(self) -> bool:
        return any(getattr(self, k).value != off for k, off in HARDWARE_OFF.items())

    def listed(self, name: str) -> bool:
        """Whether the parameter table shows ``name``: an effect that is on, or a setting of one."""
        if name in HARDWARE_OFF:
            return getattr(self, name).value != HARDWARE_OFF[name]
        return self.listed(_HARDWARE_SETTINGS[name])

    def hardware(self):
        """The :class:`flexdamp.simulate.Hardware` of the section (``None`` with every effect off)."""
        from ..simulate import Hardware

        if not self.active:
            return None
        v = {k: getattr(self, k).value for k in type(self).model_fields}
        for k, off in HARDWARE_OFF.items():
            if v[k] == off:
                v[k] = None
        return Hardware(**v)


#: The ``[disturbance]`` kind that is off (the study's free decays).
DISTURBANCE_OFF = "none"
#: The unit of ``disturbance.amplitude`` by kind and load.
DISTURBANCE_UNITS = {("impulse", "force"): "N s", ("step", "force"): "N", ("noise", "force"): "N",
                     ("impulse", "moment"): "N m s", ("step", "moment"): "N m", ("noise", "moment"): "N m"}


def _node_or_tip(p: Param) -> Param:
    v = p.value
    if not (v == "tip" or (isinstance(v, int) and not isinstance(v, bool) and v >= 0)):
        raise ValueError(f"must be a beam node (an integer >= 0, 0 = the root) or \"tip\" (got {v!r})")
    return p


def _seed(p: Param) -> Param:
    if not (isinstance(p.value, int) and not isinstance(p.value, bool) and 0 <= p.value < 2**63):
        raise ValueError(f"must be an integer in [0, 2^63) (got {p.value!r})")
    return p


def _number(p: Param) -> Param:
    if isinstance(p.value, bool) or not isinstance(p.value, (int, float)):
        raise ValueError(f"must be a number (got {p.value!r})")
    return p


class DisturbanceSection(_Section):
    """An external load during a run (:class:`flexdamp.simulate.Disturbance`), read by
    ``flexdamp simulate`` (its ``--disturbance*`` options override it field by field); off by
    default (``kind = "none"``): the study's runs are free decays from their initial conditions.
    The amplitude's unit follows the kind and load (:data:`DISTURBANCE_UNITS`); the ranges are
    :class:`~flexdamp.simulate.Disturbance`'s, and the node is checked against the beam."""

    kind: OneOf((DISTURBANCE_OFF,) + DISTURBANCE_KINDS) = Param(
        value=DISTURBANCE_OFF, source="assumed",
        note="impulse (I delta(t)), step (constant from t = 0) or noise (band-limited white); none = no "
             "disturbance (the study's free decays)")
    node: Annotated[Param, AfterValidator(_node_or_tip)] = Param(
        value="tip", source="assumed", note="beam node of the load (0 = the root), or tip (the last node)")
    load: OneOf(("force", "moment")) = Param(
        value="force", source="assumed", note="force: lateral, in the plane of bending; moment: about the "
                                              "bending axis; the amplitude's sign is the direction")
    amplitude: Annotated[Param, AfterValidator(_number)] = Param(
        value=1.0, unit="", source="assumed", note="impulse: N s (N m s); step: N (N m); noise: standard deviation "
                                                  "N (N m) of each held value")
    bandwidth: Positive = Param(value=50.0, unit="Hz", source="assumed",
                                note="noise: flat band; each value held 1 / (2 bandwidth) s")
    seed: Annotated[Param, AfterValidator(_seed)] = Param(value=0, source="assumed",
                                                          note="noise: the seed of its values")

    @model_validator(mode="after")
    def _the_disturbance_checks(self) -> "DisturbanceSection":
        # the ranges are Disturbance's own (one definition); with kind none they are checked as a step's
        from ..simulate import Disturbance

        kind = self.kind.value if self.active else "step"
        for name, unit in (("amplitude", DISTURBANCE_UNITS[(kind, self.load.value)]), ("bandwidth", "Hz")):
            p = getattr(self, name)
            if p.unit not in ("", unit):  # a bare value has no unit: it is given the field's
                what = f"an {kind} {self.load.value}" if kind == "impulse" else f"a {kind} {self.load.value}"
                raise ValueError(f"disturbance.{name}: the unit of {what if name == 'amplitude' else 'a band'} is "
                                 f"{unit} (got {p.unit!r}; no unit conversion is done)")
            object.__setattr__(self, name, p.model_copy(update={"unit": unit}))
        try:
            Disturbance(kind, self.node.value, self.load.value, self.amplitude.value, self.bandwidth.value,
                        self.seed.value)
        except ValueError as exc:
            msg = str(exc)
            raise ValueError(msg if msg.startswith("disturbance.") else f"disturbance.kind: {msg.split(': ', 1)[1]}")
        return self

    @property
    def active(self) -> bool:
        return self.kind.value != DISTURBANCE_OFF

    def listed(self, name: str) -> bool:
        """Whether the parameter table shows ``name``: the section's fields when it is on (the noise's
        band and seed with a noise only)."""
        return self.active and (name not in ("bandwidth", "seed") or self.kind.value == "noise")

    def disturbance(self):
        """The :class:`flexdamp.simulate.Disturbance` of the section (``None`` when off)."""
        from ..simulate import Disturbance

        if not self.active:
            return None
        return Disturbance(self.kind.value, self.node.value, self.load.value, self.amplitude.value,
                           self.bandwidth.value, self.seed.value)


class ControlSection(_Section):
    """LQR weights (scalars times identity) and the controller.

    ``controller = "lqr"`` is the study's diagonal LQR; ``"energy_lqr"`` minimises
    mechanical energy plus copper loss (Sec. 7.2) with ``energy_weight`` on the
    copper loss and ``stroke_weight`` on the actuator coordinates. ``J`` is always
    reported with ``Q`` and ``R``, so the two controllers compare on one index.
    """

    Q: Positive
    R: Positive
    controller: ControllerName = Param(value="lqr", source="assumed", note="the study's diagonal LQR")
    energy_weight: Fraction = Param(value=0.5, source="assumed", note="energy_lqr: 0.5 = Eq. 7.2's T + V + P")
    stroke_weight: NonNegative = Param(value=1.0, unit="J/m^2", source="assumed",
                                       note="energy_lqr: keeps actuator coordinates detectable")

    @model_validator(mode="after")
    def _weights_the_riccati_solve_resolves(self) -> "ControlSection":
        # Only Q/R shapes the gain. Outside [Q_OVER_R_MIN, Q_OVER_R_MAX] the study's plants fail the
        # Riccati residual or stability checks (reaction_wheel at 1e-6 and 1e16, all three at 1e-12 and 1e20),
        # which surfaced as "control: ... Riccati solve failed" instead of naming the weight
        q, r = self.Q.value, self.R.value
        for name, v in (("Q", q), ("R", r)):
            if v > MAX_WEIGHT:
                raise ValueError(f"control.{name}: must be at most {MAX_WEIGHT:.0e} (the largest matrix entry an "
                                 f"LQR design resolves in double precision; got {v:g})")
        ratio = q / r
        if not Q_OVER_R_MIN <= ratio <= Q_OVER_R_MAX:
            import math
            name = "Q" if abs(math.log10(q)) >= abs(math.log10(r)) else "R"
            raise ValueError(f"control.{name}: Q/R = {ratio:.3g} is outside [{Q_OVER_R_MIN:.0e}, {Q_OVER_R_MAX:.0e}], "
                             "the range where the Riccati solve is trustworthy on the study's plants "
                             f"(Q = {q:g}, R = {r:g}; the study's Q/R is 1e4)")
        return self



#: Weights an LQR design resolves (see ``flexdamp.control.lqr.MAX_ENTRY``) and the trusted range of Q/R.
MAX_WEIGHT = 1e30
Q_OVER_R_MIN, Q_OVER_R_MAX = 1e-4, 1e12


class InitialSection(_Section):
    """Strain energy per mode (J). Capped in :meth:`Scenario._check_actuators_and_cases` at
    ``1.5 EI / L`` (stiffest EI): the energy of a static tip deflection equal to the beam's
    length (cantilever tip stiffness ``3 EI / L^3``), past which the small-deflection beam
    model means nothing (1e100 J did not finish: ``simulate`` still ran after 120 s)."""

    single_mode_energy: Positive
    per_mode_energy: Positive


class SimulationSection(_Section):
    integrator: IntegratorName
    t_max: Positive
    energy_tol: Fraction
    out_dt: Positive
    dt: OptionalPositive = None

    @field_validator("dt", mode="before")
    @classmethod
    def _dt_in_seconds(cls, v: Any) -> Any:
        # not in the default file (it has no default), so a user's dt gets its unit here, as out_dt has it there
        if v is None:
            return v
        table = dict(v) if isinstance(v, dict) else {"value": v}
        if table.setdefault("unit", "s") != "s":
            raise ValueError(f"unit must be 's' (got {table['unit']!r}); values are not converted")
        return table

    @model_validator(mode="after")
    def _dt_has_a_meaning(self) -> "SimulationSection":
        method_options(self.integrator.value, self.dt.value if self.dt is not None else None)
        if self.dt is not None and self.dt.value > self.t_max.value:
            raise ValueError(f"simulation.dt: must be at most simulation.t_max = {self.t_max.value:g} s "
                             f"(got {self.dt.value:g})")
        try:
            check_output_grid(self.t_max.value, self.out_dt.value)
        except ValueError as exc:
            raise ValueError(f"simulation.{exc}") from None
        return self



class CaseSpec(_Section):
    """One actuator system of the study: a type and the beam nodes its units sit on."""

    actuator: StrictStr
    nodes: list[StrictInt] | None = None
    source: str = "user"
    note: str = ""

    @field_validator("actuator")
    @classmethod
    def _known(cls, kind: str) -> str:
        if kind not in Actuator.registry:
            raise ValueError(f"unknown actuator {kind!r}; available: {', '.join(sorted(Actuator.registry))}")
        return kind

    @property
    def label(self) -> str:
        return self.actuator if not self.nodes else f"{self.actuator}@{','.join(map(str, self.nodes))}"


class StudySection(_Section):
    initials: list[StrictStr] = Field(default_factory=lambda: ["mode1", "mode2", "mode3", "all"])
    cases: list[CaseSpec] = Field(default_factory=list)

    @field_validator("cases")
    @classmethod
    def _one_case_per_type(cls, cases: list[CaseSpec]) -> list[CaseSpec]:
        # Table 1, the findings and the figures have one row per actuator type: a second case of a
        # type was run by compare but silently dropped by study, so it is refused
        first: dict[str, int] = {}
        for i, c in enumerate(cases):
            if c.actuator in first:
                raise ValueError(f"study.cases[{i}].actuator: {c.actuator} already has a case "
                                 f"(study.cases[{first[c.actuator]}]); one case per actuator type (Table 1 has one "
                                 "row per type); compare other placements with flexdamp place or a sweep")
            first[c.actuator] = i
        return cases

    @field_validator("initials")
    @classmethod
    def _initial_format(cls, values: list[str]) -> list[str]:
        if not values:
            raise ValueError("study.initials: give at least one initial condition, e.g. [\"mode1\"]")
        for v in values:
            if not _INITIAL.match(v.strip().lower()):
                raise ValueError(f"expected 'all', 'modeN' or a list like '1,3' (got {v!r})")
        return values


def actuator_fields(kind: str) -> dict[str, dataclasses.Field]:
    """Scenario parameters of an actuator type: its dataclass fields except ``node`` and the motor."""
    cls = actuator_class(kind)
    hints = typing.get_type_hints(cls)
    return {
        f.name: f
        for f in dataclasses.fields(cls)
        if f.init and f.name != "node" and hints.get(f.name) is not DCMotor
    }


_SECTIONS = ("meta", "beam", "structure", "motor", "control", "initial", "simulation", "study", "hardware",
             "disturbance")


class Scenario(BaseModel):
    """A validated scenario: its sections and parameters, nothing built.

    Actuator sections of the file are collected into ``actuator_params`` (type ->
    field -> :class:`Param`), completed with the classes' defaults. The engine's
    objects come from :class:`~flexdamp.scenario.build.ScenarioBuilder`;
    :meth:`beam`, :meth:`motor` and :meth:`actuators` are its shortcuts.
    """

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    meta: MetaSection = Field(default_factory=MetaSection)
    # aliased so that ``beam()`` and ``motor()`` can be the builders' shortcuts
    beam_params: BeamSection = Field(alias="beam")
    structure: StructureSection = Field(default_factory=StructureSection)
    motor_params: MotorSection = Field(alias="motor")
    control: ControlSection
    initial: InitialSection
    simulation: SimulationSection
    study: StudySection = Field(default_factory=StudySection)
    hardware: HardwareSection = Field(default_factory=HardwareSection)
    disturbance: DisturbanceSection = Field(default_factory=DisturbanceSection)
    actuator_params: dict[str, dict[str, Param]] = Field(default_factory=dict)

    # ---- validation ------------------------------------------------------
    @model_validator(mode="before")
    @classmethod
    def _collect_actuator_sections(cls, data: Any) -> Any:
        if not isinstance(data, dict) or "actuator_params" in data:
            return data
        data = dict(data)
        params = {k: data.pop(k) for k in list(data) if k in Actuator.registry}
        for kind, section in params.items():
            if not isinstance(section, dict):
                raise ValueError(f"{kind}: must be a table of parameters (got {section!r})")
        data["actuator_params"] = params
        return data

    @model_validator(mode="after")
    def _check_actuators_and_cases(self) -> "Scenario":
        for kind in Actuator.registry:
            self.actuator_params[kind] = _complete(kind, self.actuator_params.get(kind, {}))
        build = ScenarioBuilder(self)
        try:
            beam = build.beam()  # per-element values against the mesh
        except ValueError as exc:
            raise ValueError(f"beam.{exc}") from None
        if self.structure.truss:
            build.truss()  # field errors: uniform EI and mass, members lighter than the beam
            beam = build.structure()
        _check_energies(self)
        if self.hardware.active and self.simulation.integrator.value == "exact":
            raise ValueError("simulation.integrator: the exact engine does not model [hardware] limits "
                             f"({self.hardware.hardware().describe()}); set integrator = \"radau\" (or \"rk2\" "
                             "with a dt)")
        node = self.disturbance.node.value
        if node != "tip" and node > beam.n_elements:
            low = 0 if self.beam_params.boundary.value == "free" else 1  # a clamped root takes no load
            raise ValueError(f"disturbance.node: must be a beam node in [{low}, {beam.n_elements}] or \"tip\" "
                             f"(got {node})")
        n_modes = 2 * beam.n_elements  # the beam modes of every plant on this mesh
        for i, spec in enumerate(self.study.initials):
            _check_initial(spec, n_modes, f"study.initials[{i}]")
        for i, case in enumerate(self.study.cases):
            # the classes' node checks and the plant's clash checks; no plant is assembled
            build.actuators(case.actuator, case.nodes, where=f"study.cases[{i}].nodes", beam=beam)
        return self

    # ---- shortcuts to the builder (many callers) ------------------------
    def beam(self) -> Beam:
        """The :class:`~flexdamp.structure.Beam` (see :meth:`ScenarioBuilder.beam`)."""
        return ScenarioBuilder(self).beam()

    def motor(self, V_max: float | None = None) -> DCMotor:
        """The DC motor (see :meth:`ScenarioBuilder.motor`)."""
        return ScenarioBuilder(self).motor(V_max)

    def actuators(self, kind: str, nodes: list[int] | None = None, *, where: str = "nodes",
                  V_max: float | None = None) -> list[Actuator]:
        """The actuators of ``kind`` on ``nodes``, checked (see :meth:`ScenarioBuilder.actuators`)."""
        return ScenarioBuilder(self).actuators(kind, nodes, where=where, V_max=V_max)

    # ---- the data --------------------------------------------------------
    def actuator_values(self, kind: str) -> dict[str, Any]:
        """Plain parameter values of actuator type ``kind`` (SI units)."""
        actuator_class(kind)
        return {k: p.value for k, p in self.actuator_params[kind].items()}

    def cases(self) -> list[CaseSpec]:
        """The actuator systems to compare: ``study.cases``.

        A file's ``[[study.cases]]`` replace the default's whole (:func:`~.params.deep_merge`), so
        its cases are exactly the file's (``examples/free_floating.toml``'s three, no root truss
        added back). Only the built-in default's list (a scenario that gives no cases) gets one
        default case per registered type it lacks, so that a new actuator type needs no scenario
        change.
        """
        cases = list(self.study.cases)
        if cases != default_cases():
            return cases
        listed = {c.actuator for c in cases}
        n = self.beam_params.n_elements.value
        for kind in sorted(Actuator.registry):
            if kind not in listed:
                nodes = [n] if actuator_class(kind).node_rule() == "required" else None
                cases.append(CaseSpec(actuator=kind, nodes=nodes, source="assumed",
                                      note="not in the scenario: one unit at the class's place or the tip"))
        return cases

    def initial_spec(self, spec: str) -> str:
        """The initial-condition spec a run uses: ``spec``; on the truss (``structure.model = "truss"``),
        ``"all"`` is the beam mesh's modes (``1..2 beam.n_elements``, the study's eight) rather than every
        mode of the truss's levels, so that the two models start from the same energy."""
        if self.structure.truss and spec.strip().lower() == "all":
            return ",".join(str(m) for m in range(1, 2 * self.beam_params.n_elements.value + 1))
        return spec

    def initial_energy(self, spec: str) -> float:
        """Strain energy per mode (J) for an initial-condition spec: single or per-mode."""
        n_modes = 2 * self.beam_params.n_elements.value
        modes = _check_initial(spec, n_modes, "initial")
        return self.initial.single_mode_energy.value if len(modes) == 1 else self.initial.per_mode_energy.value

    def simulation_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of :func:`flexdamp.simulate.simulate` from ``[simulation]``:
        ``method`` is ``integrator``, and ``dt`` goes into that method's ``options``
        (:func:`dt_options`)."""
        s = self.simulation
        method = s.integrator.value
        kw = {"method": method, "options": dt_options(method, s.dt.value if s.dt is not None else None),
              "t_max": s.t_max.value, "energy_tol": s.energy_tol.value, "out_dt": s.out_dt.value}
        if self.hardware.active:  # [hardware]: only when an effect is on, so the study's calls are unchanged
            kw["hardware"] = self.hardware.hardware()
        return kw

    # ---- provenance -----------------------------------------------------
    def provenance(self) -> pd.DataFrame:
        """Every parameter with its value, unit, source and note.

        Returns
        -------
        pandas.DataFrame
            Columns ``parameter, value, unit, source, note``; ``parameter`` is the
            dotted path in the scenario file.
        """
        import pandas as pd

        return pd.DataFrame(self.provenance_rows(), columns=list(PROVENANCE_COLUMNS))

    def provenance_rows(self) -> list[tuple]:
        """:meth:`provenance` as plain ``(parameter, value, unit, source, note)`` tuples (no pandas:
        ``flexdamp params`` starts faster without it)."""
        rows = []
        for section, model in (("beam", self.beam_params), ("motor", self.motor_params), ("control", self.control),
                               ("initial", self.initial), ("simulation", self.simulation)):
            for name in type(model).model_fields:
                p = getattr(model, name)
                if p is not None and not (section, name, p.value) in _OFF_BY_DEFAULT:  # effects off: unlisted
                    rows.append((f"{section}.{name}", p.value, p.unit, p.source, p.note))
        for name in type(self.hardware).model_fields:
            if self.hardware.listed(name):  # effects off: unlisted
                p = getattr(self.hardware, name)
                rows.append((f"hardware.{name}", p.value, p.unit, p.source, p.note))
        for name in type(self.disturbance).model_fields:
            if self.disturbance.listed(name):  # off: unlisted
                p = getattr(self.disturbance, name)
                rows.append((f"disturbance.{name}", p.value, p.unit, p.source, p.note))
        for kind, params in self.actuator_params.items():
            for name, p in params.items():
                rows.append((f"{kind}.{name}", p.value, p.unit, p.source, p.note))
        three_d, truss = self.structure.dimensions.value == 3, self.structure.truss
        for name in StructureSection.model_fields:  # the planar study's table stays what it was
            used = (three_d or truss) if name in ("dimensions", "model") else (
                truss if name in TRUSS_DEFAULTS else three_d and not (truss and name in _BEAM3D_ONLY))
            if used:
                p = getattr(self.structure, name)
                rows.append((f"structure.{name}", p.value, p.unit, p.source, p.note))
        for c in self.study.cases:
            rows.append((f"study.cases.{c.actuator}.nodes", c.nodes if c.nodes else "(class default)", "",
                         c.source, c.note))
        return rows


#: The columns of :meth:`Scenario.provenance` (and of ``provenance.csv``).
PROVENANCE_COLUMNS = ("parameter", "value", "unit", "source", "note")


def _complete(kind: str, given: dict[str, Param]) -> dict[str, Param]:
    """Check an actuator section against the class's fields and fill in the class defaults."""
    fields = actuator_fields(kind)
    unknown = sorted(set(given) - set(fields))
    if unknown:
        raise ValueError(f"{kind}.{unknown[0]}: unknown parameter; allowed: {', '.join(fields)}")
    out: dict[str, Param] = {}
    for name, f in fields.items():
        if name in given:
            p = given[name]
            if isinstance(p.value, bool) or not isinstance(p.value, (int, float)):
                raise ValueError(f"{kind}.{name}: must be a number (got {p.value!r})")
            if not (p.value == 0 or in_range(p.value)):
                raise ValueError(f"{kind}.{name}: must be 0 or a finite number of magnitude in [1e-100, 1e100] "
                                 f"(got {p.value!r})")
            out[name] = p
        elif f.default is not dataclasses.MISSING:
            out[name] = Param(value=f.default, source="assumed",
                              note=f"default of {actuator_class(kind).__name__} (not in the scenario)")
        else:
            raise ValueError(f"{kind}.{name}: missing (the class has no default)")
    # the class's own checks (positive masses, link_offset < h, ...) with a placeholder node
    kw = {"node": 1} if actuator_class(kind).node_rule() == "required" else {}
    try:
        actuator_class(kind)(motor=DCMotor(1.0, 1.0, 1.0), **kw, **{k: p.value for k, p in out.items()})
    except ValueError as exc:
        raise ValueError(str(exc)) from None
    return out


def max_initial_energy(scenario: "Scenario") -> float:
    """``1.5 EI / L`` (J, stiffest EI): a static tip deflection of the beam's own length."""
    b = scenario.beam_params
    EI = b.EI.value
    EI = max(EI) if isinstance(EI, list) else EI
    return 1.5 * float(EI) / float(b.length.value)


def _check_energies(scenario: "Scenario") -> None:
    limit = max_initial_energy(scenario)
    for name in ("single_mode_energy", "per_mode_energy"):
        v = getattr(scenario.initial, name).value
        if v > limit:
            raise ValueError(f"initial.{name}: must be at most 1.5 EI / L = {limit:.4g} J (a tip deflection of the "
                             f"beam's own length, where the linear small-deflection model ends; got {v:g})")


def _check_initial(spec: str, n_modes: int, where: str) -> list[int]:
    try:
        return parse_modes(spec, n_modes)
    except ValueError as exc:
        raise ScenarioError(f"{where}: {str(exc).split(': ', 1)[-1]}") from None


@functools.cache
def _default_case_dicts() -> tuple[dict, ...]:
    return tuple(read_toml(None).get("study", {}).get("cases", []))


def default_cases() -> list[CaseSpec]:
    """The ``study.cases`` of the built-in default scenario (``data/default.toml``)."""
    return [CaseSpec.model_validate(c) for c in _default_case_dicts()]


def default_scenario_path():
    """The packaged default scenario (an ``importlib.resources`` traversable)."""
    return resources.files("flexdamp") / "data" / "default.toml"


def shipped_scenario(path: str | Path):
    """``path``, or the packaged scenario of that name (``"study-fitted"``) when no such file exists."""
    p = Path(path)
    if not p.exists() and p.parent == Path(".") and p.suffix in ("", ".toml"):
        cand = resources.files("flexdamp") / "data" / f"{p.stem}.toml"
        if p.stem not in ("default", "table1") and cand.is_file():
            return cand
    return path


def read_toml(path: str | Path | None) -> dict:
    """Parse a TOML file; ``ScenarioError`` ``scenario FILE: ...`` when missing or malformed."""
    if path is None:
        return tomllib.loads(default_scenario_path().read_text(encoding="utf-8"))
    p = path if hasattr(path, "read_text") and not isinstance(path, (str, Path)) else Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"scenario {p}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"scenario {p}: cannot read ({exc.__class__.__name__}: {exc})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        if m:
            reason = msg[: m.start()].strip()
            raise ScenarioError(f"scenario {p}: invalid TOML at line {m.group(1)}: {reason} (column {m.group(2)})") from None
        raise ScenarioError(f"scenario {p}: invalid TOML: {msg}") from None


def allowed_keys() -> dict[str, list[str]]:
    """The keys a scenario file may have: ``""`` -> its sections (and actuator types), each section ->
    its fields (those the default leaves out, such as ``simulation.dt``, included)."""
    out = {"": list(_SECTIONS) + sorted(Actuator.registry)}
    for name, model in (("meta", MetaSection), ("beam", BeamSection), ("structure", StructureSection),
                        ("motor", MotorSection),
                        ("control", ControlSection), ("initial", InitialSection),
                        ("simulation", SimulationSection), ("study", StudySection),
                        ("hardware", HardwareSection), ("disturbance", DisturbanceSection)):
        out[name] = list(model.model_fields)
    return out


def load_scenario(path: str | Path | None = None, overrides: dict | None = None) -> Scenario:
    """The default scenario, overlaid with the file at ``path`` and then ``overrides`` (a dict).

    Raises
    ------
    ScenarioError
        One line naming the field, e.g. ``beam.n_elements: must be an integer >= 1 (got 0)``.
    """
    raw = read_toml(None)
    if path is not None:
        raw = deep_merge(raw, read_toml(shipped_scenario(path)))
    return scenario_from_dict(raw, overrides)


def scenario_from_dict(raw: dict, overrides: dict | None = None) -> Scenario:
    """Validate an already merged scenario dict (e.g. one shipped to a sweep worker), then ``overrides``.

    ``raw`` is what :func:`read_toml` and :func:`~flexdamp.scenario.params.deep_merge` give
    for the default plus a user file; errors are the same one-liners as :func:`load_scenario`.
    """
    if overrides:
        raw = deep_merge(raw, overrides)
    try:
        return Scenario.model_validate(raw)
    except ValidationError as exc:
        raise ScenarioError(one_line(exc, allowed_keys())) from None
