/* The step kernel of the compiled loop (issue 12; docs/compiled-loop.md).
 *
 * cr_kernel_begin takes one state of the bodies and, if the Python run loop
 * (runners/rig/run_loop.py) would do nothing at it but bookkeeping and one zero-force step,
 * does what the loop does there and leaves the step length and the (zero) force list in the
 * run; cr_kernel_commit accepts the step.  At any other state it returns 0 *before changing
 * anything* and Python takes that iteration with its own code.  So both loops take the same
 * steps by construction.
 *
 * Coverage (phase 1, the Python loop of main 0ebc417): the states of the loop's own
 * free-flight fast path (run_loop._coast), restated condition by condition - no pair
 * engaged, every pair outside its interaction range by the margins _coast checks, the
 * coarse (or fixed) step, the state checks passing, the time and step limits not reached.
 * The film states (wt-i9a's staggered films, half-step lags and located events, wt-i9b's
 * rotating frame) are phase 2: docs/compiled-loop.md lists what to port; the kernels of
 * cradle_kernels.c are the pair physics that already matches today's Python.
 *
 * The MuJoCo driver that calls this kernel between mj_step calls is cradle_mujoco.c;
 * PyBullet has no C API: Python steps it and calls the kernel (runners/engines/native/driver.py).
 */
#include <math.h>
#include <string.h>

#include "cradle.h"

#define ENGAGE_TOL 1e-5 /* dt_policy.ENGAGE_TOL */

/* run_loop._state_ok: every position finite, kinetic energy finite and <= e_max */
static int state_ok(const cr_run *run, const cr_state *st) {
    double e = 0.0, s = 0.0;
    int b;
    for (b = 0; b < run->n_bodies; b++) {
        const double *p = st->pos[b], *u = st->vel[b], *w = st->ang[b];
        double hM = run->halves[b][0], hI = run->halves[b][1];
        s += p[0] + p[1] + p[2];
        e += hM * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) + hI * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    }
    return isfinite(s) && isfinite(e) && e <= run->e_max;
}

/* The step of a coasted state: the fixed step, or the adaptive policy's coarse one */
static double coast_dt(const cr_run *run) { return run->fixed ? run->dt_fixed : run->dt_coarse; }

/* run_loop._coast's conditions on one state: 1 if every pair is far outside its range and
 * the dt policy would take the coarse step (module docstring of run_loop._coast) */
static int coast_quiet(const cr_run *run, const cr_kin *kin) {
    double dt = coast_dt(run), dt_coarse = run->dt_coarse;
    int k, fixed = run->fixed;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        double x = kin[k].x, v = kin[k].v;
        if (pm->kind == CR_WET) {
            double x_tol = pm->x_range * (1.0 + 1e-5), x_eng = pm->x_range * (1.0 + ENGAGE_TOL);
            double X = pm->x_max, x_rup = pm->bridge ? pm->x_rupture : -INFINITY, xr = pm->x_range;
            if (!(x > x_tol && x > x_eng && x >= X && x > x_rup)) return 0;
            if (v > 0.0 && (x - v * dt < X || (!fixed && (x - xr) / v < dt))) return 0;
        } else if (pm->kind == CR_DRY) {
            if (!(x >= 0.0) || (!fixed && v > 0.0 && x < v * dt_coarse)) return 0;
        } else { /* hard */
            double hov = run->hard_overlap * pm->Ri, a, b;
            if (!(x > 0.0)) return 0;
            if (!fixed && v > 0.0) {
                a = x / v;
                b = hov / v;
                if ((a >= b ? a : b) < dt) return 0;
            }
        }
    }
    return 1;
}

int cr_kernel_begin(cr_run *run) {
    const cr_state *st = &run->st;
    double dt;
    int k;
    for (k = 0; k < run->n_pairs; k++)
        if (run->rt[k].engaged) { /* _Coast.alive(): never again once a pair has engaged */
            run->reason = CR_UNSUPPORTED;
            return 0;
        }
    if (st->t >= run->t_max) {
        run->reason = CR_TIME;
        return 0;
    }
    if (run->steps >= run->max_steps) {
        run->reason = CR_STEPS;
        return 0;
    }
    if (!state_ok(run, st)) {
        run->reason = CR_STATE;
        return 0;
    }
    cr_kinematics(run, st, run->kin);
    if (!coast_quiet(run, run->kin)) {
        run->reason = CR_EVENT;
        return 0;
    }
    /* (settled() is None at every such state: no pair has engaged) */
    dt = coast_dt(run);
    for (k = 0; k < run->n_pairs; k++) { /* the bookkeeping of FilmStates.transitions */
        cr_rt *r = &run->rt[k];
        double x = run->kin[k].x, v = run->kin[k].v;
        r->x_prev = r->x;
        r->x = x;
        r->v_n = v;
        if (r->has_v_prev && run->dt_prev > 0.0) r->g = (v - r->v_prev) / run->dt_prev + r->Fn_prev / run->pair[k].m;
        r->v_prev = v;
        r->has_v_prev = 1;
        if (x < r->x_min) r->x_min = x;
    }
    for (k = 0; k < run->n_pairs; k++) /* the zero forces of forces_flat */
        run->rt[k].F_n = run->rt[k].F_t = run->rt[k].F_c = run->rt[k].Fn_prev = 0.0;
    memset(run->forces, 0, sizeof(double) * 6 * run->n_bodies);
    run->dt_prev = dt;
    run->dt = dt;
    if (run->n_strings) { /* PybulletStepper.step: the string forces from the state's positions */
        int s;
        memset(run->applied, 0, sizeof(double) * 6 * run->n_bodies);
        for (s = 0; s < run->n_strings; s++) {
            const cr_string *sg = &run->pb_strings[s];
            const double *p = st->pos[sg->sphere];
            double dx = p[0] - sg->px, dy = p[1] - sg->py, dz = p[2] - sg->pz;
            double d = sqrt(dx * dx + dy * dy + dz * dz);
            if (d > sg->L) {
                double c = -sg->k * (d - sg->L) / d, *f = run->applied + 6 * sg->sphere;
                f[0] += c * dx;
                f[1] += c * dy;
                f[2] += c * dz;
            }
        }
    }
    return 1;
}

void cr_kernel_commit(cr_run *run) { run->steps++; }

/* ---------------------------------------------------------------- layout */
int cr_layout(void) { return CR_LAYOUT; }
int cr_sizeof_run(void) { return (int)sizeof(cr_run); }
int cr_sizeof_pair(void) { return (int)sizeof(cr_pair); }
int cr_sizeof_rt(void) { return (int)sizeof(cr_rt); }
int cr_sizeof_state(void) { return (int)sizeof(cr_state); }
