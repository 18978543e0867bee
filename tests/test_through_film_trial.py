"""A trial step that goes through a film (its gap at or below zero) while the event guards
need the films' speeds: the guard reads -inf, so the root finder shortens the step
(runners/rig/events.py EventGuards.value, cradle_events.c cr_guards_value).  Before, the
Python loop stopped with a ValueError traceback (math domain error in the lubrication
integral, eq. 2.6's log at x <= 0) and the compiled loop stepped on with a NaN speed that
skipped the guard.  Found in an independent review on coarse fixed steps."""
import math

import pytest

import stokes_cradle as sc
from run_record import run_record

CASES = [
    dict(v_imp=2.0, mu=1.0, dt=1e-5),
    dict(v_imp=2.0, mu=0.3, dt=5e-5, n_spheres=5),
]


@pytest.mark.parametrize("case", CASES)
def test_a_trial_through_a_film_is_shortened_the_same_on_both_loops(case):
    kw = dict(case)
    dt = kw.pop("dt")
    runs = [sc.run("stokes-cradle", engine="mujoco", kernel=k, verify=False, dt_policy="fixed", dt=dt, **kw)
            for k in ("python", "compiled")]
    assert run_record(runs[0]) == run_record(runs[1])  # the same steps, bit for bit
    r = runs[0]
    assert r.extra["events_located"] >= 1
    # line momentum along the chain: the striker's is shared out, not made (within 1 %,
    # the spheres' swing on their strings over the short collision)
    m_u0 = float(r.extra["striker_speed"])
    ux = [v[0] for v in r.velocities.values()]
    assert all(math.isfinite(u) for u in ux)
    assert abs(sum(ux) - m_u0) <= 0.01 * m_u0
