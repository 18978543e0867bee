"""Rig -> MJCF text (MuJoCo 4), which a user can also open in MuJoCo's own viewer::

    python -c "from stokes_cradle.scenes.catalog import resolve; from stokes_cradle.scenes.rig_builder import rig_from_spec; \\
        from stokes_cradle.scenes.mujoco_builder import mjcf_from_rig; \\
        open('cradle.xml','w').write(mjcf_from_rig(rig_from_spec(resolve('stokes-cradle'))))"
    python -m mujoco.viewer --mjcf cradle.xml      # then load keyframe "start"

Model:

- each sphere is a free body (``<freejoint>``) whose frame origin is the sphere centre, with
  an explicit ``<inertial>``: mass M and the solid-sphere inertia (2/5) M R^2 on the diagonal;
- each string is a two-site spatial tendon from a world pivot site ``pivot_<string>`` to a
  site ``attach_<string>`` at the sphere centre (no torque), with a dead-band spring
  ``springlength="0 L"`` and ``stiffness`` k: force -k (d - L) for d > L, zero for
  0 <= d <= L, so it pulls and never pushes (the viewer draws slack strings as catenaries);
- sphere-sphere engine contacts are off (``contype = conaffinity = 0``): the run loop injects
  our pair laws as ``xfrc_applied``, so stepping the file alone (``python -m mujoco.viewer``)
  lets the striker pass through the targets; the file says so in its header comment.
  ``native_contacts=True`` turns MuJoCo's own soft contacts on with its default
  solref/solimp (a baseline for comparison, not our physics);
- ``<custom>``: the scene's parameters (``spec``; SI, angles in degrees) as ``<numeric>``
  (numbers, booleans as 0/1) and ``<text>`` (words) named ``param_<name>``, plus
  ``stokes_cradle_scene``, ``stokes_cradle_preset``, ``stokes_cradle_units`` and
  ``stokes_cradle_contacts``;
- a camera ``contact`` (fixed) on the first pair's contact point at first contact (for a
  release the striker's rest position at the bottom of its swing), about 6.5 radii away,
  side-on (from above and in front for oblique scenes);
- the Euler (semi-implicit) integrator: RK4 would hold ``xfrc_applied`` fixed over its four
  stages while the state moves, which gives wrong answers for state-dependent injected forces;
- a plate (``SphereBody.fixed``, scenes/rig.py) is a free body of very large mass held
  against gravity (``gravcomp="1"``), drawn as a thin box at its surface;
- zero damping everywhere (joints, tendons, no fluid model: density = viscosity = 0);
- units: SI, except for tiny spheres.  MuJoCo refuses bodies whose mass or inertia is below
  mjMINVAL = 1e-15 (the glass beads of Fig. 6.3, R = 100 um, have I = 4.2e-17 kg m^2), so
  :func:`model_units` picks a length unit l_u and mass unit m_u (powers of ten) that bring R
  and M to order one, *and* a time unit t_u = l_u / (1 m/s), so that the velocity unit stays
  1 m/s.  The time unit matters because MuJoCo flags any |qpos|, |qvel| or |qacc| above
  mjMAXVAL = 1e10 (``mju_isBad``, mujoco.h; ``mjWARN_BADQACC``) as unstable and resets the
  data: with time in s, a length unit of 1e-4 m turns the ~1e7 m/s^2 of a St_n ~ 0.1 bead
  impact into 1e11 model units, and the tangential lubrication's ~1e10 rad/s^2 spin-up is
  over the limit in any length unit.  With t_u = l_u the model accelerations are
  a l_u (linear, 1e7 m/s^2 -> 1e3) and alpha l_u^2 (angular, 1e10 rad/s^2 -> 1), velocities
  are the SI numbers and spins omega l_u.  The model then holds x/l_u, v t_u/l_u,
  omega t_u, M/m_u, I/(m_u l_u^2), g t_u^2/l_u, k t_u^2/m_u and the timestep dt/t_u; the
  stepper converts forces F t_u^2/(m_u l_u), torques T t_u^2/(m_u l_u^2), and positions,
  velocities, spins, time and steps back and forth (the run loop sees SI only).  The units
  are stated in a comment at the top of the MJCF;
- keyframe ``start`` holds the rig's initial positions and velocities (free-joint angular
  velocities are body-frame in qvel; the initial orientation is the identity, so they equal
  the world-frame ones here).
"""
from __future__ import annotations

import math
from dataclasses import replace

from stokes_cradle.scenes.rig import Rig, SphereBody, StringSpec

DEFAULT_TIMESTEP = 1e-4  #: s; the steppers set the timestep on every step anyway


def escape(text: str, entities: dict[str, str] | None = None) -> str:
    """``&``, ``<`` and ``>`` of ``text`` as XML entities, then each key of ``entities`` as
    its value: what :func:`xml.sax.saxutils.escape` does, without the import of
    ``xml.sax`` (it loads ``urllib.request``, ~20 ms of a MuJoCo run's start-up)."""
    text = text.replace("&", "&amp;").replace(">", "&gt;").replace("<", "&lt;")
    for key, value in (entities or {}).items():
        text = text.replace(key, value)
    return text


def _f(x: float) -> str:
    return repr(float(x))  # shortest round-trip text: the model reproduces the rig exactly


def _v(v) -> str:
    return " ".join(_f(c) for c in v)


def model_units(rig: Rig) -> tuple[float, float, float]:
    """(length unit, mass unit, time unit) of the MuJoCo model, in m, kg and s: (1, 1, 1)
    unless the smallest sphere's inertia is below 1e-9 kg m^2 (far above mjMINVAL = 1e-15),
    then the powers of ten just below the smallest radius and mass, and the time unit that
    keeps the velocity unit at 1 m/s (t_u = l_u / (1 m/s); module docstring)."""
    small = min((s for s in rig.spheres if not s.fixed), key=lambda s: s.inertia)
    if small.inertia >= 1e-9:
        return 1.0, 1.0, 1.0
    R = min(s.radius for s in rig.spheres if not s.fixed)
    M = min(s.mass for s in rig.spheres if not s.fixed)
    lu = 10.0 ** math.floor(math.log10(R))
    return lu, 10.0 ** math.floor(math.log10(M)), lu


def contact_camera(rig: Rig, oblique: bool) -> str:
    """The ``contact`` camera element (module docstring), in the rig's units."""
    R = max(s.radius for s in rig.spheres if not s.fixed)
    c1 = rig.spheres[0].position
    c2 = rig.spheres[1].position if len(rig.spheres) > 1 and not rig.spheres[1].fixed else c1
    own = [st.pivot for st in rig.strings if st.sphere == 0]
    if own and rig.meta.get("start", "release") == "release":  # at contact the striker hangs at the bottom
        c1 = (sum(p[0] for p in own) / len(own), sum(p[1] for p in own) / len(own), c2[2])
    target = [0.5 * (a + b) for a, b in zip(c1, c2)]
    d = 6.5 * R * (1.4 if len(rig.spheres) >= 3 else 1.0)
    direction = (0.15, -0.55, 0.82) if oblique else (0.0, -1.0, 0.22)
    norm = math.sqrt(sum(c * c for c in direction))
    pos = [t + d * c / norm for t, c in zip(target, direction)]
    fwd = [-c / norm for c in direction]
    right = (fwd[1] * 1.0 - fwd[2] * 0.0, fwd[2] * 0.0 - fwd[0] * 1.0, 0.0)  # fwd x z_up
    rn = math.sqrt(sum(c * c for c in right)) or 1.0
    right = [c / rn for c in right]
    up = [right[1] * fwd[2] - right[2] * fwd[1], right[2] * fwd[0] - right[0] * fwd[2],
          right[0] * fwd[1] - right[1] * fwd[0]]
    return (f'    <camera name="contact" mode="fixed" pos="{_v(pos)}" xyaxes="{_v(right)} {_v(up)}" fovy="45"/>')


def _plate_geom(sp: SphereBody, rig: Rig, R_max: float, con: str) -> str:
    """A fixed plate (scenes/rig.py SphereBody.fixed) drawn as a thin box at its surface,
    facing the first sphere; engine contacts as the spheres' (``con``: off unless native)."""
    n = sp.normal
    half = 0.1 * R_max
    pos = [x * (sp.radius - half) for x in n]
    return (f'      <geom name="{sp.name}_geom" type="box" size="{_f(6 * R_max)} {_f(6 * R_max)} {_f(half)}" '
            f'pos="{_v(pos)}" zaxis="{_v(n)}" {con} rgba="0.6 0.6 0.65 0.6"/>')


def _custom(spec, lu, mu, tu, native_contacts: bool) -> list[str]:
    """The ``<custom>`` block: the scene's parameters and what the file does not hold."""
    rows = ['  <custom>']
    if spec is not None:
        rows.append(f'    <text name="stokes_cradle_scene" data="{escape(spec.scene)}"/>')
        if spec.preset:
            rows.append(f'    <text name="stokes_cradle_preset" data="{escape(spec.preset)}"/>')
        for name, value in spec.values.items():
            if value is None:
                continue
            if isinstance(value, bool):
                rows.append(f'    <numeric name="param_{name}" data="{int(value)}"/>')
            elif isinstance(value, (int, float)):
                rows.append(f'    <numeric name="param_{name}" data="{_f(value)}"/>')
            else:
                rows.append(f'    <text name="param_{name}" data="{escape(str(value), {chr(34): "&quot;"})}"/>')
    units = ("SI (m, kg, s)" if (lu, mu, tu) == (1.0, 1.0, 1.0) else
             f"scaled: length {lu!r} m, mass {mu!r} kg, time {tu!r} s (velocity unit 1 m/s)") + \
        "; param_* values are SI, angles in degrees"
    rows.append(f'    <text name="stokes_cradle_units" data="{escape(units)}"/>')
    rows.append('    <text name="stokes_cradle_contacts" data="'
                + ("native: MuJoCo's own sphere contacts (a baseline, not cradle's pair physics)" if native_contacts
                   else "off: the pair physics lives in cradle's run loop (injected as xfrc_applied)") + '"/>')
    rows.append('  </custom>')
    return rows


def mjcf_from_rig(rig: Rig, native_contacts: bool = False, timestep: float = DEFAULT_TIMESTEP, spec=None) -> str:
    """MJCF text for ``rig`` (see the module docstring), in the units of :func:`model_units`;
    ``spec`` (the scene spec) adds its parameters in ``<custom>``."""
    lu, mu, tu = model_units(rig)
    if (lu, mu, tu) != (1.0, 1.0, 1.0):
        rig = rig_in_model_units(rig, lu, mu, tu)
        timestep = timestep / tu
    con = 'contype="1" conaffinity="1"' if native_contacts else 'contype="0" conaffinity="0"'
    R_max = max(s.radius for s in rig.spheres if not s.fixed)
    scene = getattr(spec, "scene", rig.name)
    units = ("SI: length 1 m, mass 1 kg, time 1 s" if (lu, mu, tu) == (1.0, 1.0, 1.0) else
             f"SCALED: length {lu!r} m, mass {mu!r} kg, time {tu!r} s (velocity unit 1 m/s; MuJoCo refuses the "
             "tiny inertia of these spheres in SI)")
    contacts = ("Sphere contacts: MuJoCo's own (native_contacts, a baseline with default solref/solimp, not "
                "cradle's pair physics)." if native_contacts else
                "Sphere contacts are OFF (contype=conaffinity=0): the pair physics (lubrication, rebound "
                "criteria, dry laws, capillary bridge) lives in cradle's run loop and is injected as xfrc_applied "
                "every step, so stepping this file alone lets the spheres pass through each other. "
                "`cradle export --native-contacts` turns MuJoCo's own contacts on.")
    out = [
        f'<mujoco model="{escape(rig.name)}">',
        f'  <!-- stokes-cradle scene {escape(scene)}' + (f' [{escape(spec.preset)}]' if getattr(spec, "preset", None)
                                                          else "") + ', written by `cradle export`.',
        f'       units: {units} (stokes_cradle.scenes.mujoco_builder)',
        f'       {escape(contacts)}',
        '       keyframe "start": the initial state; camera "contact": the first contact; <custom>: the parameters -->',
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        f'  <option timestep="{_f(timestep)}" integrator="Euler" gravity="{_v(rig.gravity)}" '
        'density="0" viscosity="0"/>',
        f'  <statistic meansize="{_f(R_max)}" extent="{_f(max(20 * R_max, 0.1))}"/>',
        '  <visual><global offwidth="1280" offheight="720"/></visual>',
        '  <worldbody>',
        '    <light name="top" pos="0 0 3" dir="0 0 -1" directional="true"/>',
    ]
    for st in rig.strings:
        out.append(f'    <site name="pivot_{st.name}" pos="{_v(st.pivot)}" size="{_f(0.2 * R_max)}" rgba="0.2 0.2 0.2 1"/>')
    colours = ("0.85 0.2 0.2 1", "0.2 0.4 0.85 1", "0.2 0.7 0.3 1")
    for i, sp in enumerate(rig.spheres):
        I = sp.inertia
        out += [
            f'    <body name="{sp.name}" pos="{_v(sp.position)}"' + (' gravcomp="1">' if sp.fixed else '>'),
            f'      <freejoint name="{sp.name}_free"/>',
            f'      <inertial pos="0 0 0" mass="{_f(sp.mass)}" diaginertia="{_f(I)} {_f(I)} {_f(I)}"/>',
            _plate_geom(sp, rig, R_max, con) if sp.fixed else
            f'      <geom name="{sp.name}_geom" type="sphere" size="{_f(sp.radius)}" {con} '
            f'rgba="{colours[i % 3]}"/>',
        ]
        for st in rig.strings:
            if st.sphere == i:
                out.append(f'      <site name="attach_{st.name}" pos="0 0 0" size="{_f(0.1 * sp.radius)}"/>')
        out.append('    </body>')
    out.append(contact_camera(rig, scene.startswith("oblique")))
    out.append('  </worldbody>')
    if rig.strings:
        out.append('  <tendon>')
        for st in rig.strings:
            out += [
                f'    <spatial name="{st.name}" springlength="0 {_f(st.length)}" stiffness="{_f(st.stiffness)}" '
                f'damping="0" width="{_f(0.05 * R_max)}">',
                f'      <site site="pivot_{st.name}"/>',
                f'      <site site="attach_{st.name}"/>',
                '    </spatial>',
            ]
        out.append('  </tendon>')
    qpos, qvel = [], []
    for sp in rig.spheres:
        qpos += list(sp.position) + [1.0, 0.0, 0.0, 0.0]
        qvel += list(sp.velocity) + list(sp.angular_velocity)
    out += _custom(spec, lu, mu, tu, native_contacts)
    out += [
        '  <keyframe>',
        f'    <key name="start" time="0" qpos="{_v(qpos)}" qvel="{_v(qvel)}"/>',
        '  </keyframe>',
        '</mujoco>',
    ]
    return "\n".join(out) + "\n"


def rig_in_model_units(rig: Rig, lu: float, mu: float, tu: float = 1.0) -> Rig:
    """The rig expressed in model units (length lu m, mass mu kg, time tu s)."""
    def L(v):
        return tuple(c / lu for c in v)

    vu = lu / tu  # velocity unit (m/s)
    spheres = tuple(SphereBody(s.name, s.radius / lu, s.mass / mu, L(s.position), tuple(c / vu for c in s.velocity),
                               tuple(c * tu for c in s.angular_velocity), s.fixed, s.normal)
                    for s in rig.spheres)
    strings = tuple(StringSpec(st.name, st.sphere, L(st.pivot), st.length / lu, st.stiffness * tu * tu / mu)
                    for st in rig.strings)
    gravity = tuple(c * tu * tu / lu for c in rig.gravity)
    return replace(rig, spheres=spheres, strings=strings, gravity=gravity, meta={})
