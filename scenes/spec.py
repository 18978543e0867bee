"""A scene definition (its declared parameters and presets) and a resolved scene spec.

:class:`SceneDef` is the catalog entry; :meth:`SceneDef.resolve` applies a preset and
``--set NAME=VALUE`` overrides, checks every value and the cross-parameter rules, and
returns a :class:`SceneSpec`: plain, picklable data that the theory and every engine
builder consume.
"""
from __future__ import annotations

import math
from dataclasses import field
from typing import Any, Callable, Mapping

from stokes_cradle.forces.geometry import reduced_mass, reduced_radius
from stokes_cradle.forces.materials import MATERIALS, Material
from stokes_cradle.forces.numbers import speed_from_stokes
from stokes_cradle.scenes.params import Param, ParameterError, UsageError, shown
from stokes_cradle.scenes.records import frozen_record


@frozen_record
class SceneSpec:
    """A fully resolved scene: ``values`` maps every declared parameter to its value."""

    scene: str
    values: Mapping[str, Any]
    preset: str | None = None
    interactions: tuple[str, ...] = ()
    #: a described rig (:class:`stokes_cradle.scenes.bodies.RigDescription`) this spec runs,
    #: None for a built-in scene (scenes/described.py)
    rig: Any = None

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def get(self, name: str, default: Any = None) -> Any:
        return self.values.get(name, default)

    # ---- derived quantities: the striker and the (equal) targets ----
    @property
    def material(self) -> Material:
        return MATERIALS[self.values["material"]]

    @property
    def radius(self) -> float:
        """The targets' radius R (m; every sphere's unless ``striker_radius`` is set)."""
        return float(self.values["radius"])

    @property
    def sphere_mass(self) -> float:
        """M = (4/3) pi R^3 rho (kg), a target's."""
        return self.material.sphere_mass(self.radius)

    @property
    def striker_radius(self) -> float:
        """The striker's radius R_1 (m): ``striker_radius``, else R."""
        value = self.values.get("striker_radius")
        return self.radius if value is None else float(value)

    @property
    def striker_mass(self) -> float:
        """The striker's mass M_1 = (4/3) pi R_1^3 rho_1 (kg), rho_1 = ``striker_density`` or the
        material's."""
        rho = self.values.get("striker_density")
        if rho is None:
            return self.material.sphere_mass(self.striker_radius)
        return 4.0 / 3.0 * math.pi * self.striker_radius**3 * float(rho)

    @property
    def unequal(self) -> bool:
        """True when the striker differs from the targets in size or density."""
        return self.values.get("striker_radius") is not None or self.values.get("striker_density") is not None

    @property
    def a(self) -> float:
        """Reduced radius of the first pair (m): R_1 R/(R_1 + R) (R/2 for equal spheres), or
        R_1 against a wall (``wet-wall``: the plate has infinite radius)."""
        if self.scene == "wet-wall":
            return self.striker_radius
        if not self.unequal:
            return reduced_radius(self.radius, self.radius)
        return reduced_radius(self.striker_radius, self.radius)

    @property
    def m(self) -> float:
        """Reduced mass of the first pair (kg): M_1 M/(M_1 + M) (M/2 for equal spheres), or
        M_1 against a wall (infinite mass)."""
        if self.scene == "wet-wall":
            return self.striker_mass
        if not self.unequal:
            return reduced_mass(self.sphere_mass, self.sphere_mass)
        return reduced_mass(self.striker_mass, self.sphere_mass)

    @property
    def e_dry(self) -> float:
        """Dry restitution: the ``e_dry`` parameter, else the material's (docs/physics.md section 8)."""
        value = self.values.get("e_dry")
        return self.material.e_dry if value is None else float(value)

    @property
    def theta0_rad(self) -> float:
        return math.radians(float(self.values.get("theta0") or 0.0))

    @property
    def v_imp(self) -> float:
        """Impact speed v0 (m/s), from ``v_imp`` or from ``St`` (normal Stokes number for
        oblique scenes: St_n = m v0 cos(theta0) / (6 pi mu a^2))."""
        if self.values.get("St") is not None:
            v0 = speed_from_stokes(float(self.values["St"]), self.m, float(self.values["mu"]), self.a)
            return float(v0) / math.cos(self.theta0_rad)
        return float(self.values["v_imp"])

    def with_values(self, **changes: Any) -> "SceneSpec":
        """A copy with some values replaced (no re-validation: for sweeps that already
        checked their axes)."""
        values = dict(self.values)
        values.update(changes)
        if "St" in changes and changes["St"] is not None:
            values["v_imp"] = None
        if "v_imp" in changes and changes["v_imp"] is not None:
            values["St"] = None
        return SceneSpec(self.scene, values, self.preset, self.interactions, self.rig)


@frozen_record
class SceneDef:
    """A named scene: its parameters, presets, the interactions it turns on, and a check
    of the rules that tie parameters together."""

    name: str
    doc: str
    params: tuple[Param, ...]
    presets: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    interactions: tuple[str, ...] = ()
    preset_docs: Mapping[str, str] = field(default_factory=dict)
    check: Callable[[dict], None] | None = None

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise UsageError(
            f"unknown parameter {shown(name)!r} for scene {self.name}; known: "
            + ", ".join(p.name for p in self.params)
        )

    def resolve(self, preset: str | None = None, overrides: Mapping[str, Any] | None = None, *,
                base: Mapping[str, Any] | None = None) -> SceneSpec:
        """Defaults, then the preset, then ``base`` (a scene file's parameters, applied as
        a preset's are), then overrides; every value parsed and range-checked."""
        values = {p.name: p.default for p in self.params}
        if preset is not None:
            if preset not in self.presets:
                raise UsageError(
                    f"unknown preset {shown(preset)!r} for scene {self.name}; known: "
                    + (", ".join(self.presets) or "none")
                )
            values.update(self.presets[preset])
        if base:
            values.update(base)
            # a file's St replaces its preset's v_imp and vice versa (as an override does)
            if base.get("St") is not None and "v_imp" not in base and "v_imp" in values:
                values["v_imp"] = None
            elif base.get("v_imp") is not None and "St" not in base and "St" in values:
                values["St"] = None
        overrides = dict(overrides or {})
        for name, raw in overrides.items():
            values[name] = self.param(name).parse(raw)
        # choosing St clears a preset's v_imp and vice versa; both set by the user is an error
        if "St" in overrides and "v_imp" in overrides and overrides["St"] is not None and overrides["v_imp"] is not None:
            raise ParameterError(
                f"parameters St={shown(overrides['St'])} and v_imp={shown(overrides['v_imp'])} are both set: "
                "give either v_imp (m/s) or St (-), not both"
            )
        if "St" in overrides and overrides["St"] is not None:
            values["v_imp"] = None
        elif "v_imp" in overrides and overrides["v_imp"] is not None:
            values["St"] = None
        parsed = _parsed_base(self, preset) if not base else None
        for p in self.params:  # presets are checked too
            if values[p.name] is not None:
                values[p.name] = (parsed[p.name] if parsed is not None and p.name not in overrides
                                  else p.parse(values[p.name]))
        if values.get("St") is None and "v_imp" in values and values.get("v_imp") is None:
            raise ParameterError("parameter v_imp is not set: give v_imp (m/s, > 0) or St (-, > 0)")
        if self.check is not None:
            self.check(values)
        spec = SceneSpec(self.name, values, preset, self.interactions)
        self._check_speed_from_stokes(spec)
        return spec

    def _check_speed_from_stokes(self, spec: SceneSpec) -> None:
        """St is an alternative input of v_imp: the speed it implies,
        v_imp = St 6 pi mu a^2 / (m cos theta0) (docs/physics.md section 2), must lie in
        v_imp's declared range like a v_imp given directly.  The error names St, the speed
        it implies and the St range that is allowed with the other parameters."""
        St = spec.get("St")
        names = [p.name for p in self.params]
        if St is None or "v_imp" not in names:
            return
        v_param = self.param("v_imp")
        St_param = self.param("St")
        v = spec.v_imp
        lo, hi = v_param.lo, v_param.hi
        if (lo is None or v >= lo) and (hi is None or v <= hi):
            return
        per_speed = float(St) / v  # St per (m/s): St is linear in v_imp
        st_lo = max(per_speed * lo, St_param.lo or 0.0)
        st_hi = min(per_speed * hi, St_param.hi or math.inf)
        how = (f"v_imp = St 6 pi mu a^2/(m cos theta0) with mu={float(spec['mu']):g} Pa s, a={spec.a:g} m, "
               f"m={spec.m:.4g} kg" + (f", theta0={float(spec.get('theta0') or 0.0):g} deg" if spec.get("theta0") else ""))
        allowed = (f"St {st_lo:.4g} to {st_hi:.4g} here" if st_lo <= st_hi
                   else f"no St in its own range {St_param.allowed()} gives an allowed v_imp here")
        raise ParameterError(
            f"parameter St={float(St):g} implies v_imp={v:.3g} m/s ({how}): allowed range "
            f"{v_param.allowed()}, i.e. {allowed}")


#: (id of a SceneDef, preset) -> (the SceneDef, the preset's items, every default-or-preset
#: value parsed): what :meth:`SceneDef.resolve` parses again for every point of a sweep
_BASE_PARSED: dict = {}


def _parsed_base(sdef: SceneDef, preset: str | None) -> dict | None:
    """``p.parse`` of every parameter's default, or its preset's value, remembered per scene
    and preset (a pure function of the frozen parameters and the preset's values, which are
    compared by identity, so a preset changed in place is parsed afresh); None if one of
    them fails to parse (resolve then parses each as before and raises where it did)."""
    items = tuple(sdef.presets[preset].items()) if preset is not None else ()
    hit = _BASE_PARSED.get((id(sdef), preset))
    if (hit is not None and hit[0] is sdef and len(hit[1]) == len(items)
            and all(a is c and b is d for (a, b), (c, d) in zip(hit[1], items))):
        return hit[2]
    values = {p.name: p.default for p in sdef.params}
    values.update(items)
    try:
        parsed = {p.name: p.parse(values[p.name]) if values[p.name] is not None else None for p in sdef.params}
    except ParameterError:
        return None
    if len(_BASE_PARSED) >= 64:
        _BASE_PARSED.clear()
    _BASE_PARSED[(id(sdef), preset)] = (sdef, items, parsed)
    return parsed
