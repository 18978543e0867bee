"""``make demo`` / ``cradle demo``: a headless Stokes's cradle on the MuJoCo rig with the
theory beside it, logged to Rerun.

Runs the Table 3.2 case ``hmu_cs_tk`` (12 Pa s, chrome, ch. 3) at two impact speeds either
side of the theory's first transition, prints both engines' outcomes and wet restitution
coefficients side by side, writes the MuJoCo run's log under ``logs/`` and prints the
command that opens it in the Rerun viewer.
"""
from __future__ import annotations

from runners.cli import execute, summary
from runners.rerun_log import RerunLog, default_log_path
from scenes.catalog import resolve

DEMO_SCENE = "stokes-cradle"
DEMO_PRESET = "hmu_cs_tk"


def _row(result) -> str:
    e12 = result.restitution.get("12", {}).get("e_w")
    e23 = result.restitution.get("23", {}).get("e_w")
    fmt = lambda v: "   -  " if v is None else f"{v:+.3f}"
    return f"{result.engine:8s} {result.outcome:4s} e_w12 {fmt(e12)}  e_w23 {fmt(e23)}  wall {result.wall_s * 1e3:7.1f} ms"


def demo() -> int:
    spec = resolve(DEMO_SCENE, DEMO_PRESET)
    print(f"Stokes's cradle, preset {DEMO_PRESET} (Table 3.2): mu {spec['mu']} Pa s, {spec['material']} steel, "
          f"x0_12 {spec['x0_12'] * 1e6:.0f} um, x0_23 {spec['x0_23'] * 1e6:.0f} um, x_excess {spec['xf_23'] * 1e6:.0f} um")
    log_path = None
    for v_imp in (1.0, 1.38, 1.6):  # theory: FA below 1.356 m/s, RNC to 1.416, FS above
        case = spec.with_values(v_imp=v_imp)
        print(f"\nv_imp = {v_imp} m/s")
        theory = execute(case, "theory")
        print("  " + _row(theory))
        log = None
        if log_path is None:
            log_path = default_log_path(DEMO_SCENE, "mujoco")
            log = RerunLog(log_path)
        engine = execute(case, "mujoco", log=log)
        if log is not None:
            log_path = log.path  # the logger may have had to pick a fresh name
        print("  " + _row(engine))
    print("\nMuJoCo run in full:")
    print(summary(engine))
    print(f"\nlog written: {log_path}\nopen it with:  .venv/bin/rerun {log_path}")
    return 0
