"""Rig -> MJCF text (MuJoCo 4), which a user can also open in MuJoCo's own viewer::

    python -c "from scenes.catalog import resolve; from scenes.rig_builder import rig_from_spec; \\
        from scenes.mujoco_builder import mjcf_from_rig; \\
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
  our pair laws as ``xfrc_applied``.  ``native_contacts=True`` turns MuJoCo's own soft
  contacts on with its default solref/solimp (a baseline for comparison, not our physics);
- the Euler (semi-implicit) integrator: RK4 would hold ``xfrc_applied`` fixed over its four
  stages while the state moves, which gives wrong answers for state-dependent injected forces;
- zero damping everywhere (joints, tendons, no fluid model: density = viscosity = 0);
- keyframe ``start`` holds the rig's initial positions and velocities (free-joint angular
  velocities are body-frame in qvel; the initial orientation is the identity, so they equal
  the world-frame ones here).
"""
from __future__ import annotations

from xml.sax.saxutils import escape

from scenes.rig import Rig

DEFAULT_TIMESTEP = 1e-4  #: s; the steppers set the timestep on every step anyway


def _f(x: float) -> str:
    return repr(float(x))  # shortest round-trip text: the model reproduces the rig exactly


def _v(v) -> str:
    return " ".join(_f(c) for c in v)


def mjcf_from_rig(rig: Rig, native_contacts: bool = False, timestep: float = DEFAULT_TIMESTEP) -> str:
    """MJCF text for ``rig`` (see the module docstring)."""
    con = 'contype="1" conaffinity="1"' if native_contacts else 'contype="0" conaffinity="0"'
    R_max = max(s.radius for s in rig.spheres)
    out = [
        f'<mujoco model="{escape(rig.name)}">',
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
            f'    <body name="{sp.name}" pos="{_v(sp.position)}">',
            f'      <freejoint name="{sp.name}_free"/>',
            f'      <inertial pos="0 0 0" mass="{_f(sp.mass)}" diaginertia="{_f(I)} {_f(I)} {_f(I)}"/>',
            f'      <geom name="{sp.name}_geom" type="sphere" size="{_f(sp.radius)}" {con} '
            f'rgba="{colours[i % 3]}"/>',
        ]
        for st in rig.strings:
            if st.sphere == i:
                out.append(f'      <site name="attach_{st.name}" pos="0 0 0" size="{_f(0.1 * sp.radius)}"/>')
        out.append('    </body>')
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
    out += [
        '  <keyframe>',
        f'    <key name="start" time="0" qpos="{_v(qpos)}" qvel="{_v(qvel)}"/>',
        '  </keyframe>',
        '</mujoco>',
    ]
    return "\n".join(out) + "\n"
