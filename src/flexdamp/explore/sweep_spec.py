"""Sweep specs: reading and validating one (every case, before anything runs).

The format is in :mod:`flexdamp.explore.sweep`. A case is a dict of special keys
(:data:`SPECIAL_KEYS`) and dotted scenario paths; its id is a hash of it, stable
across runs and machines.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..control import check_controller
from ..scenario import ScenarioBuilder, read_toml, scenario_from_dict
from ..scenario.params import ScenarioError, deep_merge
from ..scenario.schema import allowed_keys

__all__ = ["SweepSpec", "SweepCase", "load_spec", "case_id", "SPECIAL_KEYS"]

SPECIAL_KEYS = ("actuator", "nodes", "controller", "initial")
_SPEC_KEYS = ("base", "name", "description", "defaults", "grid", "cases")


@dataclass(frozen=True)
class SweepCase:
    """One variation: its stable id and its parameters (special keys and dotted scenario paths)."""

    case_id: str
    params: dict[str, Any]
    where: str

    def overrides(self, raw: dict | None = None) -> dict:
        """The dotted scenario parameters as a nested override dict.

        ``study.cases`` is narrowed to this case's actuator (its ``nodes``, else the base
        scenario's case of that type), so the other types' study placements need not fit
        a beam the case changes.
        """
        out: dict = {}
        kind, nodes = self.params.get("actuator"), self.params.get("nodes")
        if kind is not None:
            base_cases = (raw or {}).get("study", {}).get("cases", [])
            mine = [{"actuator": kind, "nodes": nodes}] if nodes else [c for c in base_cases if c.get("actuator") == kind]
            out["study"] = {"cases": mine}
        for key, value in self.params.items():
            if key in SPECIAL_KEYS:
                continue
            *head, last = key.split(".")
            d = out
            for h in head:
                d = d.setdefault(h, {})
            d[last] = value
        return out


@dataclass
class SweepSpec:
    """A validated sweep: the merged base scenario (as a dict) and the cases.

    ``varied`` lists every parameter key of any case, in first-seen order (the
    table's leading columns).
    """

    raw: dict
    cases: list[SweepCase]
    varied: list[str]
    name: str = "sweep"
    base_hash: str = ""

    def describe(self, case: SweepCase) -> str:
        """The parameters that tell ``case`` from the others, e.g. ``R_a=1.0 actuator=proof_mass``.

        Dotted paths are shortened to their last part unless two keys share it.
        """
        keys = [k for k in self.varied if len({_text(c.params.get(k)) for c in self.cases}) > 1]
        last = [k.rsplit(".", 1)[-1] for k in keys]
        shown = [(k.rsplit(".", 1)[-1] if last.count(k.rsplit(".", 1)[-1]) == 1 else k, k) for k in keys]
        return " ".join(f"{name}={_text(case.params[k])}" for name, k in shown if k in case.params) or case.case_id


def _text(value: Any) -> str:
    if isinstance(value, list):
        return ",".join(map(_text, value))
    if isinstance(value, float) and float(f"{value:g}") == value:
        return f"{value:g}"  # 100, not 100.0: labels stay short (every digit kept where :g would drop one)
    return str(value)


def case_id(params: dict[str, Any]) -> str:
    """12 hex digits of the SHA-1 of the case's parameters (sorted keys, JSON)."""
    text = json.dumps(params, sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def _check_key(key: str, raw: dict, where: str) -> None:
    if key in SPECIAL_KEYS:
        return
    parts = key.split(".")
    if len(parts) < 2 or not all(parts):
        raise ScenarioError(f"{where}.{key}: expected one of {', '.join(SPECIAL_KEYS)} or a dotted scenario "
                            "parameter such as motor.R_a")
    if len(parts) == 2 and parts[1] in allowed_keys().get(parts[0], ()) and parts[1] not in raw.get(parts[0], {}):
        return  # a field the default leaves out (simulation.dt)
    d: Any = raw
    for i, p in enumerate(parts):
        if not isinstance(d, dict) or p not in d:
            known = ", ".join(sorted(d)) if isinstance(d, dict) else ""
            raise ScenarioError(f"{where}.{key}: no scenario parameter {'.'.join(parts[: i + 1])!r}"
                                + (f"; known here: {known}" if known else ""))
        d = d[p]


def load_spec(path: str | Path | None = None, *, text: str | None = None, spec: dict | None = None) -> SweepSpec:
    """Read and validate a sweep spec (a file, TOML text or a dict); nothing runs.

    Raises ``ScenarioError`` naming the field (``grid.motor.R_a: ...``, ``cases[2]: ...``).
    """
    base_dir = Path(".")
    if spec is None:
        if text is None:
            p = Path(path)
            try:
                text = p.read_text(encoding="utf-8")
            except FileNotFoundError:
                raise ScenarioError(f"spec {p}: no such file") from None
            base_dir = p.parent
        try:
            spec = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioError(f"spec: invalid TOML: {exc}") from None
    unknown = [k for k in spec if k not in _SPEC_KEYS]
    if unknown:
        raise ScenarioError(f"{unknown[0]}: unknown sweep key; allowed: {', '.join(_SPEC_KEYS)}")
    raw, base_text = _base_scenario(spec.get("base"), base_dir)
    cases = _expand(spec, raw)
    varied: list[str] = []
    for case in cases:
        varied += [k for k in case.params if k not in varied]
        _validate_case(raw, case)
    digest = hashlib.sha1(base_text.encode()).hexdigest()[:12]
    return SweepSpec(raw=raw, cases=cases, varied=varied, name=str(spec.get("name", "sweep")), base_hash=digest)


def _base_scenario(base: Any, base_dir: Path) -> tuple[dict, str]:
    """The default scenario merged with ``base`` (a path relative to the spec), and the user part as text."""
    raw = read_toml(None)
    if not base:
        return raw, ""
    if not isinstance(base, str):
        raise ScenarioError(f"base: must be a path to a scenario TOML (got {base!r})")
    bp = Path(base)
    user = read_toml(bp if bp.is_absolute() else base_dir / bp)
    return deep_merge(raw, user), json.dumps(user, sort_keys=True, default=str)


def _expand(spec: dict, raw: dict) -> list[SweepCase]:
    """Every case: each listed case (or one empty case) crossed with the grid, over the defaults."""
    defaults = spec.get("defaults", {})
    grid = spec.get("grid", {})
    listed = spec.get("cases", [])
    for name, val, kind in (("defaults", defaults, dict), ("grid", grid, dict), ("cases", listed, list)):
        if not isinstance(val, kind):
            raise ScenarioError(f"{name}: must be a {'table' if kind is dict else 'list of tables'}")
    for key in defaults:
        _check_key(key, raw, "defaults")
    for key, values in grid.items():
        _check_key(key, raw, "grid")
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"grid.{key}: must be a non-empty list of values (got {values!r})")
    for i, c in enumerate(listed):
        if not isinstance(c, dict):
            raise ScenarioError(f"cases[{i}]: must be a table")
        for key in c:
            _check_key(key, raw, f"cases[{i}]")
    if not grid and not listed:
        raise ScenarioError("grid: the spec has neither a grid nor cases; nothing to sweep")
    keys = list(grid)
    combos = [dict(zip(keys, vals)) for vals in itertools.product(*(grid[k] for k in keys))] if keys else [{}]
    cases: list[SweepCase] = []
    seen: dict[str, str] = {}
    for i, c in enumerate(listed or [{}]):
        for j, g in enumerate(combos):
            params = {**defaults, **c, **g}
            params.setdefault("initial", "mode1")
            where = (f"cases[{i}]" if listed else "grid") + (f" x grid[{j}]" if keys and listed else
                                                                (f"[{j}]" if keys else ""))
            if "actuator" not in params:
                raise ScenarioError(f"{where}: no actuator (give actuator in [defaults], the grid or the case)")
            cid = case_id(params)
            if cid in seen:
                raise ScenarioError(f"{where}: duplicate of {seen[cid]} (same parameters)")
            seen[cid] = where
            cases.append(SweepCase(cid, params, where))
    return cases


def _validate_case(raw: dict, case: SweepCase) -> None:
    p = case.params
    try:
        nodes = p.get("nodes")
        if nodes is not None and (not isinstance(nodes, list)
                                  or not all(isinstance(n, int) and not isinstance(n, bool) for n in nodes)):
            raise ScenarioError(f"nodes: must be a list of integers (got {nodes!r})")
        overrides = case.overrides(raw)
        if nodes:  # the builder checks them below, on the case's beam, under the spec's own name "nodes"
            overrides["study"]["cases"] = []  # (the same check the scenario makes of its study.cases)
        sc = scenario_from_dict(raw, overrides)
        if p.get("controller") is not None:
            check_controller(p["controller"])
        ScenarioBuilder(sc).actuators(p["actuator"], nodes or None, where="nodes")
        sc.initial_energy(str(p["initial"]))
    except ValueError as exc:
        raise ScenarioError(f"{case.where}: {exc}") from None


