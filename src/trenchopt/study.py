"""Study files: what to size, under which parameters, constraints and objectives.

A study is a TOML file (or a :class:`Study` built in Python). Every model input is either fixed
(a parameter, or a variable given a value) or free (a variable with bounds): one mechanism,
``Study.fix`` and ``Study.free``. Loading validates everything and raises a one-line
:class:`InputError` that names the offending key.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError
from .model import COMMON, DEFAULTS, FORCE_CONSTANTS, LOADS
from .physics.cutting_laws import LAWS
from .quantities import INPUTS, OUTPUTS, ROUTE, SIZING, nearest, quantity, unknown_name
from .constraints import ALWAYS_ON, GROUP_LIMITS, GROUPS, ROUTE_GROUPS
from .uncertainty.distributions import Uncertainty
from .uncertainty.parse import parse_uncertain
from .uncertainty import targets as reliability_targets
from .units import parse_in_range

INTEGERS = ("m", "n")
OBJECTIVE_NAMES = ("mass", "T_act", "P_T", "E_s", "E_sT", "-vdot", "route_time")
SECTIONS = ("study", "parameters", "variables", "constraints", "rows", "pareto", "compare", "uncertain",
            "scenario")
DESIGN_NAMES = (*INPUTS, "T_act")  # what a study fixes or frees
LIMIT_NAMES = (*(k for k in SIZING if k != "T_act"), *ROUTE)  # the limits of the named constraints and the route's
# The integer choices (m range x n range) a study may ask to search. Enumeration solves each
# (about 30 ms a choice here: 2,500 take over a minute) and branch-and-bound's worst case is the
# same; a wider box is refused at load rather than left running for hours without a word.
MAX_INTEGER_CHOICES = 2500


@dataclass(frozen=True)
class Variable:
    """A free design variable: bounds in SI, and an optional starting value."""

    name: str
    lower: float
    upper: float
    start: float | None = None

    @property
    def integer(self) -> bool:
        return self.name in INTEGERS


@dataclass(frozen=True)
class FrontSpec:
    """A front a study asks for: its objectives, and limits re-set for it (SI)."""

    objectives: tuple[str, ...]
    limits: Mapping[str, float] = field(default_factory=dict)
    points: int | None = None


@dataclass(frozen=True)
class Study:
    name: str
    law: str
    parameters: Mapping[str, float]
    variables: Mapping[str, Variable]
    constraints: tuple[str, ...]  # the groups switched on
    limits: Mapping[str, float]
    objective: tuple[str, ...] = ("mass", "T_act")
    fronts: tuple[FrontSpec, ...] = ()
    front_points: int = 25
    front_refine: int | None = None  # [pareto] refine: points a front may add where the grid left gaps (None: as many as points)
    compare: tuple[str, Mapping[str, Any]] | None = None  # (label, design) a report sets beside the optimum
    uncertain: Uncertainty | None = None  # [uncertain]: distributions of inputs (trenchopt.uncertainty)
    source: str = ""  # the text it was read from (for the hash)
    path: str = ""
    changes: tuple[str, ...] = ()  # fix/free/with_limits applied since it was read
    scenarios: tuple = ()  # the route's sections ([[scenario]]): trenchopt.scenarios.Scenario
    rows: tuple = ()  # the study's own rows ([rows]): trenchopt.expressions.UserRow
    targets: Mapping[str, Any] = field(default_factory=dict)  # constraint -> uncertainty.targets.Target
    reliability_fronts: tuple = ()  # [[pareto.front]] against a beta: uncertainty.targets.ReliabilityFront

    # -- the one mechanism: fix or free any input -------------------------------------------
    def fix(self, name: str, value: Any) -> Study:
        """A copy with `name` fixed at `value` (SI or a unit string); a constraint limit is re-set."""
        if isinstance(name, str) and name in LIMIT_NAMES:
            self._check_limit(name, f"fix {name}")
            return self.with_limits(**{name: value})
        _check_known(name, f"fix {name}", limits=True)
        v = _parse_checked(name, value, f"fix {name}")
        variables = {k: w for k, w in self.variables.items() if k != name}
        return dataclasses.replace(self, parameters={**self.parameters, name: v}, variables=variables,
                                   changes=(*self.changes, f"fix {name}={v!r}")).validated()

    def free(self, name: str, lower: Any, upper: Any, start: Any = None) -> Study:
        """A copy with `name` a design variable within [lower, upper]."""
        _check_known(name, f"free {name}")
        var = _variable(name, {"lower": lower, "upper": upper, **({"start": start} if start is not None else {})},
                        f"variables.{name}")
        parameters = {k: v for k, v in self.parameters.items() if k != name}
        compare = self.compare
        if compare is not None and name not in compare[1] and name in self.parameters:
            # the compared design was set beside the optimum at the value this input had: it keeps it
            compare = (compare[0], {**compare[1], name: self.parameters[name]})
        return dataclasses.replace(self, parameters=parameters, variables={**self.variables, name: var},
                                   compare=compare,
                                   changes=(*self.changes, f"free {name} in [{var.lower!r}, {var.upper!r}]")
                                   ).validated()

    def with_limits(self, **limits: Any) -> Study:
        """A copy with these constraint limits re-set (SI or unit strings); each must be a limit
        of a constraint the study has switched on."""
        parsed = {}
        for k, v in limits.items():
            self._check_limit(k, f"with_limits {k}")
            parsed[k] = _parse_checked(k, v, f"with_limits {k}")
        return dataclasses.replace(self, limits={**self.limits, **parsed},
                                   changes=(*self.changes, *(f"limit {k}={v!r}" for k, v in parsed.items()))
                                   ).validated()

    def without(self, *groups: str) -> Study:
        """A copy with these constraint groups switched off (the geometry groups stay on)."""
        for group in groups:
            if not isinstance(group, str) or group not in GROUPS:
                raise InputError(unknown_name(group, GROUPS, "constraint", f"without {group}"))
            if group in ALWAYS_ON:
                raise InputError(f"without {group}: {group} is geometry and cannot be switched off")
        kept = tuple(g for g in self.constraints if g not in groups)
        return dataclasses.replace(self, constraints=kept, targets={g: t for g, t in self.targets.items() if g in kept},
                                   changes=(*self.changes, *(f"without {g}" for g in groups))).validated()

    def with_constraint(self, group: str, **limits: Any) -> Study:
        """A copy with constraint group `group` switched on (the counterpart of ``without``), with
        its limits (SI or unit strings): ``study.with_constraint("depth", d_required="0.3 m")``."""
        if group not in GROUPS:
            raise InputError(f"with_constraint {group}: unknown constraint (valid: {', '.join(GROUPS)})")
        for name in limits:
            if name not in GROUP_LIMITS[group]:
                valid = ", ".join(GROUP_LIMITS[group]) or "none"
                raise InputError(f"with_constraint {group}: {name} is not a limit of {group} (its limits: {valid})")
        parsed = {k: _parse_checked(k, v, f"with_constraint {group}.{k}") for k, v in limits.items()}
        constraints = self.constraints if group in self.constraints else (*self.constraints, group)
        return dataclasses.replace(self, constraints=constraints, limits={**self.limits, **parsed},
                                   changes=(*self.changes, f"constraint {group} {parsed!r}")).validated()

    def with_row(self, name: str, row: str, meaning: str = "") -> Study:
        """A copy with a row of its own: ``study.with_row("peak_over_mean", "T_peak_bound/T <= 1.05")``
        (an expression over registered names, with units: ``trenchopt.expressions``)."""
        from .expressions import parse_rows

        if any(r.name == name for r in self.rows):
            raise InputError(f"with_row {name}: the study has a row of that name")
        added = parse_rows({name: {"row": row, "meaning": meaning} if meaning else row}, self.names_available(),
                           _BUILT_IN_ROWS)
        return dataclasses.replace(self, rows=(*self.rows, *added),
                                   changes=(*self.changes, f"row {name}: {row}")).validated()

    def with_objective(self, *objectives: str) -> Study:
        """A copy minimising `objectives` lexicographically: registered names ('-' maximises) or
        expressions over them ("P_T/vdot")."""
        chosen = _objectives(list(objectives), "with_objective")
        return dataclasses.replace(self, objective=chosen,
                                   changes=(*self.changes, f"objective {list(chosen)}")).validated()

    def names_available(self) -> set[str]:
        """The registered names a design of this study has a value of besides the model's outputs:
        its parameters, variables and limits (what its own rows and objectives may read)."""
        limits = {k for g in self.constraints for k in GROUP_LIMITS[g] if k in self.limits}  # of constraints on
        limits |= {k for ks in ROUTE_GROUPS.values() for k in ks if k in self.limits}
        return {*self.parameters, *self.variables, *limits}

    def to_toml(self) -> str:
        """The study as a study file (SI values with their units): ``Study.from_toml(text)`` of it
        is this study (its changes applied; the text, its path and so its hash are new)."""
        import tomli_w

        data: dict[str, Any] = {
            "study": {"name": self.name, "law": self.law, "objective": list(self.objective)},
            "parameters": {k: _toml_value(k, v) for k, v in self.parameters.items()},
            "variables": {k: {"lower": _toml_value(k, v.lower), "upper": _toml_value(k, v.upper),
                              **({"start": _toml_value(k, v.start)} if v.start is not None else {})}
                          for k, v in self.variables.items()},
            "constraints": {**{g: {**{k: _toml_value(k, self.limits[k]) for k in GROUP_LIMITS[g]},
                                   **(self.targets[g].to_table() if g in self.targets else {})}
                               for g in self.constraints},
                            **{g: {"enabled": False} for g in GROUPS if g not in self.constraints},
                            **{g: {k: _toml_value(k, self.limits[k]) for k in ks} for g, ks in ROUTE_GROUPS.items()
                               if all(k in self.limits for k in ks)}},
        }
        if self.rows:
            data["rows"] = {r.name: r.to_toml() for r in self.rows}
        data["pareto"] = {"points": self.front_points, **({"refine": self.front_refine}
                                                          if self.front_refine is not None else {}), "front": [
            {"objectives": list(f.objectives), "limits": {k: _toml_value(k, v) for k, v in f.limits.items()},
             **({"points": f.points} if f.points else {})} for f in (*self.fronts, *self.reliability_fronts)]}
        if self.compare is not None:
            data["compare"] = {"label": self.compare[0], "design": dict(self.compare[1])}
        if self.uncertain is not None:
            data["uncertain"] = self.uncertain.to_table()
        if self.scenarios:
            data["scenario"] = [{"name": sc.name, **({"length": f"{sc.length!r} m"} if sc.length is not None
                                                     else {"share": sc.share}),
                                 **{k: _toml_value(k, v) for k, v in sc.overrides.items()}} for sc in self.scenarios]
        head = (f"# {self.name}: written by trenchopt (Study.to_toml); values in SI with their units\n"
                + "".join(f"# change since it was read: {c}\n" for c in self.changes))
        return head + "\n" + tomli_w.dumps(data)

    def __repr__(self) -> str:
        free = ", ".join(self.variables)
        extra = [f"{len(self.fronts)} fronts" if self.fronts else "", f"{len(self.rows)} own rows" if self.rows else "",
                 f"{len(self.scenarios)} scenarios" if self.scenarios else "",
                 "uncertain inputs" if self.uncertain is not None else ""]
        return (f"Study({self.name!r}, law={self.law!r}, objective={list(self.objective)}, variables: {free}; "
                f"{len(self.parameters)} parameters, {len(self.constraints)} constraints"
                + "".join(f", {e}" for e in extra if e) + ")")

    @functools.cached_property
    def hash(self) -> str:
        """sha256 (16 hex digits) of the study file's text, and of the changes made to it since
        (so a fixed or re-limited study is told apart); of its content if built in Python. Made
        once (a study does not change; every result carries it)."""
        text = self.source or json.dumps(self.to_dict(), sort_keys=True, default=str)
        if self.changes:
            text += "\n# changes\n" + "\n".join(self.changes)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def _check_limit(self, name: str, where: str) -> None:
        """`name` is the limit of a constraint this study has switched on."""
        _check_limit_of(name, self.limits, self.constraints, where)

    def value(self, name: str) -> float:
        if name in self.parameters:
            return self.parameters[name]
        if name in self.limits:
            return self.limits[name]
        raise KeyError(name)

    def to_dict(self) -> dict:
        return {
            "study": {"name": self.name, "law": self.law, "objective": list(self.objective)},
            "parameters": dict(self.parameters),
            "variables": {k: {"lower": v.lower, "upper": v.upper, **({"start": v.start} if v.start is not None else {})}
                          for k, v in self.variables.items()},
            "constraints": {**{g: {**{k: self.limits[k] for k in GROUP_LIMITS[g] if k in self.limits},
                                   **(self.targets[g].to_table() if g in self.targets else {})}
                               for g in self.constraints},
                            **{g: {k: self.limits[k] for k in ks} for g, ks in ROUTE_GROUPS.items()
                               if all(k in self.limits for k in ks)}},
            "pareto": {"points": self.front_points, **({"refine": self.front_refine}
                                                       if self.front_refine is not None else {}),
                       "front": [{"objectives": list(f.objectives), "limits": dict(f.limits),
                                  **({"points": f.points} if f.points else {})}
                                 for f in (*self.fronts, *self.reliability_fronts)]},
            **({"uncertain": self.uncertain.to_table()} if self.uncertain is not None else {}),
            **({"rows": {r.name: r.to_toml() for r in self.rows}} if self.rows else {}),
        }

    @classmethod
    def from_toml(cls, path: str | Path) -> Study:
        """A study file, or the text of one (a str of several lines, e.g. ``study.to_toml()``)."""
        if isinstance(path, str) and "\n" in path:
            try:
                data = tomllib.loads(path)
            except tomllib.TOMLDecodeError as err:
                raise InputError(f"study text: not valid TOML ({err})") from None
            return cls.from_dict(data, source=path)
        if not isinstance(path, (str, Path)) or isinstance(path, str) and not path.strip():
            raise InputError(f"from_toml: path={path!r} is not the path of a study file (a str or Path)")
        path = Path(path)
        try:
            text = path.read_bytes().decode("utf-8")
        except OSError as err:
            raise InputError(f"{path}: cannot read the study file ({err.strerror})") from None
        except UnicodeDecodeError as err:
            raise InputError(f"{path}: not a UTF-8 text file (byte {err.start}: {err.reason}); "
                             "save the study file as UTF-8") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise InputError(f"{path}: not valid TOML ({err})") from None
        return cls.from_dict(data, source=text, path=str(path))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "", path: str = "") -> Study:
        if not isinstance(data, Mapping):
            raise InputError(f"from_dict: data={data!r} is not a mapping of sections "
                             f"({', '.join(SECTIONS)}), e.g. tomllib.load(file)")
        for key in data:
            if key not in SECTIONS:
                raise InputError(unknown_name(key, SECTIONS, "section"))
        head = _table(data, "study", "study")
        _only(head, ("name", "law", "objective"), "study")
        law = head.get("law", "given")
        if not isinstance(law, str) or law not in LAWS:
            raise InputError(f"study.law={law!r}: unknown cutting law (valid: {', '.join(LAWS)})")
        title = head.get("name", Path(path).stem or "study")
        if not isinstance(title, str):
            raise InputError(f"study.name={title!r}: expected a string")
        objective = _objectives(head.get("objective", ["mass", "T_act"]), "study.objective")
        reliability_targets.check_objectives(objective)

        parameters = dict(DEFAULTS)
        given = _table(data, "parameters", "parameters")
        for key, value in given.items():
            _check_known(key, f"parameters.{key}", what="parameter")
            parameters[key] = _parse_checked(key, value, f"parameters.{key}")
        variables: dict[str, Variable] = {}
        for name, spec in _table(data, "variables", "variables").items():
            key = f"variables.{name}"
            _check_known(name, key, what="variable")
            if name in given:
                raise InputError(f"{key}: {name} is also given under [parameters]; give it once")
            if not isinstance(spec, (Mapping, int, float, str)) or isinstance(spec, bool):
                raise InputError(f"{key}={spec!r}: expected a value or a table of lower, upper (start)")
            if isinstance(spec, Mapping) and "value" not in spec:
                variables[name] = _variable(name, spec, key)
                parameters.pop(name, None)
            else:
                value = spec["value"] if isinstance(spec, Mapping) else spec
                if isinstance(spec, Mapping):
                    _only(spec, ("value",), key)
                parameters[name] = _parse_checked(name, value, key)

        groups, limits, targets = [], {}, {}
        for group, spec in _table(data, "constraints", "constraints").items():
            key = f"constraints.{group}"
            if group not in GROUPS and group not in ROUTE_GROUPS:
                raise InputError(unknown_name(group, (*GROUPS, *ROUTE_GROUPS), "constraint", key))
            spec = {} if spec is True else ({"enabled": False} if spec is False else _table({group: spec}, group, key))
            target = reliability_targets.take_target(spec, key)  # beta_target / pf_target, removed from spec
            if target is not None:
                targets[group] = target
            _only(spec, ("enabled", *{**GROUP_LIMITS, **ROUTE_GROUPS}[group]), key)
            enabled = spec.pop("enabled", True)
            if not isinstance(enabled, bool):
                raise InputError(f"{key}.enabled={enabled!r}: expected true or false")
            if not enabled:
                if group in ALWAYS_ON:
                    raise InputError(f"{key}.enabled: {group} is geometry and cannot be switched off")
                continue
            if group in ROUTE_GROUPS:  # a limit of the route (robust sizing), not a row of one design
                for lim in ROUTE_GROUPS[group]:
                    if lim not in spec:
                        raise InputError(f"{key}.{lim}: missing limit ({quantity(lim).label})")
            else:
                groups.append(group)
            for lim, value in spec.items():
                limits[lim] = _parse_checked(lim, value, f"{key}.{lim}")
        for group in ALWAYS_ON:
            if group not in groups:
                groups.append(group)
        pareto = _table(data, "pareto", "pareto")
        _only(pareto, ("front", "points", "refine"), "pareto")
        points = _points(pareto.get("points", 25), "pareto.points")
        refine = _refine(pareto["refine"], "pareto.refine") if "refine" in pareto else None
        fronts = []
        front_specs = pareto.get("front", [])
        if not isinstance(front_specs, list):
            raise InputError("pareto.front: expected an array of tables ([[pareto.front]])")
        for k, spec in enumerate(front_specs):
            key = f"pareto.front[{k}]"
            if not isinstance(spec, Mapping):
                raise InputError(f"{key}: expected a table with objectives (and limits, points)")
            _only(spec, ("objectives", "limits", "points"), key)
            objectives = _objectives(spec.get("objectives", []), f"{key}.objectives")
            if not 2 <= len(objectives) <= 3:
                raise InputError(f"{key}.objectives: {list(objectives)} must name 2 or 3 objectives")
            front_limits = {}
            for lim, value in _table(spec, "limits", f"{key}.limits").items():
                _check_limit_of(lim, limits, groups, f"{key}.limits.{lim}")
                front_limits[lim] = _parse_checked(lim, value, f"{key}.limits.{lim}")
            fronts.append(FrontSpec(objectives, front_limits,
                                    _points(spec["points"], f"{key}.points") if "points" in spec else None))
        # fronts against a row's reliability index ("beta:ROW") are reliability-based sizing's
        reliability_fronts = tuple(reliability_targets.parse_front(f, f"pareto.front[{k}]")
                                   for k, f in enumerate(fronts) if reliability_targets.is_front(f.objectives))
        fronts = [f for f in fronts if not reliability_targets.is_front(f.objectives)]

        compare = None
        if "compare" in data:
            spec = _table(data, "compare", "compare")
            _only(spec, ("label", "design"), "compare")
            design = _table(spec, "design", "compare.design")
            for name, value in design.items():
                _check_known(name, f"compare.design.{name}", what="variable")
                _parse_checked(name, value, f"compare.design.{name}")
            label = spec.get("label", "compared design")
            if not isinstance(label, str):
                raise InputError(f"compare.label={label!r}: expected a string")
            compare = (label, design)

        uncertain = parse_uncertain(data["uncertain"], parameters) if "uncertain" in data else None
        study = cls(name=title, law=law, parameters=parameters,
                    variables=variables, constraints=tuple(groups), limits=limits, objective=objective,
                    fronts=tuple(fronts), front_points=points, front_refine=refine, compare=compare,
                    source=source, path=path,
                    uncertain=uncertain, targets=targets, reliability_fronts=reliability_fronts)
        study.validate()
        reliability_targets.checked(study)
        if "rows" in data:  # the study's own rows: expressions over registered names (trenchopt.expressions)
            from .expressions import parse_rows

            study = dataclasses.replace(study, rows=parse_rows(data["rows"], study.names_available(), _BUILT_IN_ROWS))
        if compare:
            study.compared_design()
        if "scenario" in data:  # a scenario set is data of its own: parsed and checked there
            from .scenarios import parse_scenarios

            study = dataclasses.replace(study, scenarios=parse_scenarios(data["scenario"], study))
        return study

    def compared_design(self) -> Study:
        """The study with its [compare] design fixed (every variable set): checked at load, so a
        design that misses a variable fails before any optimisation."""
        label, design = self.compare
        missing = [k for k in self.variables if k not in design]
        if missing:
            raise InputError(f"compare.design.{missing[0]}: missing; the compared design sets every variable of "
                             f"the study ({', '.join(self.variables)})")
        fixed = self
        for name, value in design.items():
            try:
                fixed = fixed.fix(name, value)
            except InputError as err:
                raise InputError(f"compare.design: {err}") from None
        return fixed

    def _check_integer_box(self) -> None:
        ranges = {k: self.variables[k] for k in INTEGERS if k in self.variables}
        choices = math.prod(int(v.upper) - int(v.lower) + 1 for v in ranges.values())
        if choices > MAX_INTEGER_CHOICES:
            box = " x ".join(f"{k} in [{v.lower:g}, {v.upper:g}]" for k, v in ranges.items())
            raise InputError(f"variables.{', variables.'.join(ranges)}: {box} are {choices:,} integer choices, "
                             f"valid is at most {MAX_INTEGER_CHOICES:,} (each may need an Ipopt solve): "
                             "narrow the bounds")

    def validated(self) -> Study:
        self.validate()
        return self

    def validate(self) -> None:
        """Every input the model needs is fixed or free; every enabled limit is given."""
        needed = COMMON + FORCE_CONSTANTS[self.law] + LOADS["mass_model"] + ("T_act",)
        known = set(self.parameters) | set(self.variables)
        for name in needed:
            if name not in known:
                raise InputError(f"{name}: missing (give it under [parameters] or [variables]); "
                                 f"{quantity(name).label}, {quantity(name).range_text()}")
        extra = [k for k in known if k not in needed]
        if extra:
            why = _NOT_READ.get(extra[0], "its inputs: " + ", ".join(needed))
            raise InputError(f"{extra[0]}: not an input of law={self.law} with the mass model ({why})")
        for group in self.constraints:
            for lim in GROUP_LIMITS[group]:
                if lim not in self.limits:
                    raise InputError(f"constraints.{group}.{lim}: missing limit ({quantity(lim).label})")
        lo, hi = self.limits.get("s_min_ratio"), self.limits.get("s_max_ratio")
        if lo is not None and hi is not None and lo > hi:
            raise InputError(f"constraints.spacing_ratio: inverted limits, s_min_ratio={lo:g} > s_max_ratio={hi:g}")
        self._check_integer_box()
        p = self.parameters
        d_var, R_max = self.variables.get("d"), (p["R"] if "R" in p else self.variables["R"].upper)
        if d_var is not None and d_var.upper > 2.0 * R_max:
            raise InputError(f"variables.d.upper={d_var.upper:g}: out of range, valid is d <= 2*R_max = "
                             f"{2 * R_max:g} [m] (d <= 2R; R_max = {R_max:g} m)")
        if "d" in p and "R" in p and p["d"] > 2.0 * p["R"]:
            raise InputError(f"d={p['d']:g}: out of range, valid is 0 < d <= 2R = {2 * p['R']:g} [m] (R fixed)")
        if "d" in p and "R" in self.variables and p["d"] > 2.0 * self.variables["R"].upper:
            raise InputError(f"d={p['d']:g}: out of range, valid is d <= 2*R.upper = "
                             f"{2 * self.variables['R'].upper:g} [m]")
        if "rho_ballast" in p and "rho_water" in p and p["rho_ballast"] <= p["rho_water"]:
            raise InputError(f"parameters.rho_ballast={p['rho_ballast']:g}: out of range, valid is rho_ballast > "
                             f"rho_water = {p['rho_water']:g} [kg/m^3]")
        self._check_expressions()

    def _check_expressions(self) -> None:
        """The study's own rows and expression objectives read only names it has a value of."""
        objectives = [*self.objective, *(o for f in self.fronts for o in f.objectives)]
        if not self.rows and all(o.lstrip("-").isidentifier() for o in objectives):
            return
        from .expressions import check_available, compile_expression, objective_expressions

        available = self.names_available()
        for text in objective_expressions(objectives):
            check_available(compile_expression(text).names, available, f"objective {text!r}")
        for row in self.rows:
            check_available(row.names, available, f"rows.{row.name}")


_BUILT_IN_ROWS = {*GROUPS, *(r.name for rows in GROUPS.values() for r in rows)}


def _toml_value(name: str, value: float):
    """An SI value as a study file writes it: a number with the SI unit (an integer as an integer)."""
    q = quantity(name)
    if q.integer and float(value).is_integer():
        return int(value)
    return f"{float(value)!r} {q.unit}" if q.unit else float(value)


_NOT_READ = {
    **{k: "the mass model computes the weights and buoyancies from mass, M_v0, rho_r_eq, beta_v, beta_r, "
          "rho_ballast" for k in LOADS["direct"]},
    "k_theta": "law specific_energy sets k_theta = e_c*(B/m)*r; give e_c, or law = \"given\"",
    "e_c": "law given reads k_theta; give it, or law = \"specific_energy\"",
    "k_R": "k_R = K*k_theta; give K",
}


def _table(data: Mapping, key: str, where: str) -> dict:
    """data[key] as a dict ({} if absent); anything but a table is an InputError."""
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise InputError(f"{where}={value!r}: expected a table")
    return dict(value)


def _objectives(value, where: str) -> tuple[str, ...]:
    """A list of distinct objective names."""
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value) or not value:
        raise InputError(f"{where}={value!r}: expected a list of names, e.g. [\"mass\", \"T_act\"]")
    for k, name in enumerate(value):
        if name in value[:k]:
            raise InputError(f"{where}: {name!r} is named twice (each objective once)")
        _check_objective(name, where)
    return tuple(value)


def _check_limit_of(name: str, limits: Mapping, groups, where: str) -> None:
    """`name` is a limit of a constraint switched on (one of `groups`, with `limits` given)."""
    if name == "T_act":
        raise InputError(f"{where}: T_act is a design variable, not a limit (fix or free it)")
    if name not in LIMIT_NAMES:
        raise InputError(unknown_name(name, LIMIT_NAMES, "limit", where))
    group = next(g for g, names in {**GROUP_LIMITS, **ROUTE_GROUPS}.items() if name in names)
    if group in ROUTE_GROUPS:
        return  # a limit of the route is switched on by giving it
    if group not in groups or name not in limits:
        raise InputError(f"{where}: the {group} constraint that reads {name} is switched off in this study "
                         f"(switched on: {', '.join(groups)})")


def _refine(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 500:
        raise InputError(f"{where}={value!r}: out of range, valid is integer 0 <= refine <= 500 "
                         "(0: no refinement of the grid)")
    return value


def _points(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 3 <= value <= 500:
        raise InputError(f"{where}={value!r}: out of range, valid is integer 3 <= points <= 500")
    return value


def _only(spec: Mapping, allowed, where: str) -> None:
    for key in spec:
        if key not in allowed:
            raise InputError(unknown_name(key, allowed, "key", f"{where}.{key}"))


def _check_known(name, where: str, what: str = "input", limits: bool = False) -> None:
    """`name` is a model input or T_act (or, with `limits`, a constraint limit); `where` starts the
    message ("parameters.k_thetta", "fix Rx")."""
    valid = (*DESIGN_NAMES, *LIMIT_NAMES) if limits else DESIGN_NAMES
    if not isinstance(name, str) or name not in valid:
        raise InputError(unknown_name(name, valid, what, where))


def _check_objective(name: str, where: str) -> None:
    if reliability_targets.is_front((name,)):
        return  # a reliability index: checked with its front (uncertainty.targets.parse_front)
    base = name[1:] if name.startswith("-") else name
    if base not in OUTPUTS and base != "T_act" and not base.isidentifier():  # an expression ("P_T/vdot")
        from .expressions import check_objective

        return check_objective(name, where)
    if name not in OBJECTIVE_NAMES and base not in OUTPUTS and base != "T_act":
        guess = nearest(name, (*OBJECTIVE_NAMES, *OUTPUTS))
        hint = f"did you mean {guess}? " if guess else ""
        raise InputError(f"{where}: {name!r} is not an objective ({hint}valid: {', '.join(OBJECTIVE_NAMES)}, "
                         "or a model output, '-' to maximise)")


def _parse_checked(name: str, value: Any, where: str) -> float:
    return parse_in_range(name, value, where)


def _variable(name: str, spec: Mapping, where: str) -> Variable:
    """A free variable from {lower, upper[, start]}: both bounds given, within the quantity's
    valid range, and in order."""
    _only(spec, ("lower", "upper", "start"), where)
    q = quantity(name)
    missing = [k for k in ("lower", "upper") if k not in spec]
    if missing:
        raise InputError(f"{where}: give {' and '.join(missing)} (valid is {q.range_text()})")
    lower = _parse_checked(name, spec["lower"], f"{where}.lower")
    upper = _parse_checked(name, spec["upper"], f"{where}.upper")
    if lower > upper:
        raise InputError(f"{where}: inverted bounds, lower={lower:g} > upper={upper:g}")
    start = _parse_checked(name, spec["start"], f"{where}.start") if "start" in spec else None
    if start is not None and not lower <= start <= upper:
        raise InputError(f"{where}.start={start:g}: outside [{lower:g}, {upper:g}]")
    return Variable(name, lower, upper, start)
