"""A fixed step a dry contact can carry, checked before a rig run starts.

The dry laws' force is explicit in the step (velocity Verlet on the staggered grid,
docs/physics.md section 9.7): on a contact of stiffness k = dF/dxi between spheres of
reduced mass m it maps the overlap like a harmonic mode of omega = sqrt(k/m), whose
eigenvalues leave the unit circle for omega dt > 2.  Touch is located at every step
policy (docs/physics.md section 9.6), so a contact always starts at zero overlap and is
then integrated by the fixed step: past omega dt = 2 the contact gains energy step by step
and the run ends in runaway energy (or MuJoCo's reset) instead of a result.  The law's
stiffness is taken at its estimated maximum overlap at the impact speed (``overlap_scale``,
where a Hertz-type law is stiffest), in its state before loading; the dashpot is left out
(it is applied implicitly, F = F0 / (1 + c h-/m): it does not lower the limit).  This is
taken for all of a rig's contacts loaded at once (a sphere between two neighbours has
the stiffer mode of the chain, :func:`contact_mode_omega`): an upper bound, so a step it
allows is stable, though at a few steps per contact not accurate (a verified run refines).
"""
from __future__ import annotations

import math

from stokes_cradle.forces.dry import dry_law
from stokes_cradle.scenes.params import ParameterError

#: semi-implicit Euler / velocity Verlet on a harmonic mode is stable for omega dt <= 2
CONTACT_OMEGA_DT = 2.0


def contact_omega(pm, v_ref: float) -> float:
    """omega = sqrt(k(xi_max) / m) (rad/s) of dry pair model ``pm`` at approach speed
    ``v_ref`` (m/s): k = dF/dxi (N/m) of its law at the estimated maximum overlap xi_max (m),
    m the pair's reduced mass (kg)."""
    law = dry_law(pm.law)
    v = max(v_ref, 1e-6)
    xi_max = law.overlap_scale(pm.law_params, v)
    k = law.stiffness(xi_max, law.initial_state(), pm.law_params)
    return math.sqrt(k / pm.m) if k > 0.0 else 0.0


def contact_mode_omega(models, v_ref: float) -> tuple[float, int]:
    """(omega_max (rad/s), the body it is largest at) of all dry contacts loaded at once:
    Gershgorin's bound on the largest eigenvalue of M^-1/2 K M^-1/2 (K the contacts'
    stiffness matrix, M the sphere masses), omega_max^2 <= max over bodies b of
    sum_p k_p (1/M_b + 1/sqrt(M_b M_c)) over the contacts p = (b, c) at b: k/m for one
    pair, 2k/m for a sphere between two equal ones (a chain of equal spheres: 3k/(2m)
    for three, up to 2k/m for a long one)."""
    load: dict[int, float] = {}
    laws: dict[int, str] = {}
    for pm in models:
        if pm.kind != "dry" or pm.law is None:
            continue
        k = contact_omega(pm, v_ref) ** 2 * pm.m
        for b, Mb, Mc in ((pm.i, pm.Mi, pm.Mj), (pm.j, pm.Mj, pm.Mi)):
            load[b] = load.get(b, 0.0) + k * (1.0 / Mb + 1.0 / math.sqrt(Mb * Mc))
            laws[b] = pm.law
    if not load:
        return 0.0, -1
    body = max(load, key=load.get)
    return math.sqrt(load[body]), body


def check_fixed_contact_step(settings, models, v_ref: float) -> None:
    """A fixed step past omega dt = 2 of the dry contacts' stiffest mode
    (:func:`contact_mode_omega`) is refused with one line naming --dt, the sphere, omega
    and the stable limit (s)."""
    if settings.policy != "fixed":
        return
    dt = settings.dt_fixed
    w, body = contact_mode_omega(models, v_ref)
    if w * dt > CONTACT_OMEGA_DT:
        law = next(pm.law for pm in models if pm.kind == "dry" and body in (pm.i, pm.j))
        raise ParameterError(
            f"option --dt={dt:g} s is not allowed with the fixed policy: the explicit {law} contact force on "
            f"sphere {body + 1} is unstable for omega dt > 2 (its stiffest contact mode omega = {w:.4g} rad/s at "
            f"the impact speed {v_ref:.3g} m/s): allowed range up to {CONTACT_OMEGA_DT / w:.3g} s, "
            f"or --dt-policy adaptive")
