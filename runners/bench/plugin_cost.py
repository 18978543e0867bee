"""``cradle bench`` section i: the pair physics inside MuJoCo (the passive-force plugin,
docs/mujoco-plugin.md) beside the toolkit's loops and the bare engine, side by side in one
process on one scene at one fixed step (issue 22 item 4).

Rows, all on the same exported model and the same number of steps N (the loop's own run).
Every model here has its idle collision and constraint stages off, as the loop's stepper
sets its own (:func:`stokes_cradle.runners.engines.mujoco.skip_idle_constraints`: the same
steps, ~12 % cheaper), so the floor is the model the loop steps:

- ``bare mj_step, C loop``: ``mujoco.rollout`` of the model without the plugin (the floor);
- ``bare mj_step, C loop (rollout), profiler off``: the same with MuJoCo's profiler
  callback off, as the compiled loop steps
  (:func:`stokes_cradle.runners.engines.native.loader.profiler_off`);
- ``bare mj_step, Python loop``: ``mujoco.mj_step`` in a Python ``for`` loop;
- ``plugin, C loop``: ``mujoco.rollout`` of the model with the plugin, with the profiler
  callback as the bindings install it and off (the like-for-like pair of the two floors);
- ``plugin, Python loop``: ``mujoco.mj_step`` of it from Python;
- ``loop compiled`` / ``loop Python``: ``stokes_cradle.run`` at the same fixed step (event
  location, outcomes and records included), the first run in the process (model built) and
  the next (warm), wall time over the steps;
- ``plugin batch`` (sweep points): ``mujoco.rollout`` of B copies at B impact speeds on 1
  and 2 threads, points per second.

The per-step figure of a whole run counts everything in it (model build on the first run,
set-up, result); the rollout rows count the rollout call only (model compiled before).
"""
from __future__ import annotations

import time
from stokes_cradle.runners.bench.timing import best_of

_pc = time.perf_counter


def _models(spec, dt):
    import mujoco

    from stokes_cradle.runners.engines.native.plugin import mjcf_with_plugin
    from stokes_cradle.scenes.mujoco_builder import mjcf_from_rig
    from stokes_cradle.scenes.rig_builder import rig_from_spec

    from stokes_cradle.runners.engines.mujoco import skip_idle_constraints

    rig = rig_from_spec(spec)
    with_plugin = mujoco.MjModel.from_xml_string(mjcf_with_plugin(spec, dt=dt, rig=rig))
    bare = mujoco.MjModel.from_xml_string(mjcf_from_rig(rig, timestep=dt, spec=spec))
    for m in (bare, with_plugin):  # as the loop's stepper sets its model: the same floor
        skip_idle_constraints(m)
    return bare, with_plugin


def _start(m):
    import mujoco
    import numpy as np

    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    s = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s, spec)
    return d, s


def _rollout_s(m, n, repeat, nthread=1, states=None):
    from mujoco import rollout

    import mujoco

    d, s = _start(m)
    states = s[None, :] if states is None else states
    datas = [mujoco.MjData(m) for _ in range(max(1, nthread))]
    return best_of(lambda: rollout.rollout(m, datas, states, nstep=n), repeat)[0]


def _python_s(m, n, repeat):
    import mujoco

    def go():
        d, _ = _start(m)
        step = mujoco.mj_step
        for _ in range(n):
            step(m, d)
    return best_of(go, repeat)[0]


def _loop_runs(scene, preset, values, dt, kernel):
    import stokes_cradle as sc

    out = []
    for _ in range(2):  # the first run in the process, then the next
        t = _pc()
        r = sc.run(scene, engine="mujoco", preset=preset, dt_policy="fixed", dt=dt, verify=False, kernel=kernel,
                   **values)
        out.append((_pc() - t, r.steps, r.outcome))
    return out


def measure(scene="stokes-cradle", preset="hmu_cs_tk", values=None, dt=1e-7, repeat=3, batch=(8, 2)):
    """Figures of the module docstring as a dict of rows: label -> (seconds, steps or points)."""
    import numpy as np
    import mujoco

    import stokes_cradle as sc

    values = {"start": "contact"} if values is None else dict(values)
    rows = {}
    for kernel in ("compiled", "python"):
        first, nxt = _loop_runs(scene, preset, values, dt, kernel)
        rows[f"loop {kernel}, first run"] = (first[0], first[1])
        rows[f"loop {kernel}, next run"] = (nxt[0], nxt[1])
    n = rows["loop compiled, next run"][1]
    spec = sc.resolve(scene, preset, **values)
    bare, plug = _models(spec, dt)
    rows["bare mj_step, C loop (rollout)"] = (_rollout_s(bare, n, repeat), n)
    from stokes_cradle.runners.engines.native.loader import profiler_off

    with profiler_off():  # as the compiled loop steps (the bindings' timer callback off)
        rows["bare mj_step, C loop (rollout), profiler off"] = (_rollout_s(bare, n, repeat), n)
    rows["bare mj_step, Python loop"] = (_python_s(bare, n, repeat), n)
    rows["plugin, C loop (rollout)"] = (_rollout_s(plug, n, repeat), n)
    with profiler_off():
        rows["plugin, C loop (rollout), profiler off"] = (_rollout_s(plug, n, repeat), n)
    rows["plugin, Python loop"] = (_python_s(plug, n, repeat), n)
    points, threads = batch
    _, s = _start(plug)
    states = np.repeat(s[None, :], points, axis=0)
    vq = 1 + plug.nq  # mjSTATE_FULLPHYSICS: time, qpos, qvel, ...
    for b in range(points):  # B impact speeds: the striker's velocity scaled 0.5..1.5
        states[b, vq:vq + plug.nv] *= 0.5 + b / max(1, points - 1)
    for nt in sorted({1, threads}):
        rows[f"plugin batch, {points} points, {nt} thread(s)"] = (_rollout_s(plug, n, 1, nt, states), points)
    return {"scene": scene, "preset": preset, "values": values, "dt": dt, "steps": n, "rows": rows}


def section_i(sz, out) -> None:
    from stokes_cradle.runners.engines.native.plugin import load

    ok, why = load()
    if not ok:
        out(f"  plugin: not available ({why})")
        return
    dt = 1e-6 if sz.smoke else 1e-7
    res = measure(dt=dt, repeat=1 if sz.smoke else sz.repeat, batch=(2, 2) if sz.smoke else (8, 2))
    out(f"  {res['scene']} [{res['preset']}] {res['values']} at a fixed dt = {res['dt']:g} s, Euler; "
        f"N = {res['steps']} steps (the compiled loop's run)")
    floor = res["rows"]["bare mj_step, C loop (rollout)"]
    floor_us = 1e6 * floor[0] / floor[1]
    rows = []
    for label, (sec, count) in res["rows"].items():
        if label.startswith("plugin batch"):
            rows.append([label, f"{count / sec:,.1f} points/s", f"{1e3 * sec / count:.2f} ms/point",
                         f"{1e6 * sec / (count * res['steps']) / floor_us:.2f}x"])
        else:
            us = 1e6 * sec / count
            rows.append([label, f"{us:.2f} us/step", f"{1e3 * sec:.1f} ms/run", f"{us / floor_us:.2f}x"])
    from stokes_cradle.runners.bench.tables import print_table

    print_table(["path", "per step / point", "per run / point", "vs C floor"], rows, out)
    quiet = res["rows"]["bare mj_step, C loop (rollout), profiler off"]
    quiet_us = 1e6 * quiet[0] / quiet[1]
    nxt = res["rows"]["loop compiled, next run"]
    out(f"  the compiled loop steps with MuJoCo's profiler callback off (the bindings install one: every stage of "
        f"every step reads the clock); against the floor with it off too ({quiet_us:.2f} us/step) the compiled "
        f"next run is {1e6 * nxt[0] / nxt[1] / quiet_us:.2f}x")
    plug_quiet = res["rows"]["plugin, C loop (rollout), profiler off"]
    out(f"  the plugin stepped by mujoco.rollout with the profiler off too: {1e6 * plug_quiet[0] / plug_quiet[1]:.2f} "
        f"us/step, {1e6 * plug_quiet[0] / plug_quiet[1] / quiet_us:.2f}x that floor (the pair physics' own share of a step)")
    out("  one-time costs: 'first run' rows include the model build and set-up; 'next run' the set-up only;")
    out("  the rollout rows the rollout call only (the model compiled before).  The batch rows: per-step")
    out("  ratio = wall / (points x N) against the C floor (1 thread) - below 1x means the threads overlap.")
