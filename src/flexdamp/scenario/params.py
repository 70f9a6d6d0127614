"""Parameters with provenance, their validation rules, and the deep merge of scenario files.

A parameter in a scenario file is either a bare value (``length = 10.0``) or an
inline table ``{ value = 20.16, unit = "m", source = "assumed", note = "..." }``.
Rules return one-line messages without the field path: pydantic adds the path
(its ``loc``) and :func:`one_line` joins them into ``beam.n_elements: must be ...``.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationError, model_validator

__all__ = [
    "SOURCES", "Param", "ScenarioError", "one_line", "deep_merge", "is_param_table",
    "Positive", "PositiveOrList", "NonNegative", "PositiveOrInf", "IntAtLeast1", "Fraction", "Text",
    "OptionalPositive", "ElementCount", "MAX_ELEMENTS", "SPATIAL_DEFAULTS", "TRUSS_DEFAULTS", "BayCount", "Dimensions", "SpinRates", "Finite",
]

#: Allowed provenance: parameters.md's three, "user" for values a scenario file sets bare, and
#: "fitted" for constants fitted to the study's Table 1 (``flexdamp calibrate``).
SOURCES = ("study", "derived", "assumed", "user", "fitted")


class ScenarioError(ValueError):
    """A one-line, field-named problem with a scenario, e.g. ``beam.n_elements: must be ...``."""


class Param(BaseModel):
    """One scenario value with its unit and provenance.

    Attributes
    ----------
    value : float, int, str or list of float
        The value, in ``unit``.
    unit : str
        Unit of ``value`` (SI; "" for dimensionless). Not converted: a user table
        must use the default's unit.
    source : {"study", "derived", "assumed", "user", "fitted"}
    note : str
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    value: Any
    unit: str = ""
    source: Literal["study", "derived", "assumed", "user", "fitted"] = "user"
    note: str = ""

    @model_validator(mode="before")
    @classmethod
    def _bare_value(cls, data: Any) -> Any:
        # a bare value is the user's own: provenance "user"
        return data if isinstance(data, dict) else {"value": data}


def is_param_table(node: Any) -> bool:
    """Whether a raw TOML node is a parameter table (has a ``value`` key)."""
    return isinstance(node, dict) and "value" in node


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _fmt(v: Any) -> str:
    """A value as the scenario's TOML spells it: ``'x'`` (a literal string), ``true``, ``2.5``."""
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v) if isinstance(v, str) else str(v)


def _unit(p: Param) -> str:
    return f" {p.unit}" if p.unit else ""


#: Every physical value lies within [1e-100, 1e100] (zero where allowed): the plant's matrices
#: multiply several of them, and a Riccati solve squares its entries; beyond this range they
#: overflow double precision (inf, NaN, or modes "at 1e88+1e153j") instead of giving a result.
MAGNITUDE = (1e-100, 1e100)
_RANGE = f"in [{MAGNITUDE[0]:.0e}, {MAGNITUDE[1]:.0e}]"


def in_range(v: Any) -> bool:
    """Whether ``v`` is a number with ``MAGNITUDE[0] <= |v| <= MAGNITUDE[1]``."""
    return _is_number(v) and math.isfinite(v) and MAGNITUDE[0] <= abs(v) <= MAGNITUDE[1]


def _positive(p: Param) -> Param:
    if not (_is_number(p.value) and p.value > 0 and in_range(p.value)):
        raise ValueError(f"must be a finite number > 0{_unit(p)}, {_RANGE} (got {_fmt(p.value)})")
    return p


def _positive_or_list(p: Param) -> Param:
    values = p.value if isinstance(p.value, list) else [p.value]
    if not values or not all(_is_number(v) and v > 0 and in_range(v) for v in values):
        raise ValueError(f"must be a finite number > 0{_unit(p)} {_RANGE}, or a list of them, one per element "
                         f"(got {_fmt(p.value)})")
    return p


def _non_negative(p: Param) -> Param:
    if not (_is_number(p.value) and p.value >= 0 and (p.value == 0 or in_range(p.value))):
        raise ValueError(f"must be 0 or a finite number > 0{_unit(p)} {_RANGE} (got {_fmt(p.value)})")
    return p


def _positive_or_inf(p: Param) -> Param:
    # TOML has no null: "no limit" is written inf (or "none")
    if isinstance(p.value, str) and p.value.strip().lower() == "none":
        return p.model_copy(update={"value": math.inf})
    if not (_is_number(p.value) and p.value > 0 and (math.isinf(p.value) or in_range(p.value))):
        raise ValueError(f"must be a number > 0{_unit(p)} {_RANGE}, or inf / \"none\" for no limit "
                         f"(got {_fmt(p.value)})")
    return p


def _int_at_least_1(p: Param) -> Param:
    if not (isinstance(p.value, int) and not isinstance(p.value, bool) and p.value >= 1):
        raise ValueError(f"must be an integer >= 1 (got {_fmt(p.value)})")
    return p


#: The 3-D model's constants (``[structure]``; off by default: ``dimensions = 2`` is the study's
#: planar model, and then none of these is used or listed). The study is planar and states none
#: of them; the Mini-Mast figures behind them are recalled in parameters.md ("For three
#: dimensions": NASA TM-4307, Pappa, Schenk and Noll 1992, "figures recalled, not verified here"),
#: so they are ``assumed``, and the torsion target is only as good as that recollection.
_R_SECTION = 0.6997  # m: circumradius of the triangular section of side 2 d = 1.212 m (d = 0.606 m, assumed)
SPATIAL_DEFAULTS: dict[str, Param] = {
    "dimensions": Param(value=2, source="study", note="2: the study's planar model; 3: bending in two planes, "
                        "torsion and axial motion (issue 18)"),
    "EA": Param(value=5.47e7, unit="N", source="assumed",
                note=f"2 EI / R^2, R = {_R_SECTION} m the circumradius of the Mini-Mast's triangular section "
                     "(three equal longerons carry the bending: EI = 3/2 E A_l R^2, EA = 3 E A_l); first axial "
                     "mode 15.7 Hz"),
    "GJ": Param(value=2.02e6, unit="N m^2", source="assumed",
                note="chosen so the bare cantilever's first torsion mode, pi/(2L) sqrt(GJ / rho I_p), is 4.30 Hz: "
                     "the middle of the Mini-Mast's 4.2-4.4 Hz as recalled in parameters.md (NASA TM-4307, not "
                     "verified; low confidence). The 4-element model gives 4.33 Hz"),
    "polar_inertia": Param(value=16.8, unit="kg m", source="assumed",
                           note=f"rho I_p = rho R^2: the beam's mass on the longerons at R = {_R_SECTION} m"),
    "EI_z": Param(value=0.0, unit="N m^2", source="assumed",
                  note="bending stiffness for deflection z; 0 = beam.EI (a symmetric section: the Mini-Mast's "
                       "two first bending modes are nearly equal)"),
    "spin_rate": Param(value=100.0, unit="rad/s", source="assumed",
                       note="spin bias of the momentum-wheel case: the wheels about the beam axis spin at this "
                            "rate, h = I2 x rate (the bias is held apart from the control voltage)"),
    "spin_rates": Param(value=[0.0, 10.0, 30.0, 100.0, 300.0, 1000.0], unit="rad/s", source="assumed",
                        note="the spin-bias sweep (wheels about the beam axis)"),
}

#: The bar-by-bar truss (``[structure] model = "truss"``; off by default: ``"beam"`` is the study's model,
#: and then none of these is used or listed). Geometry from parameters.md (18 bays of 1.12 m, a section of
#: 1.4 m diameter); no member data of the Mini-Mast is in the project's references (the study says only
#: that all members are graphite composite), so the members are derived from the beam's documented
#: constants where that is possible and assumed otherwise, and a zero means "derived" as below.
TRUSS_DEFAULTS: dict[str, Param] = {
    "model": Param(value="beam", source="study", note="'beam': the study's equivalent beam; 'truss': the Mini-Mast "
                   "bar by bar (longerons, battens, diagonals, joint masses), actuators on rigid plates at its bay "
                   "levels"),
    "truss_bays": Param(value=18, unit="", source="assumed", note="the Mini-Mast's 18 bays (parameters.md); bay "
                        "height = beam.length / truss_bays = 1.12 m"),
    "truss_radius": Param(value=_R_SECTION, unit="m", source="assumed",
                          note="circumradius of the triangular section of side 2 d = 1.212 m (planar_truss.d): the "
                               "Mini-Mast's longerons on a circle of about 1.4 m diameter (parameters.md)"),
    "longeron_EA": Param(value=0.0, unit="N", source="derived",
                         note="0 = 2 EI / (3 R^2) from beam.EI (derived from Sec. 6.2): three longerons at R carry "
                              "the bending, so the truss's EI is the beam's (1.823e7 N by default)"),
    "batten_EA": Param(value=0.0, unit="N", source="assumed",
                       note="0 = longeron_EA: one tube section for every member (the study: all members graphite "
                            "composite; no member sizes documented)"),
    "diagonal_EA": Param(value=0.0, unit="N", source="assumed", note="0 = longeron_EA (as batten_EA)"),
    "member_specific_modulus": Param(value=7.5e7, unit="m^2/s^2", source="assumed",
                                     note="E / density of the members, graphite-epoxy tube (120 GPa, 1600 kg/m^3): "
                                          "mass per length = EA / this (0.243 kg/m by default)"),
    "joint_mass": Param(value=0.0, unit="kg", source="derived",
                        note="0 = the rest of beam.mass_per_length x bay height after the members, over the three "
                             "joints of a level (11.84 kg by default: the truss weighs what the beam weighs)"),
    "truss_modal_cutoff": Param(value=0.0, unit="Hz", source="assumed",
                                note="0 = the full truss model; > 0 = each truss plant reduced to its locked modes "
                                     "below this frequency, every actuator coordinate exact "
                                     "(plant.reduce_below; 150 Hz checked against the full model in docs/truss.md)"),
    "diagonal_pattern": Param(value="alternating", unit="", source="assumed",
                              note="diagonal handedness flips from bay to bay ('helical': the same in every bay); "
                                   "the Mini-Mast's pattern is not in the project's references"),
}

#: The most beam elements a scenario may have. A 400-element beam has 1600 states (more with
#: actuators): its matrix exponentials and Riccati equations take minutes and ~100 MB each,
#: growing as the cube of the size; the study uses 4 elements, models to 100 are routine.
MAX_ELEMENTS = 400


def _element_count(p: Param) -> Param:
    if not (isinstance(p.value, int) and not isinstance(p.value, bool) and 1 <= p.value <= MAX_ELEMENTS):
        raise ValueError(f"must be an integer in [1, {MAX_ELEMENTS}] (got {_fmt(p.value)}; the limit keeps memory "
                         f"and run time bounded: a {MAX_ELEMENTS}-element beam has {4 * MAX_ELEMENTS} states)")
    return p


def _fraction(p: Param) -> Param:
    if not (_is_number(p.value) and 0 < p.value < 1):
        raise ValueError(f"must be a number in (0, 1) (got {_fmt(p.value)})")
    return p


def _damping_ratio(p: Param) -> Param:
    values = p.value if isinstance(p.value, list) else [p.value]
    if not values or not all(_is_number(v) and 0 <= v < 1 for v in values):
        raise ValueError(f"must be a modal damping ratio in [0, 1), or a list of them from the lowest mode "
                         f"(got {_fmt(p.value)})")
    return p


def _text(p: Param) -> Param:
    if not isinstance(p.value, str):
        raise ValueError(f"must be a string (got {_fmt(p.value)})")
    return p


def _dimensions(p: Param) -> Param:
    if not (isinstance(p.value, int) and not isinstance(p.value, bool) and p.value in (2, 3)):
        raise ValueError(f"must be 2 (the study's planar model) or 3 (got {_fmt(p.value)})")
    return p


_MAX_SPIN = 1e5  # rad/s: about 1 million rpm, past any wheel


def _finite(p: Param) -> Param:
    if not (_is_number(p.value) and abs(p.value) <= _MAX_SPIN):
        raise ValueError(f"must be a number in [-{_MAX_SPIN:g}, {_MAX_SPIN:g}]{_unit(p)} (got {_fmt(p.value)})")
    return p


def _spin_rates(p: Param) -> Param:
    v = p.value
    if not (isinstance(v, list) and 1 <= len(v) <= 50 and all(_is_number(x) and abs(x) <= _MAX_SPIN for x in v)):
        raise ValueError(f"must be a list of 1 to 50 numbers in [-{_MAX_SPIN:g}, {_MAX_SPIN:g}]{_unit(p)} "
                         f"(got {_fmt(v)})")
    return p


def _bay_count(p: Param) -> Param:
    if not (isinstance(p.value, int) and not isinstance(p.value, bool) and 1 <= p.value <= 100):
        raise ValueError(f"must be an integer in [1, 100] (got {_fmt(p.value)}; a truss of 100 bays has 900 DOFs)")
    return p


Positive = Annotated[Param, AfterValidator(_positive)]
BayCount = Annotated[Param, AfterValidator(_bay_count)]
Dimensions = Annotated[Param, AfterValidator(_dimensions)]
Finite = Annotated[Param, AfterValidator(_finite)]
SpinRates = Annotated[Param, AfterValidator(_spin_rates)]
PositiveOrList = Annotated[Param, AfterValidator(_positive_or_list)]
NonNegative = Annotated[Param, AfterValidator(_non_negative)]
PositiveOrInf = Annotated[Param, AfterValidator(_positive_or_inf)]
IntAtLeast1 = Annotated[Param, AfterValidator(_int_at_least_1)]
ElementCount = Annotated[Param, AfterValidator(_element_count)]
Fraction = Annotated[Param, AfterValidator(_fraction)]
Text = Annotated[Param, AfterValidator(_text)]
DampingRatio = Annotated[Param, AfterValidator(_damping_ratio)]
OptionalPositive = Annotated[Param | None, AfterValidator(lambda p: None if p is None else _positive(p))]


def _path(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def one_line(exc: ValidationError, allowed: dict[str, list[str]] | None = None) -> str:
    """The first error of ``exc`` as ``field.path: message`` on one line.

    ``allowed`` maps a section path to its allowed keys, for "unknown key" messages.
    """
    err = exc.errors()[0]
    loc = tuple(err["loc"])
    # pydantic adds the union member or validator name to loc for some errors; drop it
    loc = tuple(p for p in loc if not (isinstance(p, str) and ("[" in p or p.startswith("function-"))))
    path = _path(loc)
    msg = str(err.get("msg", "invalid"))
    msg = msg.removeprefix("Value error, ").removeprefix("Assertion failed, ")
    kind = err.get("type")
    if kind == "extra_forbidden":
        parent = _path(loc[:-1])
        keys = (allowed or {}).get(parent)
        msg = f"unknown {'section' if not parent else 'key'}" + (f"; allowed: {', '.join(keys)}" if keys else "")
    elif kind == "missing":
        msg = "missing (required)"
    elif kind in ("dict_type", "model_type", "model_attributes_type"):
        msg = f"must be a table (got {_fmt(err.get('input'))})"
    elif kind == "list_type":
        msg = f"must be a list (got {_fmt(err.get('input'))})"
    elif kind == "int_type" or kind == "int_from_float" or kind == "int_parsing":
        msg = f"must be an integer (got {_fmt(err.get('input'))})"
    elif kind == "string_type":
        msg = f"must be a string (got {_fmt(err.get('input'))})"
    elif kind == "literal_error":
        msg = f"{msg} (got {_fmt(err.get('input'))})"
    # messages of model-level checks already carry their full path
    if not path or msg.split(":", 1)[0].startswith(path.split(".")[0]):
        return msg.replace("\n", " ")
    return f"{path}: {msg}".replace("\n", " ")


def deep_merge(default: dict, user: dict, path: str = "") -> dict:
    """Overlay a user scenario on the default, table by table.

    A bare user value replacing a parameter table keeps the default's unit and
    gets ``source = "user"``; a user table must not change the unit (no unit
    conversion is done); lists (``study.cases``) are replaced whole.
    """
    out = dict(default)
    for key, new in user.items():
        where = f"{path}.{key}" if path else key
        old = default.get(key)
        if is_param_table(old):
            if isinstance(new, dict):
                unit = new.get("unit", old.get("unit", ""))
                if unit != old.get("unit", ""):
                    raise ScenarioError(
                        f"{where}: unit must be {old.get('unit', '')!r} (got {unit!r}); values are not converted"
                    )
                merged = {"unit": old.get("unit", ""), "source": "user", "note": ""}
                merged.update({"value": old["value"]} if "value" not in new else {})
                merged.update(new)
            else:
                merged = {"value": new, "unit": old.get("unit", ""), "source": "user",
                          "note": f"default {old['value']} ({old.get('source', 'user')})"}
            out[key] = merged
        elif isinstance(old, dict) and isinstance(new, dict):
            out[key] = deep_merge(old, new, where)
        else:
            out[key] = new
    return out
