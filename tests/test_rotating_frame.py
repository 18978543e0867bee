"""Rotation-aware integration of a turning wet pair (runners/rig/rotating_frame.py;
docs/physics.md section 9.4): a pair that sticks, turns inside its film or bridge and
separates (SRS, Donahue 2011 ch. 5.4 and 6.4).

The references are the reduced theory of the same pair (runners/theory/oblique_ivp.py,
solve_ivp LSODA at rtol 1e-8: its theta_R moves by 6e-5 % from rtol 1e-8 to 1e-12 on the
Fig. 6.3 beads at 30 deg) and conservation laws.  The three SRS cases are those of issue 9:
the Fig. 6.3 beads at St_n 0.1, 30 deg (the bridge holds the pair for 670 deg of turn) and
at St_n 0.05, 60 deg, and the chrome pendulum at St_n 1.3, 40 deg (12 Pa s, x0 418 um,
p_gt 12 MPa).  The slow bridged pairs (the driven stiff creep of the speed-first step) are
checked against the theory's outcome, momentum and the bridge's creep speed.
"""
import math

import pytest

from stokes_cradle.runners.engines.mujoco import MujocoStepper
from stokes_cradle.runners.engines.pybullet import PybulletStepper
from stokes_cradle.runners.rig.capillary import bridge_force
from stokes_cradle.runners.rig.dt_policy import NumericalSettings
from stokes_cradle.runners.rig.lubrication import lub_resistance
from stokes_cradle.runners.rig.pair_model import pair_models
from stokes_cradle.runners.rig.run_loop import run
from stokes_cradle.runners.theory import run_theory
from stokes_cradle.scenes.catalog import resolve
from stokes_cradle.scenes.rig_builder import rig_from_spec

SRS_CASES = {
    "beads-30deg": ("oblique-free", "fig6.3", {"St": 0.1, "theta0": 30.0}),
    "beads-60deg": ("oblique-free", "fig6.3", {"St": 0.05, "theta0": 60.0}),
    "pendulum-40deg": ("oblique-pendulum", None, {"material": "chrome", "mu": 12.0, "x0": 418e-6,
                                                  "p_gt": 12e6, "St": 1.3, "theta0": 40.0}),
}


def _exit_direction(velocities) -> float:
    """Direction of the relative velocity u_2 - u_1 in the plane of the collision (deg)."""
    u1, u2 = velocities["sphere_1"], velocities["sphere_2"]
    return math.degrees(math.atan2(u2[1] - u1[1], u2[0] - u1[0]))


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
@pytest.mark.parametrize("case", sorted(SRS_CASES))
def test_srs_at_the_default_settings_matches_the_theory(engine, case):
    """theta_R within 1 % and e_n within 0.5 % of the theory at the default settings (the
    issue-9 targets; measured on the beads -0.002 % / -0.005 % in theta_R and <= 0.002 %
    in e_n, on the pendulum -0.46 % / -0.23 %: there the rig's pivots are 2R + x0 apart and
    the theory's 2R, docs/physics.md sec. 11 item 19, and the converged rig differs from
    the theory by -0.42 % / -0.21 %).  The spheres leave in the theory's direction within
    0.1 deg (measured <= 0.03 deg).  The steps stay at or below the 1183 / 229 / 5434 the
    first-order integration took (measured 1183 / 198 / 797)."""
    scene, preset, over = SRS_CASES[case]
    spec = resolve(scene, preset, over)
    th = run_theory(spec)
    r = run(spec, engine)
    assert r.outcome == th.outcome == "SRS" and r.extra["settled"]
    e, e_t = r.restitution["12"], th.restitution["12"]
    assert e["theta_R_deg"] == pytest.approx(e_t["theta_R_deg"], rel=0.01)
    assert e["e_n"] == pytest.approx(e_t["e_n"], rel=0.005)
    assert _exit_direction(r.velocities) == pytest.approx(_exit_direction(th.velocities), abs=0.1)
    assert r.steps <= {"beads-30deg": 1183, "beads-60deg": 229, "pendulum-40deg": 5434}[case]


def _refined(s: float) -> NumericalSettings:
    """Every step limit that acts on an oblique pair scaled by s (s = 1: the defaults)."""
    d = NumericalSettings()
    return d.with_(gap_fraction=d.gap_fraction * s, rotation_step=d.rotation_step * s, dt_free=d.dt_free * s)


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_theta_R_converges_at_second_order(engine):
    """Observed order of theta_R from three refinement levels (every step limit halved
    twice from the default), beads at St_n 0.05, 60 deg: p = log2((t1 - t2)/(t2 - t3)).
    The scheme is second order (exponential midpoint with the lubrication exact over the
    traversed gap); measured p = 2.01 here (1.98 and 1.99 from the two coarser triples,
    2.05-2.19 finer; the first-order chord drift gave 0.7-0.9).  Asserted p > 1.9: the
    estimate of a second-order scheme from three finite levels carries its own O(s)
    correction.  The finest level is within 1e-5 of the theory (measured 3e-6)."""
    spec = resolve(*SRS_CASES["beads-60deg"][:2], SRS_CASES["beads-60deg"][2])
    t = [run(spec, engine, _refined(s)).restitution["12"]["theta_R_deg"] for s in (1.0, 0.5, 0.25)]
    p = math.log2((t[0] - t[1]) / (t[1] - t[2]))
    assert p > 1.9
    th = run_theory(spec).restitution["12"]["theta_R_deg"]
    assert t[2] == pytest.approx(th, rel=1e-5)


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_free_oblique_pair_conserves_momentum(engine, monkeypatch):
    """The free bridged pair (beads, St_n 0.1, 30 deg: 670 deg of turn) conserves its
    linear momentum and its angular momentum about the centre of mass (orbit plus spins)
    at every step, the rotating-frame corrections included: every pair force is internal,
    the rebuild keeps the centre of mass, its velocity, the spins and m r x w.  Bound
    1e-12 of M v_imp and of m v_imp 2R (round-off over ~1200 steps; measured ~1e-15 and
    ~7e-14)."""
    states = []
    cls = MujocoStepper if engine == "mujoco" else PybulletStepper
    step = cls.step

    def recording_step(self, dt):
        states.append(self.state())  # the state each step starts from (after the correction)
        step(self, dt)

    monkeypatch.setattr(cls, "step", recording_step)
    spec = resolve(*SRS_CASES["beads-30deg"][:2], SRS_CASES["beads-30deg"][2])
    # the recording stepper sees the steps the Python loop takes (the compiled loop takes the
    # same steps from C: tests/test_native_loop.py)
    r = run(spec, engine, kernel="python")
    assert r.outcome == "SRS" and len(states) == r.steps
    rig = rig_from_spec(spec)
    M = [s.mass for s in rig.spheres]
    inertia = [s.inertia for s in rig.spheres]

    def momenta(st):
        P = [sum(M[k] * st.velocities[k][c] for k in range(2)) for c in range(3)]
        R = [sum(M[k] * st.positions[k][c] for k in range(2)) / sum(M) for c in range(3)]
        V = [P[c] / sum(M) for c in range(3)]
        L = [0.0, 0.0, 0.0]
        for k in range(2):
            p = [st.positions[k][c] - R[c] for c in range(3)]
            u = [st.velocities[k][c] - V[c] for c in range(3)]
            cr = (p[1] * u[2] - p[2] * u[1], p[2] * u[0] - p[0] * u[2], p[0] * u[1] - p[1] * u[0])
            for c in range(3):
                L[c] += M[k] * cr[c] + inertia[k] * st.angular_velocities[k][c]
        return P, L

    P0, L0 = momenta(states[0])
    m = M[0] * M[1] / sum(M)
    assert abs(L0[2]) > 0.4 * m * spec.v_imp * 2 * spec.radius  # the pair does carry angular momentum
    for st in states:
        P, L = momenta(st)
        assert math.dist(P, P0) <= 1e-12 * M[0] * spec.v_imp
        assert math.dist(L, L0) <= 1e-12 * m * spec.v_imp * 2 * spec.radius


# ---------------------------------------------------------------- slow and driven pairs
def _slow_grid():
    """v_imp 1e-4, 1e-3, 1e-2 m/s x theta0 0, 30, 60 deg x sigma 0.02, 1 N/m (oblique-free,
    glass beads of 100 um in 2 Pa s): the engine alternates so that each meets every speed
    and angle, with both tensions."""
    grid = []
    for i, v in enumerate((1e-4, 1e-3, 1e-2)):
        for j, theta0 in enumerate((0.0, 30.0, 60.0)):
            for k, sigma in enumerate((0.02, 1.0)):
                engine = ("mujoco", "pybullet")[(i + j + k) % 2]
                grid.append(pytest.param(engine, v, theta0, sigma, id=f"{engine}-v{v:g}-{theta0:g}deg-sigma{sigma:g}"))
    return grid


@pytest.mark.parametrize("engine, v_imp, theta0, sigma", _slow_grid())
def test_slow_and_driven_pairs_stick_like_the_theory(engine, v_imp, theta0, sigma):
    """Slow bridged pairs are pulled through the film by their bridge: a strongly driven,
    stiff creep (k h up to ~400 in a step, the drive g h and the film's K [F(x0) - F(x1)]
    cancelling in the identity of the rotating-frame step).  Before the speed-first step
    (runners/rig/rotating_frame.py) the first step of a turning pair took v_n from 8.7e-4
    to 1.6 m/s (v_imp 1e-3 m/s, 30 deg) and 10 of these runs stopped as a runaway; before
    the bridge's step rule knew F_c at the first step, the head-on sigma = 1 pairs at
    v_imp <= 1e-3 crossed their film in one 1 ms step and stopped at 2.7 times the creep
    speed.  Now every point sticks (S) like the theory and stops settled, with:

    - the centre of mass at v_imp/2 along x (linear momentum: round-off, 1e-9);
    - the approach speed at the stop positive (held together) and at most the larger of
      the creep speed F_c(x_b)/c(x_b) of the bridge pressing the pair onto its roughness
      (closed form, docs/physics.md sec. 7; measured 0.996-0.9994 of it: the stop is just
      inside x_b, where c is larger) and the arrest threshold 0.01 v_n0 (the v_imp 1e-2,
      sigma 0.02 pairs arrest before the roughness, at exactly it): tolerance 1e-3;
    - theta_R within 1 % of the theory's (measured +0.04 % to +0.29 %, shrinking under
      refinement: the rig declares the stop in the step after the rebound reverses inside
      the rebound gap, while the pair turns on)."""
    spec = resolve("oblique-free", None, {"v_imp": v_imp, "theta0": theta0, "sigma": sigma})
    th = run_theory(spec)
    r = run(spec, engine)  # an unstable run raises RunUnstable
    assert r.outcome == th.outcome == "S" and r.extra["settled"]
    u1, u2 = r.velocities["sphere_1"], r.velocities["sphere_2"]
    assert 0.5 * (u1[0] + u2[0]) == pytest.approx(0.5 * v_imp, rel=1e-9)
    assert abs(0.5 * (u1[1] + u2[1])) <= 1e-9 * v_imp
    theta_R = r.restitution["12"]["theta_R_deg"]
    b = math.radians(theta0 + theta_R)  # the line of centres starts at theta0 and turns by theta_R
    v_n = -((u2[0] - u1[0]) * math.cos(b) + (u2[1] - u1[1]) * math.sin(b))
    pm = pair_models(spec, rig_from_spec(spec))[0]
    creep = bridge_force(pm, pm.x_b) / lub_resistance(pm.mu, pm.a, pm.x_b, pm.x_max)
    arrest = spec.values["arrest_fraction"] * v_imp * math.cos(math.radians(theta0))
    assert 0.0 < v_n <= 1.001 * max(creep, arrest)
    if theta0:
        assert theta_R == pytest.approx(th.restitution["12"]["theta_R_deg"], rel=0.01)
    else:
        assert theta_R == pytest.approx(0.0, abs=1e-9)
