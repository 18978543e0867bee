"""``cradle bench`` section j: start-up (issue 22 item 5), side by side in one bench run.

Rows, each the best (and the median) of N fresh processes, run interleaved:

- the floors a fresh process cannot avoid: ``python -c pass``, ``import numpy`` (every
  run needs it) and ``import numpy, mujoco`` (a MuJoCo run);
- ``cradle run wet-pair`` (the theory) and ``cradle run stokes-cradle --preset hmu_cs_tk
  --engine mujoco`` (verified: two runs) as a user types them, process wall time;
- in a fresh process (:func:`first_next`): ``sc.run`` of the Stokes's cradle on MuJoCo
  (``verify=False``) the first time (the imports it needs are in), the next time at the
  same values and at another impact speed (a sweep's next point: the model is reused);
  then the same in a process that ran another scene first (the imports done: what is
  left is this scene's one-time work - its model build, its release-speed root);
- a fresh ``cradle run`` at a fixed step (the Stokes's cradle from contact, dt = 1e-7 s,
  Euler): the run's own wall time over its steps (what ``cradle run`` reports: model
  build and set-up in, and the imports the run triggers) and the process wall over the
  steps, against a bare ``mj_step`` of the same exported model stepped by
  ``mujoco.rollout`` (C) the same number of steps in this process (the floor), with
  MuJoCo's profiler callback as the bindings install it and off (as the compiled loop
  steps: :func:`stokes_cradle.runners.engines.native.loader.profiler_off`).

The processes run with the environment of the bench, bytecode caching on (a user's
``__pycache__``; ``PYTHONDONTWRITEBYTECODE`` set would recompile every module of ours in
every process, ~0.2 s more, and is said in the output).
"""
from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time

THEORY_RUN = ["run", "wet-pair"]
MUJOCO_RUN = ["run", "stokes-cradle", "--preset", "hmu_cs_tk", "--engine", "mujoco"]
FIXED_DT = 1e-7
FIXED_RUN = ["run", "stokes-cradle", "--preset", "hmu_cs_tk", "--engine", "mujoco", "--set", "start=contact",
             "--dt-policy", "fixed", "--dt", repr(FIXED_DT), "--no-verify", "--json"]
#: the goals of issue 22 (s; ratios)
GOALS = {"theory": 0.15, "mujoco": 0.2, "first_minus_next": 0.020, "fresh_over_floor": 1.3}

_CHILD = """
import json, sys, time
t0 = time.perf_counter()
import stokes_cradle as sc
out = {}
def timed(name, scene, **values):
    t = time.perf_counter()
    sc.run(scene, engine="mujoco", verify=False, **values)
    out[name] = time.perf_counter() - t
kw = dict(preset="hmu_cs_tk", v_imp=1.0, mu=10.0)
if sys.argv[1] == "warm":  # another scene first: its imports done, what is left is this scene's one-time work
    timed("warm_up", "wet-pair")
timed("first", "stokes-cradle", **kw)
timed("next", "stokes-cradle", **kw)
timed("next_other_v", "stokes-cradle", **{**kw, "v_imp": 1.3})
out["process_s"] = time.perf_counter() - t0
print(json.dumps(out))
"""

def user_environment() -> dict:
    """This process's environment as a user's shell has it: without ``PYTHONDONTWRITEBYTECODE``
    (set, every module of ours would recompile at every start), MuJoCo's GL headless."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env.setdefault("MUJOCO_GL", "egl")
    return env


def _wall(argv: list[str]) -> tuple[float, str]:
    """(wall seconds, stdout) of one fresh process."""
    t = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=user_environment(), check=False)
    wall = time.perf_counter() - t
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(argv[:6])} ... exited {done.returncode}: {done.stderr.strip()[-200:]}")
    return wall, done.stdout


def fresh_processes(repeat: int) -> dict[str, list[float]]:
    """label -> wall seconds of ``repeat`` fresh processes of each command, interleaved."""
    py = sys.executable
    cradle = [py, "-m", "stokes_cradle"]
    commands = {
        "python -c pass": [py, "-c", "pass"],
        "python -c 'import numpy'": [py, "-c", "import numpy"],
        "python -c 'import numpy, mujoco'": [py, "-c", "import numpy, mujoco"],
        "cradle " + " ".join(THEORY_RUN): cradle + THEORY_RUN,
        "cradle " + " ".join(MUJOCO_RUN): cradle + MUJOCO_RUN,
    }
    _wall(cradle + ["--version"])  # writes our __pycache__ if it is missing (a user's second run on)
    walls: dict[str, list[float]] = {k: [] for k in commands}
    for _ in range(max(1, repeat)):
        for label, argv in commands.items():
            walls[label].append(_wall(argv)[0])
    return walls


def first_next(warm: bool) -> dict[str, float]:
    """The in-process figures of the module docstring from one fresh process (seconds):
    'first', 'next', 'next_other_v' (and 'warm_up', the run of another scene before them,
    if ``warm``)."""
    _, text = _wall([sys.executable, "-c", _CHILD, "warm" if warm else "cold"])
    return json.loads(text.strip().splitlines()[-1])


def fixed_step_run() -> dict[str, float]:
    """A fresh ``cradle run`` at the fixed step: {'process_s', 'wall_s' (the run's own),
    'steps'}."""
    wall, text = _wall([sys.executable, "-m", "stokes_cradle"] + FIXED_RUN)
    record = json.loads(text)
    return {"process_s": wall, "wall_s": float(record["wall_s"]), "steps": int(record["engine_steps"])}


def c_floor_s(steps: int, repeat: int, profiler: bool = True) -> float:
    """Seconds of ``steps`` bare ``mj_step`` calls from C (``mujoco.rollout``) on the
    exported model of the fixed-step run (no pair physics; its idle collision and
    constraint stages off, as the run's stepper sets them), best of ``repeat``;
    ``profiler`` False: with MuJoCo's profiler callback off, as the compiled loop steps."""
    import mujoco
    import numpy as np
    from mujoco import rollout

    import stokes_cradle as sc
    from stokes_cradle.scenes.mujoco_builder import mjcf_from_rig
    from stokes_cradle.scenes.rig_builder import rig_from_spec

    spec = sc.resolve("stokes-cradle", "hmu_cs_tk", start="contact")
    from stokes_cradle.runners.engines.mujoco import skip_idle_constraints

    m = mujoco.MjModel.from_xml_string(mjcf_from_rig(rig_from_spec(spec), timestep=FIXED_DT, spec=spec))
    skip_idle_constraints(m)  # as the run's stepper sets its model: the floor is the model the run steps
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(m, kind))
    mujoco.mj_getState(m, d, state, kind)
    from stokes_cradle.runners.engines.native.loader import mujoco_status, profiler_off

    mujoco_status()  # (finds the wheel's libmujoco, whose profiler callback profiler_off switches)
    best = float("inf")
    for _ in range(max(1, repeat)):
        if profiler:
            t = time.perf_counter()
            rollout.rollout(m, [d], state[None, :], nstep=steps)
            best = min(best, time.perf_counter() - t)
        else:
            with profiler_off():
                t = time.perf_counter()
                rollout.rollout(m, [d], state[None, :], nstep=steps)
                best = min(best, time.perf_counter() - t)
    return best


def _ms(x: float) -> str:
    return f"{1e3 * x:.1f} ms"


def section_j(sz, out) -> None:
    """Print the section's tables (``sz``: the bench's sizes; ``out``: its printer)."""
    from stokes_cradle.runners.bench.tables import print_table

    repeat = sz.repeat if not sz.smoke else 1
    if os.environ.get("PYTHONDONTWRITEBYTECODE"):
        out("  (PYTHONDONTWRITEBYTECODE is set here: the processes below run without it, as a user's do)")
    walls = fresh_processes(repeat)
    goal = {"cradle " + " ".join(THEORY_RUN): GOALS["theory"], "cradle " + " ".join(MUJOCO_RUN): GOALS["mujoco"]}
    rows = []
    for label, w in walls.items():
        best, g = min(w), goal.get(label)
        rows.append([label, _ms(best), _ms(statistics.median(w)),
                     "floor" if g is None else f"< {_ms(g)}: " + ("met" if best < g else "not met")])
    out(f"  fresh processes, best and median of {repeat}, interleaved:")
    print_table(["command", "best", "median", "goal"], rows, out)

    out("")
    out("  in a fresh process: sc.run('stokes-cradle', preset='hmu_cs_tk', engine='mujoco', verify=False, "
        "v_imp=1.0, mu=10.0)")
    limit = GOALS["first_minus_next"]
    rows = []
    for warm in (False, True):
        fn = first_next(warm)
        gap = fn["first"] - fn["next"]
        where = "after a wet-pair run (imports done)" if warm else "the first in the process (imports in)"
        rows.append([f"first run, {where}", _ms(fn["first"]), f"+{_ms(gap)}",
                     f"<= +{_ms(limit)}: " + ("met" if gap <= limit else "not met")])
        rows.append(["  next run, same values", _ms(fn["next"]), "", ""])
        rows.append(["  next run, v_imp=1.3 (a sweep's next point)", _ms(fn["next_other_v"]), "", ""])
    print_table(["run", "wall", "first - next", "goal"], rows, out)
    out("  the imports a first MuJoCo run needs (numpy, mujoco: the floors above) are most of its extra cost")

    fixed = fixed_step_run()
    n = fixed["steps"]
    floor = c_floor_s(n, repeat)
    quiet = c_floor_s(n, repeat, profiler=False)
    floor_us = 1e6 * floor / n
    out("")
    out(f"  a fresh `cradle {' '.join(FIXED_RUN[:-1])}`: {n} steps, against a bare mj_step C loop "
        f"(mujoco.rollout) of its exported model, {n} steps in this process")
    rows = []
    for label, sec in (("bare mj_step, C loop (the floor)", floor),
                       ("bare mj_step, C loop, MuJoCo's profiler off (as the compiled loop steps)", quiet),
                       ("the run's own wall (cradle run's report: model build, set-up in)", fixed["wall_s"]),
                       ("the whole process (imports, parse, print in)", fixed["process_s"])):
        us = 1e6 * sec / n
        rows.append([label, f"{us:.2f} us/step", _ms(sec), f"{us / floor_us:.2f}x"])
    print_table(["path", "per step", "per run", "vs C floor"], rows, out)
    own = fixed["wall_s"] / floor
    out(f"  goal: the run's own wall over its steps <= {GOALS['fresh_over_floor']}x the floor: {own:.2f}x ("
        + ("met" if own <= GOALS["fresh_over_floor"] else "not met") + f"; {fixed['wall_s'] / quiet:.2f}x the floor "
        "with the profiler off); one-time costs are in the 'first run' rows and both fixed-step rows, none in the "
        "floors (model compiled before)")
