"""The compiled loop steps MuJoCo with its profiler callback off (docs/compiled-loop.md,
How a run goes): the answers are the same bit for bit as the Python loop's (which steps
through the bindings with the profiler on), and the callback is put back after the run,
a user's own included."""
from __future__ import annotations

import mujoco

import stokes_cradle as sc
from stokes_cradle.runners.engines.native import loader


def _callback():
    assert loader.mujoco_status()[0], loader.mujoco_status()[1]
    return loader.profiler_callback()


def _film_run(kernel):
    return sc.run("stokes-cradle", engine="mujoco", preset="hmu_cs_tk", start="contact", verify=False,
                  kernel=kernel)


def test_the_profiler_is_off_while_the_loop_steps_and_put_back_after():
    before = _callback()
    assert before, "the bindings install a timer callback at import"
    seen = []
    real_advance = loader.library().cr_mj_advance

    def advance(run, budget):  # what the C loop sees while it steps
        seen.append(loader.profiler_callback())
        return real_advance(run, budget)

    lib = loader.library()
    lib.cr_mj_advance = advance
    try:
        compiled = _film_run("compiled")
    finally:
        lib.cr_mj_advance = real_advance
    assert seen and all(v is None for v in seen)
    assert _callback() == before
    python = _film_run("python")  # the bindings' mj_step, the profiler on
    assert compiled.extra["kernel"]["loop"] == "compiled" and compiled.extra["kernel"]["compiled_steps"] > 0
    # the timers touch no physics: the same steps and the same doubles
    assert (compiled.outcome, compiled.steps, compiled.velocities, compiled.restitution) == \
        (python.outcome, python.steps, python.velocities, python.restitution)


def test_a_users_timer_callback_is_kept():
    calls = []

    def clock():
        calls.append(1)
        return float(len(calls))

    mujoco.set_mjcb_time(clock)
    try:
        user = _callback()
        _film_run("compiled")
        assert _callback() == user and mujoco.get_mjcb_time() is clock
    finally:
        mujoco.set_mjcb_time(None)
