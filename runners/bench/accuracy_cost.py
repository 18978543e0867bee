"""``cradle bench`` section h: the error of the default policy at the hard points, what the
verified run (runners/rig/accuracy.py) reports instead, and what the check costs.

For each hard point, side by side in one process on MuJoCo: the default policy run once
(``verify=False``) and the verified run at the default tolerance (1 % of v_imp, 0.01 in
restitution, 1 % in theta_R), each against a tight reference computed here (the policy
refined 2**6, unverified; 2**5 with ``--quick``).  Printed: outcome, steps and wall time
of each, the true velocity error (max over spheres and components / v_imp) and, for
oblique pairs, the theta_R error; the verified run's estimate and level; and the wall
ratio verified/default (the overhead of the estimate).  Column ``companion``: a cheaper
estimate of the *default's* error considered for issue 22 item 3 - a companion run one
level coarser (level -1, the policy coarsened 2x) beside the default, E = 3 |L0 - L-1| as
the two-level rule of runners/rig/accuracy.py, half the twin's steps - against the
default's true error (docs/accuracy.md: it fails to bound where level -1's settings are
clamped at the end of their ranges or out of the asymptotic range).  A second table
(:mod:`stokes_cradle.runners.bench.accuracy_split`) splits the twin's difference into the
swing's and the event windows' parts (why a prefix-sharing twin would not estimate the same
error, docs/accuracy.md).  Measured, never asserted.
"""
from __future__ import annotations

import math
import time

#: (label, scene, preset, values): the hard points of issue 9
HARD_POINTS = (
    ("hmu_cs_tk 1.38 m/s", "stokes-cradle", "hmu_cs_tk", {"v_imp": 1.38}),
    ("hmu_cs_tk 1.28 m/s", "stokes-cradle", "hmu_cs_tk", {"v_imp": 1.28}),
    ("hmu_cs_tk 1.6 m/s", "stokes-cradle", "hmu_cs_tk", {"v_imp": 1.6}),
    ("lmu_cs_tn 0.48 m/s", "stokes-cradle", "lmu_cs_tn", {"v_imp": 0.48}),
    ("wet pair St 2", "wet-pair", None, {"St": 2.0}),
    ("dry Hertz 0.6 m/s", "newtons-cradle", None, {"law": "hertz", "v_imp": 0.6, "start": "contact"}),
    ("SRS free 60 deg St 0.05", "oblique-free", "fig6.3", {"St": 0.05, "theta0": 60.0}),
    ("SRS pendulum 40 deg St_n 1.3", "oblique-pendulum", None,
     {"theta0": 40.0, "St": 1.3, "material": "chrome", "mu": 12.0, "x0": 418e-6, "p_gt": 12e6}),
)


def _errors(r, ref, v_ref):
    dv = max(abs(x - y) for k in ref.velocities for x, y in zip(r.velocities[k], ref.velocities[k])) / v_ref
    th, th_ref = r.restitution.get("12", {}).get("theta_R_deg"), ref.restitution.get("12", {}).get("theta_R_deg")
    dth = abs(th - th_ref) if th is not None and th_ref is not None else None
    return dv, dth


def section_h(sz, out) -> None:
    from stokes_cradle.runners.api import resolve
    from stokes_cradle.runners.run_spec import execute
    from stokes_cradle.runners.rig.accuracy import refined
    from stokes_cradle.runners.rig.run_loop import run

    ref_level = 6 if sz.mode == "full" else (5 if sz.mode == "quick" else 2)
    points = HARD_POINTS if not sz.smoke else HARD_POINTS[4:5]
    out(f"  mujoco; reference: the policy refined 2^{ref_level}, unverified; err = max |u - u_ref| / v_imp "
        "(all spheres, components); dth = |theta_R - theta_R ref| (deg); the verified run is at the default tol")
    rows = []
    for label, scene, preset, values in points:
        try:
            spec = resolve(scene, preset, **values)
            v_ref = float(spec.v_imp)
            ref = run(spec, "mujoco", refined(None, ref_level))
            t = time.perf_counter()
            d = execute(spec, "mujoco", verify=False)
            w_d = time.perf_counter() - t
            t = time.perf_counter()
            v = execute(spec, "mujoco")
            w_v = time.perf_counter() - t
            t = time.perf_counter()
            execute(spec, "mujoco", twin_thread=True)  # the same runs, the twin on a second thread
            w_p = time.perf_counter() - t
            coarse = run(spec, "mujoco", refined(None, -1))
        except Exception as exc:  # noqa: BLE001 - one failed point never stops the bench
            rows.append([label, "ERROR", f"{type(exc).__name__}: {str(exc)[:70]}"] + [""] * 11)
            continue
        (ed, thd), (ev, thv) = _errors(d, ref, v_ref), _errors(v, ref, v_ref)
        a = v.accuracy
        companion = 3.0 * _errors(d, coarse, v_ref)[0]
        fmt = lambda x: "-" if x is None or not math.isfinite(x) else f"{x:.2g}"  # noqa: E731
        rows.append([label, f"{d.outcome}/{ref.outcome}", f"{d.steps}", f"{w_d:.3f}", f"{ed:.1e}", fmt(thd),
                     f"{v.outcome} L{a['reported_level']}{'' if a['converged'] else ' NOT CONV.'}",
                     f"{a['cost']['steps']}", f"{w_v:.3f}", f"{ev:.1e} / {a['velocity_error']:.1e}",
                     f"{fmt(thv)} / {fmt(a['theta_R_error_deg'])}", f"{w_v / w_d:.1f}", f"{w_p / w_d:.1f}",
                     f"{companion:.1e} {'>=' if companion >= ed else '< '} {ed:.1e}"])
    out("  columns: default (outcome/reference, steps, wall s, err, dth); verified (outcome and level, steps "
        "of all levels, wall s, err / estimate, dth / estimate); wall verified/default, and with the twin on a "
        "second thread (sc.run(..., twin_thread=True))/default; companion: 3 |L0 - L-1| (one level coarser) against "
        "the default's err (>= bounds it)")
    from stokes_cradle.runners.bench.tables import print_table

    print_table(["point", "default", "steps", "wall", "err", "dth", "verified", "steps", "wall", "err / est",
            "dth / est", "ratio", "thread", "companion"], rows, out)
    from stokes_cradle.runners.bench.accuracy_split import twin_split

    lead = ("hmu_cs_tk 1.0 m/s mu 10", "stokes-cradle", "hmu_cs_tk", {"v_imp": 1.0, "mu": 10.0})
    twin_split(points if sz.smoke else points + (lead,), 1 if sz.smoke else 3, out, print_table)
