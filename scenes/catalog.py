"""The catalog of named scenes and the source's cases as presets.

Scenes: ``newtons-cradle`` (dry, ch. 2), ``stokes-cradle`` (three wet spheres, ch. 3-4),
``wet-pair`` (two wet spheres head-on, ch. 3.4/5.4.1), ``oblique-pendulum`` (ch. 5, 6.3),
``oblique-free`` (ch. 6.4).  Presets: Table 3.2 (``hmu_cs_tk`` ... ``lmu_ss_tn``),
``ch4_reduced_bridge`` (ch. 4), ``fig4.3`` (ch. 4, Fig. 4.3), Table 5.1 cases, ``fig6.2``,
``fig6.3``; the presets' values are read from the shipped scene files
``scenes/files/<scene>/<preset>.toml`` (:mod:`stokes_cradle.scenes.shipped_files`).  Every value is SI (lengths in m, viscosity in Pa s, pressure in Pa) except
``theta0`` in degrees.
"""
from __future__ import annotations

from dataclasses import replace

from stokes_cradle.forces.dry_names import DRY_LAW_NAMES
from stokes_cradle.forces.lubrication import P_ATM
from stokes_cradle.scenes.film_model import MODELS, P_GT_MODES
from stokes_cradle.scenes.params import Param, ParameterError, UsageError, shown
from stokes_cradle.scenes.shipped_files import PresetShelf
from stokes_cradle.scenes.spec import SceneDef, SceneSpec


def _f(name, default, unit, doc, lo=None, hi=None):
    return Param(name, default, unit, doc, "float", lo, hi)


def _choice(name, default, doc, choices):
    return Param(name, default, "-", doc, "choice", choices=tuple(choices))


def _bool(name, default, doc):
    return Param(name, default, "-", doc, "bool")


def _int(name, default, doc, lo, hi):
    return Param(name, default, "-", doc, "int", lo, hi)


def _striker():
    """A striker of another size or density than the targets (the line scenes)."""
    return (
        _f("striker_radius", None, "m", "striker radius R_1 (default: radius, the targets'); the first pair then has "
           "a = R_1 R/(R_1 + R)", 1e-6, 0.1),
        _f("striker_density", None, "kg/m^3", "striker density (default: the material's); its mass M_1 = "
           "4/3 pi R_1^3 rho_1, the first pair's m = M_1 M/(M_1 + M)", 100.0, 2e4),
    )


# ---- parameter groups shared by scenes ----
def _spheres(material="chrome", radius=0.0127):
    return (
        _choice("material", material, "sphere material: sets density, E, nu, Y and the default e_dry",
                ("chrome", "stainless", "glass")),
        _f("radius", radius, "m", "sphere radius R, every sphere's unless striker_radius is set (reduced radius "
           "a = R/2 for equal spheres; a = R against the plate of wet-wall)", 1e-6, 0.1),
        _f("e_dry", None, "-", "dry restitution coefficient at rebound (default: the material's)", 0.0, 1.0),
    )


def _impact(v_imp):
    return (
        _f("v_imp", v_imp, "m/s", "impact speed: relative speed at first film contact (give v_imp or St)", 1e-5, 10.0),
        _f("St", None, "-", "Stokes number m v0/(6 pi mu a^2) instead of v_imp (normal St_n for oblique scenes)", 1e-4, 1e5),
    )


def _film(mu, x_b, p_gt, elastohydro=True):
    return (
        _f("mu", mu, "Pa s", "liquid viscosity", 1e-4, 1e4),
        _f("x_b", x_b, "m", "roughness: rebound when the gap reaches x_b", 1e-10, 1e-3),
        _f("p_gt", p_gt, "Pa", "glass-transition pressure of the oil (rebound when the axis pressure reaches it)", 2e5, 1e12),
        _choice("x_gt_form", "exact", "glass-transition gap: exact root of eq. 3.4, or the small-gap form of ch. 6",
                ("exact", "small_gap")),
        _bool("elastohydro", elastohydro, "use the elastohydrodynamic rebound length x_r (eq. 5.14; needs E and nu)"),
        _f("rho_l", 970.0, "kg/m^3", "liquid density (for the gap Reynolds number)", 1.0, 2e4),
        _f("sigma", 0.02, "N/m", "surface tension (for Ca, Ce and the capillary bridge)", 1e-4, 1.0),
    ) + _film_variants()


def _film_variants():
    """Issue 18's variants of the film (docs/physics.md section 4.10), each off by default."""
    return (
        _choice("p_gt_mode", "fixed", "where p_gt comes from: fixed = the p_gt parameter (source), per_oil = the "
                "oil's row of the per-oil table (ch. 5.4.4), law = p_gt_ref (mu/12 Pa s)^p_gt_exponent",
                P_GT_MODES),
        _f("p_gt_ref", 12e6, "Pa", "p_gt of the 12 Pa s oil in p_gt_mode=law", 2e5, 1e12),
        _f("p_gt_exponent", 0.0, "-", "viscosity exponent of the p_gt law (p_gt_mode=law)", -5.0, 5.0),
        _f("barus_alpha", 0.0, "1/Pa", "Barus pressure-viscosity coefficient, mu = mu0 exp(alpha p) (eq. 1.10); "
           "enters the rebound criterion (0 = constant viscosity)", 0.0, 1e-6),
    ) + _model()


def _model():
    return (_choice("model", "source", "film model: source (the dissertation's) or calibrated (fitted global values "
                    "of scenes/data/calibrated.toml; replaces p_gt's rule and barus_alpha)", MODELS),)


def _cavitation():
    return (_f("p_cav", None, "Pa", "film's pressure limit on separation (absolute; unset = -inf = the full film; "
               "p_atm = no outbound resistance); rig runs with it take the Python loop", -1e10, P_ATM),)


#: shortest V string (m): the V's pivots are 2 x 0.165 m apart (ch. 3.3, scenes/rig_builder.py),
#: and the builder needs the arm sqrt(L^2 - 0.165^2) of at least 1.01 x 0.165 m of string
V_STRING_MIN = 0.1667


def _strings(length=1.0, v_strings=True):
    shortest = V_STRING_MIN if v_strings else 0.05
    where = ("string length, pivot to sphere centre (a V of two strings from pivots 0.33 m apart)" if v_strings
             else "string length, pivot to sphere centre (one string per sphere; above the radius)")
    return (
        _f("string_length", length, "m", where, shortest, 10.0),
        _f("string_stiffness", 1200.0, "N/m", "string stiffness (pull only)", 1.0, 1e8),
        _choice("start", "release", "engine start: striker released from rest on its arc, or placed at first contact with v_imp",
                ("release", "contact")),
    )


def _oblique():
    return (
        _f("theta0", 0.0, "deg", "impact angle between the relative velocity and the line of centres", 0.0, 89.0),
        _choice("tangential_gap", "frozen", "gap in the tangential log ln(2a/x): frozen at x0 (source) or instantaneous",
                ("frozen", "instantaneous")),
        _bool("published_factors", False,
              "reproduce the source's figures: sphere mass in centrifugal/Coriolis terms, printed 4 pi a sigma capillary prefactor"),
        _choice("geometry", "exact", "theory's sphere distance: exact = centre distance 4a + x (inertia, centrifugal "
                "term, lever of the film force), contact = 4a as the source prints (eqs 5.9-5.12); rig engines: exact only",
                ("exact", "contact")),
        _f("arrest_fraction", 0.01, "-", "a pair counts as arrested when |v_n| falls below this fraction of its initial v_n", 1e-6, 0.5),
    )


#: the thickest film the lubrication forms accept, as a fraction of the sphere radius: the
#: thin-gap (Reynolds) forms of the film force hold for x << R; a film thicker than the
#: sphere (x0 > R) is outside them, and the rig engines go unstable on it in their first
#: steps (oblique-free with x0 = 1 mm on 0.1 mm beads)
FILM_RADIUS_MAX = 1.0


def _check_film(values, x0_names):
    radius = values.get("radius")
    for name in x0_names:
        if radius is not None and values[name] > FILM_RADIUS_MAX * radius:
            raise ParameterError(
                f"parameters {name}={values[name]:g} m and radius={radius:g} m are not allowed together: "
                f"the film must be no thicker than the sphere radius ({name} <= {FILM_RADIUS_MAX:g} R = "
                f"{FILM_RADIUS_MAX * radius:g} m; lubrication theory needs a film thinner than the sphere) (unit: m)",
                parameter=name, value=f"{values[name]:g}", allowed=f"1e-09 to {FILM_RADIUS_MAX * radius:g} m "
                f"(at most the radius R = {radius:g} m)", unit="m")
        if values[name] <= values["x_b"]:
            raise ParameterError(
                f"parameters {name}={values[name]:g} m and x_b={values['x_b']:g} m are not allowed together: "
                f"the film thickness {name} must be above the roughness x_b (unit: m)"
            )


def _check_stokes(values):
    _check_film(values, ("x0_12", "x0_23"))
    if values["xf_23"] < values["x0_23"]:
        raise ParameterError(
            f"parameter xf_23={values['xf_23']:g} is not allowed: it must be at least x0_23={values['x0_23']:g} m (unit: m)"
        )


def _check_single_strings(values):
    """A single string runs from its pivot to the sphere's centre: the pivot must be outside
    the sphere, L > R."""
    if values.get("strings", True) and values["string_length"] <= values["radius"]:
        raise ParameterError(
            f"parameters string_length={values['string_length']:g} m and radius={values['radius']:g} m are not "
            "allowed together: the string runs from its pivot to the sphere's centre, so it must be longer than "
            "the radius (unit: m)")


def _check_oblique_pendulum(values):
    _check_film(values, ("x0",))
    _check_single_strings(values)


def _check_wet_pair(values):
    _check_film(values, ("x0",))
    if values.get("xf") is not None and values["xf"] < values["x0"]:
        raise ParameterError(
            f"parameter xf={values['xf']:g} is not allowed: it must be at least x0={values['x0']:g} m (unit: m)"
        )


NEWTONS_CRADLE = SceneDef(
    name="newtons-cradle",
    doc="Dry Newton's cradle: a striker hits two resting targets (touching or gapped), ch. 2",
    params=_spheres("chrome")[:2] + (
        _f("e_dry", None, "-", "restitution of the hard-sphere series (law=hard only; default the material's: "
           "chrome 0.99, stainless 0.90 - ch. 2 uses 0.88); the soft laws take Table 2.3", 0.0, 1.0),
        _choice("law", "hertz", "dry contact law (hard = the hard-sphere series of binary collisions)",
                DRY_LAW_NAMES + ("hard",)),
        _f("v_imp", 0.5, "m/s", "striker speed at first contact", 1e-4, 10.0),
        _f("gap_23", 0.0, "m", "surface gap between neighbouring targets (0 = touching; every target pair)",
           0.0, 0.05),
        _int("n_spheres", 3, "number of spheres in the line: the striker and n - 1 targets", 2, 7),
    ) + _striker() + _strings() + (_choice("model", "source", "film model (source | calibrated): the dry cradle has "
                                           "no film, both name the same model", MODELS),),
    interactions=("dry_contact",),
)

STOKES_CRADLE = SceneDef(
    name="stokes-cradle",
    doc="Stokes's cradle: three oil-coated spheres in a line, the targets joined by a liquid bridge, ch. 3-4",
    params=_spheres("chrome") + _impact(0.4) + _film(12.0, 1e-6, 5.5e8) + (
        _f("x0_12", 412e-6, "m", "film thickness between striker and first target at first contact", 1e-9, 0.01),
        _f("x0_23", 10e-6, "m", "gap between the two targets (liquid-bridged)", 1e-9, 0.01),
        _f("xf_23", 1534e-6, "m", "x_excess: film end for the 2-3 pair (bridge volume over one cap, eqs 3.5-3.7); "
           "every target pair", 1e-9, 0.05),
        _choice("three_body", "binary", "theory's three-body treatment: binary = the source's series of binary "
                "collisions, simultaneous = both films integrated at once (the rig engines are always simultaneous)",
                ("binary", "simultaneous")),
        _int("n_spheres", 3, "number of wet spheres in the line: the striker and n - 1 bridged targets", 3, 5),
    ) + _cavitation() + _striker() + _strings(),
    interactions=("normal_lubrication", "rebound_criteria", "dry_restitution"),
    check=_check_stokes,
)

WET_PAIR = SceneDef(
    name="wet-pair",
    doc="Two oil-coated spheres colliding head-on on pendulum strings (or free), ch. 3.4 and 5.4.1",
    params=_spheres("chrome") + _impact(0.1) + _film(12.0, 1e-6, 12e6) + (
        _f("x0", 420e-6, "m", "film thickness at first contact (= x_max for a fresh coating)", 1e-9, 0.01),
        _f("xf", None, "m", "film end x_f = x_max (default: x0)", 1e-9, 0.05),
        _bool("strings", True, "hang the spheres on strings (off: free spheres, no gravity)"),
    ) + _cavitation() + _striker() + _strings(),
    interactions=("normal_lubrication", "rebound_criteria", "dry_restitution"),
    check=_check_wet_pair,
)

WET_WALL = SceneDef(
    name="wet-wall",
    doc="A wet sphere against a fixed wetted plate (Barnocky and Davis 1988, Joseph et al. 2001, Gondret et al. "
        "2002): the wet pair with a = R, m = M",
    params=_spheres("chrome")[:2] + (
        _f("e_dry", None, "-", "dry restitution of the sphere on the plate at rebound (default: the material's)",
           0.0, 1.0),
    ) + _impact(0.1) + _film(12.0, 1e-6, 12e6) + (
        _f("x0", 420e-6, "m", "film thickness on the plate at first contact (= x_max for a fresh film)", 1e-9, 0.01),
        _f("xf", None, "m", "film end x_f = x_max (default: x0)", 1e-9, 0.05),
        _bool("gravity", True, "on: the sphere falls onto a horizontal plate (gravity -z, v_imp at first film "
              "contact); off: free flight onto the plate"),
    ) + _cavitation(),
    interactions=("normal_lubrication", "rebound_criteria", "dry_restitution"),
    check=_check_wet_pair,
)

OBLIQUE_PENDULUM = SceneDef(
    name="oblique-pendulum",
    doc="Oblique wet collision of two spheres on single strings from a rotated plate, ch. 5 and 6.3",
    params=_spheres("chrome") + _impact(0.1) + _film(12.0, 1e-6, 12e6) + (
        _f("x0", 420e-6, "m", "film thickness at first contact", 1e-9, 0.01),
        _bool("strings", True, "string tension on (eqs 5.6-5.7); off = the same pair with no strings"),
    ) + _oblique() + _strings(v_strings=False),
    interactions=("normal_lubrication", "tangential_lubrication", "rebound_criteria", "dry_restitution", "strings"),
    check=_check_oblique_pendulum,
)

OBLIQUE_FREE = SceneDef(
    name="oblique-free",
    doc="Free oblique wet collision with a pendular capillary bridge and its rupture, ch. 6.4",
    # x_r off by default: the source gives no E or nu for its glass beads (Fig. 6.3)
    params=_spheres("glass", 100e-6) + _impact(0.05) + _film(2.0, 0.2e-6, 20e6, elastohydro=False) + (
        _f("x0", 8e-6, "m", "film thickness at first contact (lubrication acts inside x0 only)", 1e-9, 0.01),
        _f("bridge_volume", 0.1, "-", "dimensionless bridge volume V* = V/R^3", 1e-4, 1.0),
        _f("contact_angle", 0.0, "deg", "liquid contact angle phi in the Mikami regression", 0.0, 60.0),
    ) + _oblique(),
    interactions=("normal_lubrication", "tangential_lubrication", "rebound_criteria", "dry_restitution", "capillary_bridge"),
    check=lambda v: _check_film(v, ("x0",)),
)

# ---- presets: read from the shipped files scenes/files/<scene>/<preset>.toml ----
# The files are the one source of the presets' values (docs/scene-files.md).  The tables
# below are the source's printed rows the files transcribe, kept for what is not a
# parameter (Table 3.2's experimental speed range, from which a preset's v_imp is the
# middle); tests/test_scenes.py checks the files against the printed numbers.
# Table 3.2 (ch. 3): glass-transition pressure 5.5e8 Pa for all.  lmu_ss_tn's x_excess
# prints "068" in the OCR: 868 um is our reading (docs/physics.md section 5).
TABLE_3_2 = {
    # name: (mu, steel, x0_12 um, x0_23 um, x_excess um, v_lo, v_hi)
    "hmu_cs_tk": (12.0, "chrome", 412, 10, 1534, 0.22, 0.65),
    "hmu_cs_tn": (12.0, "chrome", 310, 7, 1138, 0.23, 0.83),
    "hmu_ss_tk": (12.0, "stainless", 416, 10, 1577, 0.11, 1.8),
    "hmu_ss_tn": (12.0, "stainless", 313, 7, 1155, 0.11, 0.84),
    "lmu_cs_tk": (5.1, "chrome", 280, 10, 1106, 0.14, 0.55),
    "lmu_cs_tn": (5.1, "chrome", 202, 10, 892, 0.17, 0.87),
    "lmu_ss_tk": (5.1, "stainless", 295, 10, 1105, 0.11, 0.40),
    "lmu_ss_tn": (5.1, "stainless", 219, 10, 868, 0.19, 0.51),
}
# Table 5.1 (ch. 5.3.1): viscosity, coating thickness um, steel, radius mm; p_gt as Fig. 6.2.
TABLE_5_1 = {
    "lmu_x0med_ss_alarge": (5.12, 270, "stainless", 12.7),
    "lmu_x0small_ss_alarge": (5.12, 180, "stainless", 12.7),
    "mmu_x0med_cs_asmall": (12.0, 263, "chrome", 7.9),
    "mmu_x0large_cs_alarge": (12.0, 418, "chrome", 12.7),
    "mmu_x0large_ss_alarge": (12.0, 420, "stainless", 12.7),
    "mmu_x0med_cs_alarge": (12.0, 270, "chrome", 12.7),
    "mmu_x0med_ss_alarge": (12.0, 270, "stainless", 12.7),
    "hmu_x0xlarge_ss_alarge": (99.0, 850, "stainless", 12.7),
}

SCENES: dict[str, SceneDef] = {
    s.name: s for s in (NEWTONS_CRADLE, STOKES_CRADLE, WET_PAIR, WET_WALL, OBLIQUE_PENDULUM, OBLIQUE_FREE)
}
for _name, _scene in SCENES.items():  # the presets are read from their files when first asked for
    _shelf = PresetShelf(_name, [p.name for p in _scene.params])
    SCENES[_name] = replace(_scene, presets=_shelf.values, preset_docs=_shelf.docs)
NEWTONS_CRADLE, STOKES_CRADLE, WET_PAIR, WET_WALL, OBLIQUE_PENDULUM, OBLIQUE_FREE = SCENES.values()


def scene(name: str) -> SceneDef:
    """Look up a scene by name (UsageError naming the known ones)."""
    try:
        return SCENES[name]
    except KeyError:
        raise UsageError(f"unknown scene {shown(name)!r}; known: {', '.join(SCENES)}") from None


def resolve(name: str, preset: str | None = None, overrides=None) -> SceneSpec:
    """Shortcut: ``scene(name).resolve(preset, overrides)``."""
    return scene(name).resolve(preset, overrides)
