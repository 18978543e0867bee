/* The dt policy and the event guards of one step of the compiled loop (issue 12 phase 2;
 * docs/compiled-loop.md), each the restatement of the Python loop's code of the day:
 *
 *   cr_post_impulse_speeds  runners/rig/impulses.py ReboundImpulses.post_impulse_speeds
 *   cr_choose               runners/rig/dt_policy.py DtPolicy.choose
 *   cr_guards_start         runners/rig/events.py EventGuards.start (and its G0, run->loc_G0)
 *   cr_guards_value         runners/rig/events.py EventGuards.value (trial_speeds)
 */
#include <math.h>

#include "cradle.h"

#define ENGAGE_TOL 1e-5   /* dt_policy.ENGAGE_TOL */
#define TURNING 1e-3      /* film.TURNING */
#define TOUCH_BAND 1e-2   /* film.TOUCH_BAND */
#define ARREST_BAND 0.25  /* events.ARREST_BAND */

/* ---------------------------------------------------------------- dt policy */
/* dt_policy._cover: the step that moves a gap by dist at speed v and closing acceleration g */
static double cover(double dist, double v, double g) {
    if (g <= 0.0) return dist / v;
    return 2.0 * dist / (v + sqrt(v * v + 4.0 * g * dist));
}

/* ReboundImpulses.post_impulse_speeds: every pair's approach speed after the impulses imp */
void cr_post_impulse_speeds(const cr_run *run, const cr_kin *kin, const double *imp, double *out) {
    double du[CR_MAX_BODIES][3];
    int k;
    cr_body_velocity_changes(run, kin, imp, du);
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        const cr_rt *r = &run->rt[k];
        const double *n = kin[k].n, *di = du[pm->i], *dj = du[pm->j];
        double v0 = pm->tangential && r->has_n_prev != 0.0 ? r->v_n : kin[k].v;
        out[k] = v0 - ((dj[0] - di[0]) * n[0] + (dj[1] - di[1]) * n[1] + (dj[2] - di[2]) * n[2]);
    }
}

double cr_choose(cr_run *run, const cr_kin *kin, const double *vstar) {
    double dt, f = run->gap_fraction, v_ref = run->v_ref > 0.0 ? run->v_ref : 1.0;
    int k;
    if (run->fixed) return run->dt_fixed;
    dt = run->dt_coarse;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        const cr_rt *r = &run->rt[k];
        double x = kin[k].x, v = vstar ? vstar[k] : kin[k].v, d;
        if (pm->kind == CR_WET) {
            double xr = pm->x_range;
            if (v > 0.0 && x > xr * (1.0 + ENGAGE_TOL)) {
                d = (x - xr) / v;
            } else if (v > 0.0) {
                int32_t crit;
                double x_reb = cr_rebound_gap_of(run, k, v, &crit), rem = x - x_reb, window = run->rebound_window * x_reb;
                double g = r->g > 0.0 ? r->g : 0.0;
                if (rem <= 0.0) {
                    d = run->landing_overshoot * x_reb / v;
                } else if (rem > window || x >= pm->x_max) {
                    d = cover(f * rem, v, g);
                } else {
                    double delta = rem + run->landing_overshoot * x_reb, w_end;
                    if (delta >= x) delta = 0.5 * (x + rem);
                    w_end = v - pm->K * cr_film_integral(x - delta, x, pm->x_max);
                    d = w_end > 0.0 ? cover(delta, w_end, g) : cover(f * window, v, g);
                }
            } else if (x < xr && v < 0.0) {
                d = -f * x / v;
            } else {
                d = INFINITY;
            }
            if (x < xr && r->engaged != 0.0) {
                double om = pm->tangential ? fabs(r->omega) : 0.0, cap;
                if (om * (x + pm->Ri + pm->Rj) > TURNING * v_ref)
                    cap = run->rotation_step / om;
                else
                    cap = xr / (run->film_steps * v_ref);
                if (cap < d) d = cap;
                if (pm->bridge && r->film != CR_SEPARATED) {
                    double Fc = cr_bridge_force(pm, x);
                    if (Fc > 0.0) {
                        double da = sqrt(2.0 * f * (pm->x_b > x ? pm->x_b : x) * pm->m / Fc);
                        if (da < d) d = da;
                    }
                }
            }
        } else if (pm->kind == CR_DRY) {
            double t_step = pm->t_contact / run->contact_steps;
            if (x < 0.0) {
                d = (v > 1e-6 * v_ref || v < -1e-6 * v_ref || -x > 1e-9 * pm->Ri) ? t_step : INFINITY;
            } else if (v > 0.0 && x < v * run->dt_coarse) {
                double xv = x / v;
                d = t_step > xv ? t_step : xv;
            } else {
                d = INFINITY;
            }
            if (r->out_pending != 0.0 && t_step < d) d = t_step;
        } else { /* hard */
            if (v > 0.0) {
                double a = x / v, b = run->hard_overlap * pm->Ri / v;
                d = b > a ? b : a;
            } else {
                d = INFINITY;
            }
        }
        if (d < dt) dt = d;
    }
    if (dt < run->dt_min) dt = run->dt_min;
    return dt;
}

/* ---------------------------------------------------------------- event guards */
static void add_guard(cr_run *run, int k, int kind, double sc, double c) {
    int g = run->n_guards++;
    run->guard_k[g] = k;
    run->guard_kind[g] = kind;
    run->guard_sc[g] = sc;
    run->guard_c[g] = c;
}

/* EventGuards.start's G0: the smallest scaled guard at the step's start, with the speeds the
 * guards are set up from (r5-locate: the located step's first bracket, cradle_locate.c) */
/* One guard's scaled value at gap x and speed v (EventGuards' table, events.py: positive
 * while the event has not happened); a hard guard's c is 0, so (x - c) is x to the bit */
static double scaled_guard(cr_run *run, int g, double x, double v) {
    int k = run->guard_k[g], kind = run->guard_kind[g];
    double sc = run->guard_sc[g], c = run->guard_c[g];
    if (kind == CR_G_REB) {
        int32_t crit;
        return (x - cr_rebound_gap_of(run, k, v > 0.0 ? v : 0.0, &crit)) / sc;
    } else if (kind == CR_G_ENTRY || kind == CR_G_HARD) {
        return (x - c) / sc;
    } else if (kind == CR_G_EXIT) {
        return (c - x) / sc;
    } else if (kind == CR_G_ARREST) {
        return (v - c) / sc;
    } else if (kind == CR_G_TOUCH) {
        return (x + c) / sc;
    }
    return (-x - c) / sc;
}

static double guards_g0(cr_run *run, const cr_kin *kin, const double *vs) {
    double G0 = INFINITY;
    int g;
    for (g = 0; g < run->n_guards; g++) {
        int k = run->guard_k[g];
        double val = scaled_guard(run, g, kin[k].x, vs ? vs[k] : kin[k].v);
        if (val < G0) G0 = val;
    }
    return G0;
}

void cr_guards_start(cr_run *run, const cr_kin *kin, const double *vstar) {
    double tol = run->ev_tol, va = run->v_arrest;
    int k;
    run->n_guards = 0;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        const cr_rt *r = &run->rt[k];
        double x = kin[k].x, v = vstar ? vstar[k] : kin[k].v;
        if (pm->kind == CR_WET) {
            int32_t crit;
            double xr;
            int engaged = r->engaged != 0.0, film = (int)r->film;
            if (!engaged) {
                double b = pm->x_range * (1.0 + ENGAGE_TOL);
                if (x > b) {
                    if (v > 0.0) add_guard(run, k, CR_G_ENTRY, tol * pm->x_range, b);
                    continue;
                }
                if (v <= va) continue;
            }
            xr = cr_rebound_gap_of(run, k, v > 0.0 ? v : 0.0, &crit);
            if (x > xr) {
                double lo = 1e-3 * pm->x0;
                add_guard(run, k, CR_G_REB, tol * (lo > xr ? lo : xr), 0.0);
            }
            if (!engaged) continue;
            if ((film == CR_REBOUND || film == CR_AGGLOMERATED) && x < pm->x_f && !pm->tangential)
                add_guard(run, k, CR_G_EXIT, tol * pm->x_f, pm->x_f);
            if (film == CR_APPROACH && v > va && va > 0.0 && !pm->tangential)
                add_guard(run, k, CR_G_ARREST, ARREST_BAND * va, va);
        } else if (pm->kind == CR_DRY) {
            double xr = cr_release_overlap(pm, r->dry_state), sc = tol * pm->dry_scale;
            if (r->contact != 0.0) {
                if (-x > xr) add_guard(run, k, CR_G_RELEASE, sc, xr);
            } else if (x + xr > 0.0) {
                sc *= TOUCH_BAND;
                add_guard(run, k, CR_G_TOUCH, sc, xr);
            }
        } else {
            if (x > 0.0) add_guard(run, k, CR_G_HARD, run->hard_overlap * pm->Ri, 0.0);
        }
    }
    run->loc_G0 = run->n_guards ? guards_g0(run, kin, vstar) : INFINITY;
}

double cr_guards_value(cr_run *run, const cr_kin *kin1) {
    double G = INFINITY, v[CR_MAX_PAIRS];
    int g, have_v = 0;
    for (g = 0; g < run->n_guards; g++) {
        int k = run->guard_k[g], kind = run->guard_kind[g], needs_v = kind == CR_G_REB || kind == CR_G_ARREST;
        double val;
        if (needs_v && !have_v) {
            int q;
            /* a film's gap at or below zero: the trial went through it (EventGuards.value) */
            for (q = 0; q < run->n_pairs; q++)
                if (run->pair[q].lub_index >= 0 && kin1[q].x <= 0.0) return -INFINITY;
            for (q = 0; q < run->n_pairs; q++) v[q] = kin1[q].v;
            if (run->n_lub) {
                double lags[CR_MAX_PAIRS];
                cr_half_step_lags(run, kin1, 1, lags);
                for (q = 0; q < run->n_pairs; q++)
                    if (lags[q] != 0.0) v[q] -= lags[q];
            }
            have_v = 1;
        }
        val = scaled_guard(run, g, kin1[k].x, needs_v ? v[k] : 0.0);
        if (val < G) G = val;
    }
    return G;
}

