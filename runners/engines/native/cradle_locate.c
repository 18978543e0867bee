/* The located step of the compiled loop (r5-locate; docs/compiled-loop.md): a step that
 * would cross an event (G < -1, cr_kernel_after) is retried shorter, here in C, with the
 * trial sequence and the arithmetic of runners/rig/events.py EventGuards.locate: the
 * Illinois variant of regula falsi on G + 1/2 over [0, dt], at most MAX_TRIALS trials, the
 * longest trial that crossed nothing ('safe') taken if it does not converge, the counters
 * rejected / located / unlocated as the Python object's.  A trial is the driver's
 * (cr_trial_fn: MuJoCo's in cradle_mujoco.c): the engine back to the step's snapshot, the
 * turning pairs' retry fields back (PairPhysics.restore_retry), the forces of the iteration
 * for dt_try (with its impulses), the engine step, the rotating frame, G at the new state:
 * run_loop._TrialStep.
 *
 *   cr_locate_prepare   run_loop.RigRun._engine_step's phys.retry_token (before the forces)
 *   cr_locate_retry     run_loop._TrialStep's phys.restore_retry (before each trial's forces)
 *   cr_locate           events.EventGuards.locate
 */
#include <math.h>
#include <string.h>

#include "cradle.h"

void cr_locate_prepare(cr_run *run) {
    run->loc_hit = run->hit;
    if (run->locate_on && run->n_guards) memcpy(run->rt_retry, run->rt, sizeof(cr_rt) * run->n_pairs);
}

/* the fields staggered.py _RETRY_FIELDS names (slip, a_ext, cross_next) of every tangential pair */
void cr_locate_retry(cr_run *run) {
    int k;
    for (k = 0; k < run->n_pairs; k++) {
        cr_rt *r = &run->rt[k];
        const cr_rt *s = &run->rt_retry[k];
        if (!run->pair[k].tangential) continue;
        r->has_slip = s->has_slip;
        memcpy(r->slip_us, s->slip_us, sizeof(r->slip_us));
        memcpy(r->slip_J, s->slip_J, sizeof(r->slip_J));
        r->slip_W = s->slip_W;
        r->slip_h = s->slip_h;
        r->has_a_ext = s->has_a_ext;
        memcpy(r->a_ext, s->a_ext, sizeof(r->a_ext));
        r->a_ext_h = s->a_ext_h;
        r->has_cross_next = s->has_cross_next;
        memcpy(r->cross_next, s->cross_next, sizeof(r->cross_next));
    }
    run->hit = run->loc_hit;
}

/* EventGuards.locate from the rejected first trial (run->dt, run->loc_G1): 1 = the accepted
 * trial is in st1 / kin1 with its forces and runtimes (the caller commits it); 0 = the engine
 * failed in a trial (run->reason CR_UNSTABLE, the runtimes as after that trial's forces);
 * -1 = a trial the kernel does not take (its forces unsupported): nothing counted, the caller
 * hands the step back to Python as crossed.  (run->loc_G0: EventGuards.start's G0, which
 * cr_guards_start leaves.) */
int cr_locate(cr_run *run, cr_trial_fn trial) {
    double dt0 = run->dt, a = 0.0, fa = run->loc_G0 + 0.5, b = dt0, fb = run->loc_G1 + 0.5;
    double safe = 0.0, last = 0.0, G = 0.0;
    int64_t rejected = 0;
    int it, q;
    for (it = 0; it < run->loc_max_trials; it++) {
        double c = fb != fa ? b - fb * (b - a) / (fb - fa) : 0.5 * (a + b), lo, hi, fc;
        if (a < b) {
            lo = a;
            hi = b;
        } else {
            lo = b;
            hi = a;
        }
        if (!(lo < c && c < hi)) c = 0.5 * (a + b);
        rejected++;
        q = trial(run, c, &G);
        if (q <= 0) goto failed;
        last = c;
        if (-1.0 <= G && G <= 0.0) {
            run->loc_rejected += rejected;
            run->loc_located++;
            run->loc_steps++;
            return 1;
        }
        if (G > 0.0 && c > safe) safe = c;
        fc = G + 0.5;
        if ((fc > 0.0) == (fb > 0.0)) {
            fa *= 0.5; /* Illinois: the retained end's value halved */
        } else {
            a = b;
            fa = fb;
        }
        b = c;
        fb = fc;
        if (fabs(b - a) <= 1e-15 * dt0) break;
    }
    if (safe > 0.0 && last != safe) {
        rejected++;
        q = trial(run, safe, &G);
        if (q <= 0) goto failed;
    }
    run->loc_rejected += rejected;
    run->loc_unlocated++;
    run->loc_steps++;
    return 1;
failed:
    if (q < 0) return -1;
    run->loc_rejected += rejected; /* as the Python counter, which counts a trial before it runs */
    run->reason = CR_UNSTABLE;
    return 0;
}
