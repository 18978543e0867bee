"""``cradle bench`` section h, second table: where the refined twin's difference is made, and
so whether a cheaper twin could estimate the same error (issue 22 item 3).

A verified run reports level 1 (the policy refined 2x) and estimates its error from the
difference d = |L1 - L0| to level 0 (runners/rig/accuracy.py).  The cheaper twins one can
think of share level 0's *prefix* (the swing before first film contact, copied or run at
level 0's free-flight step) and refine only the event windows.  Such a twin measures only
the windows' part of d.  For each hard point, side by side in one process on MuJoCo, this
prints d, the windows' part |H - L0| (H: level 1's policy with level 0's free-flight step
``dt_free``, i.e. the swing integrated as at level 0), the swing's part |L1 - H|, and the wall
of L0, L1 and H (best of ``repeat``).  Velocities: largest over spheres and components /
v_imp.  Measured, never asserted."""
from __future__ import annotations

import math
from stokes_cradle.runners.bench.timing import best_of


def _dv(a, b, v_ref: float) -> float:
    if set(a.velocities) != set(b.velocities):
        return math.inf
    return max(abs(x - y) for k in a.velocities for x, y in zip(a.velocities[k], b.velocities[k])) / v_ref


def twin_split(points, repeat: int, out, table) -> None:
    """The table of the module docstring over ``points`` ((label, scene, preset, values))."""
    from stokes_cradle.runners.api import resolve
    from stokes_cradle.runners.rig.accuracy import refined
    from stokes_cradle.runners.rig.run_loop import run

    out("  where the twin's difference is made: d = |L1 - L0| (what the estimate is made of); windows = |H - L0| "
        "(H = level 1 with level 0's free-flight step: a twin that shares or copies the swing); swing = |L1 - H|; "
        f"walls best of {repeat}")
    rows = []
    l0, l1 = refined(None, 0), refined(None, 1)
    h = l1.with_(dt_free=l0.dt_free)
    for label, scene, preset, values in points:
        try:
            spec = resolve(scene, preset, **values)
            v_ref = float(spec.v_imp)
            w0, r0 = best_of(lambda: run(spec, "mujoco", l0), repeat)
            w1, r1 = best_of(lambda: run(spec, "mujoco", l1), repeat)
            wh, rh = best_of(lambda: run(spec, "mujoco", h), repeat)
        except Exception as exc:  # noqa: BLE001 - one failed point never stops the bench
            rows.append([label, "ERROR", f"{type(exc).__name__}: {str(exc)[:70]}"] + [""] * 6)
            continue
        d, windows, swing = _dv(r1, r0, v_ref), _dv(rh, r0, v_ref), _dv(r1, rh, v_ref)
        share = f"{windows / d:.2f}" if d > 0.0 and math.isfinite(d) else "-"
        rows.append([label, f"{d:.1e}", f"{windows:.1e}", f"{swing:.1e}", share,
                     f"{w0 * 1e3:.1f} ({r0.steps})", f"{w1 * 1e3:.1f} ({r1.steps})", f"{wh * 1e3:.1f} ({rh.steps})",
                     f"{(w0 + w1) / w0:.2f} / {(w0 + wh) / w0:.2f}"])
    out("  columns: d; windows' part; swing's part; windows / d (what a prefix-sharing twin would see of d); wall ms "
        "(steps) of L0, L1, H; wall of the verified pair L0 + L1 and of L0 + H over L0")
    table(["point", "d", "windows", "swing", "windows/d", "L0 ms", "L1 ms", "H ms", "(L0+L1)/L0, (L0+H)/L0"],
          rows, out)
