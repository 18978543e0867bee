/* The step kernel of the compiled loop (issue 12; docs/compiled-loop.md).
 *
 * cr_kernel_begin takes one state of the bodies and does what one iteration of the Python
 * run loop (runners/rig/run_loop.py run) does there, up to the engine step, when that
 * iteration is *quiet*: the free-flight fast path (run_loop._coast, while the loop would
 * still try it), or the full iteration - the state checks, kinematics, the film bookkeeping
 * of FilmStates.transitions with the half-step lags and the rotation tracking, settled(),
 * the limits, DtPolicy.choose, the event guards, PairPhysics.forces_flat (and the log row).
 * It leaves the step length and the flat force list in the run.  After the engine step,
 * cr_kernel_after does the rotating-frame step of the turning pairs (after_step), evaluates
 * the guards at the new state and, if the step crossed an event (G < -1), puts the
 * runtimes back (the driver restores the engine) and returns 0: Python then retakes the
 * iteration and locates the event (runners/rig/events.py); on MuJoCo it returns 2 instead
 * and the driver locates the event itself (cradle_locate.c); else it commits the step
 * (cr_kernel_commit).
 *
 * A state is quiet when the Python iteration at it changes no film or contact state,
 * delivers no impulse, engages no pair, fires no event, does not settle and does not stop;
 * at any other state the kernel returns 0 having changed nothing (the runtimes are put back
 * from their copy) and Python takes that iteration with its own code.  So the compiled loop
 * and the Python loop take the same steps by construction, as long as the C restates the
 * Python arithmetic exactly (it does, expression by expression: tests/test_native_*.py).
 */
#include <math.h>
#include <string.h>

#include "cradle.h"

/* ---------------------------------------------------------------- state checks */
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

/* ---------------------------------------------------------------- the free-flight fast path */
/* _Coast.alive(): never once a pair has engaged, not while a pair was inside its range */
static int coast_alive(const cr_run *run) {
    int k;
    if (!run->coast_usable) return 0;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        double x_in = pm->kind == CR_WET ? pm->x_range * (1.0 + 1e-5) : 0.0;
        if (run->rt[k].engaged != 0.0) return 0;
        if (run->rt[k].x <= x_in) return 0;
    }
    return 1;
}

/* free_flight.coast's conditions on one state: every pair far outside its range, nothing
 * crossed within FreeFlight.reach (the adaptive policy's coarse step; twice the fixed step) */
static int coast_quiet(const cr_run *run, const cr_kin *kin, double dt) {
    double reach = run->fixed ? 2.0 * run->dt_fixed : run->dt_coarse;
    int k;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        double x = kin[k].x, v = kin[k].v;
        if (pm->kind == CR_WET) {
            double x_tol = pm->x_range * (1.0 + 1e-5), x_eng = pm->x_range * (1.0 + 1e-5);
            double X = pm->x_max, x_rup = pm->bridge ? pm->x_rupture : -INFINITY, xr = pm->x_range;
            if (!(x > x_tol && x > x_eng && x >= X && x > x_rup)) return 0;
            if (v > 0.0 && (x - v * dt < X || (x - xr) / v < reach)) return 0;
        } else if (pm->kind == CR_DRY) {
            if (!(x >= 0.0) || (v > 0.0 && x < v * reach)) return 0;
        } else {
            double hov = run->hard_overlap * pm->Ri, a, b;
            if (!(x > 0.0)) return 0;
            if (v > 0.0) {
                a = x / v;
                b = hov / v;
                if ((b > a ? b : a) < reach) return 0;
            }
        }
    }
    return 1;
}

/* one coasted state: _coast's bookkeeping and zero forces; 0 if it is not coasted */
static int coast_state(cr_run *run) {
    const cr_state *st = &run->st;
    double dt = run->fixed ? run->dt_fixed : run->dt_coarse;
    int k;
    if (st->t >= run->t_max || run->steps >= run->max_steps || !state_ok(run, st)) return 0;
    cr_kinematics(run, st, run->kin);
    if (!coast_quiet(run, run->kin, dt)) return 0;
    for (k = 0; k < run->n_pairs; k++) {
        cr_observe_pair(run, k, &run->kin[k], NULL, run->dt_prev);
    }
    for (k = 0; k < run->n_pairs; k++) run->rt[k].F_n = run->rt[k].F_t = run->rt[k].F_c = run->rt[k].Fn_prev = 0.0;
    memset(run->forces, 0, sizeof(double) * 6 * run->n_bodies);
    run->dt_prev = dt;
    run->dt = dt;
    return 1;
}

/* ---------------------------------------------------------------- film bookkeeping */
/* FilmStates._wet at a state of a wet pair that engaged or is in its range: 1 if nothing
 * happens (the approach leg's rebound gap is recorded), 0 if Python changes its state */
static int wet_quiet(cr_run *run, int k, const cr_pair *pm, cr_rt *r, double x, double v) {
    double va = run->v_arrest, x_reb;
    int32_t crit;
    int film = (int)r->film;
    if (r->engaged == 0.0) return 0; /* it engages here */
    if (film != CR_APPROACH && v > 0.0 && x < pm->x_f) {
        x_reb = cr_rebound_gap_of(run, k, v, &crit);
        if (x <= x_reb) return 0; /* rebound (or held together) from a stuck/rebounding/separated pair */
    }
    if (film == CR_APPROACH) {
        x_reb = cr_approach_rebound_gap(run, k, v);
        if (v > 0.0 && x <= x_reb) return 0; /* next_film_state: rebound */
        if (v < va && cr_lub_stops(pm, x, v, 1, pm->x_b > x_reb ? pm->x_b : x_reb)) return 0;
    } else if (film == CR_REBOUND) {
        if (x >= pm->x_f) return 0;
        if (v >= 0.0 || (v > -va && !pm->bridge && cr_lub_stops(pm, x, -v, 0, 0.0))) return 0;
    } else if (film == CR_AGGLOMERATED) {
        if (x >= pm->x_f) return 0;
        if (v > va) return 0;
    } else { /* separated */
        if (v > va && x < pm->x_f) return 0;
    }
    return 1;
}

/* FilmStates._dry_contact: 1 if the contact neither starts nor ends nor owes a record */
static int dry_quiet(const cr_run *run, const cr_pair *pm, cr_rt *r, double x, double v) {
    double xi = -x, xr;
    if (r->out_pending != 0.0) return 0;
    xr = cr_release_overlap(pm, r->dry_state);
    if (r->contact == 0.0) {
        if (xi > xr || (xi == xr && v > 0.0)) return 0; /* touches */
        if (v <= 0.0) {
            r->has_t_rest = 1.0;
            r->t_rest = run->st.t;
        }
    } else if (xi <= xr) {
        return 0; /* separates */
    }
    return 1;
}

/* StaggeredNormal._check_head_on: the constant inverse-mass matrix of a head-on chain of films */
static void check_head_on(cr_run *run) {
    int k, all = run->coupled && run->n_lub == run->n_pairs;
    run->head_on_checked = 1;
    for (k = 0; all && k < run->n_pairs; k++)
        all = run->pair[k].kind == CR_WET && !run->pair[k].tangential && run->kin[k].n[1] == 0.0 &&
              run->kin[k].n[2] == 0.0;
    if (all) {
        int ks[CR_MAX_PAIRS];
        for (k = 0; k < run->n_pairs; k++) ks[k] = k;
        cr_coupling_matrix(run, run->kin, ks, run->n_pairs, run->head_on_A);
        run->head_on_valid = 1;
    }
}

/* RotatingPairs._track_rotation (no crossing of x_f pending) */
static void track_rotation(const cr_run *run, const cr_pair *pm, cr_rt *r, const cr_kin *kn) {
    const double *n = kn->n, *p = r->n_prev, *ui = run->st.vel[pm->i], *uj = run->st.vel[pm->j];
    double d;
    r->beta += atan2(p[0] * n[1] - p[1] * n[0], p[0] * n[0] + p[1] * n[1] + p[2] * n[2]);
    r->n_prev[0] = n[0];
    r->n_prev[1] = n[1];
    r->n_prev[2] = n[2];
    d = kn->x + pm->Ri + pm->Rj;
    r->omega = (n[0] * (uj[1] - ui[1]) - n[1] * (uj[0] - ui[0])) / d;
}

/* FilmStates.transitions on run->rt and run->kin: 1 if the state is quiet, 0 if Python must
 * take it (CR_EVENT), -1 if it is a state the kernel does not take (CR_UNSUPPORTED) */
static int transitions_quiet(cr_run *run) {
    cr_kin *kin = run->kin;
    double va = run->v_arrest, dt_prev = run->dt_prev, lags[CR_MAX_PAIRS];
    int k;
    if (!run->head_on_checked) check_head_on(run);
    if (run->n_lub) cr_half_step_lags(run, kin, 0, lags);
    for (k = 0; k < run->n_pairs; k++) run->imp[k] = 0.0;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        cr_rt *r = &run->rt[k];
        cr_kin *kn = &kin[k];
        int engaged = r->engaged != 0.0;
        double x = kn->x, v = cr_observe_pair(run, k, kn, run->n_lub ? lags : NULL, dt_prev);
        if (pm->tangential && engaged) {
            if (r->has_cross_next != 0.0) return -1; /* the step crossed x_f: Python records the crossing */
            track_rotation(run, pm, r, kn);
        }
        if (pm->kind == CR_WET) {
            if (!engaged && !(x <= pm->x_range * (1.0 + 1e-5) && v > va)) continue;
            if (run->fire_on && !pm->tangential) { /* r5-events: the events fired here (cradle_fire.c) */
                if (!cr_fire_wet(run, k, x, v)) return 0;
            } else if (!wet_quiet(run, k, pm, r, x, v)) {
                return 0;
            }
        } else if (pm->kind == CR_DRY) {
            if (!dry_quiet(run, pm, r, x, v)) return 0;
        } else { /* hard */
            if (x <= 0.0 && v > 0.0) return 0; /* binary collision */
            if (r->film == CR_SEPARATED && x > 0.0 && v > va) r->film = CR_APPROACH;
        }
    }
    for (k = 0; k < run->n_pairs; k++)
        if (run->imp[k] != 0.0) { /* r5-events: rebound impulses fired: the simultaneous solve and the chain */
            run->hit = 1;
            return cr_fire_impulses(run);
        }
    return 1;
}

/* outcomes.settled: 1 once the outcome word can no longer change (it keeps run->s_hold) */
static int settled(cr_run *run) {
    const cr_kin *kin = run->kin;
    int k, met = 0;
    if (run->scene == CR_OBLIQUE) {
        const cr_rt *r = &run->rt[0];
        const cr_pair *pm = &run->pair[0];
        double fa, g_tol, w_tol;
        if (r->engaged == 0.0) return 0;
        if (r->film == CR_SEPARATED) return 1;
        fa = run->v_ref > 0 ? run->v_arrest / run->v_ref : 0.01;
        g_tol = run->strings ? run->arrest_g_tol * r->v_in * r->v_in / pm->x0 : 0.0;
        if (fabs(r->v_n) <= fa * r->v_in && r->g > -g_tol && r->film != CR_REBOUND) {
            run->s_hold += 1;
            if (run->s_hold >= 3) return 1; /* outcomes.S_HOLD_STATES */
        } else {
            run->s_hold = 0;
        }
        if (r->film == CR_AGGLOMERATED && r->stuck != 0.0 && kin[0].x <= r->x_reb && r->g > -g_tol) return 1;
        w_tol = 1e-9 * r->v_in / (pm->Ri + pm->Rj);
        if (r->omega0 > w_tol && r->omega < -w_tol) return 1;
        if (run->strings && fabs(r->beta) >= run->beta_stop) return 1;
        return 0;
    }
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        const cr_rt *r = &run->rt[k];
        double v = kin[k].v, s = run->settle_speed;
        if (r->engaged == 0.0) {
            if (pm->kind == CR_WET && kin[k].x < pm->x_range && -s <= v && v <= s) continue;
            return 0;
        }
        met = 1;
        if (pm->kind == CR_WET) {
            if (r->film != CR_SEPARATED && r->film != CR_AGGLOMERATED) return 0;
            if (r->film == CR_AGGLOMERATED && fabs(v) > s) return 0;
            if (r->film == CR_SEPARATED && v > s) return 0;
        } else {
            if (r->contact != 0.0 || r->out_pending != 0.0) return 0;
            if (v > s) return 0;
        }
    }
    return met;
}

/* ---------------------------------------------------------------- the step kernel */
void cr_kernel_restore(cr_run *run) {
    memcpy(run->rt, run->rt_backup, sizeof(cr_rt) * run->n_pairs);
    run->dt_prev = run->backup_dt_prev;
    run->dt_accepted = run->backup_dt_accepted;
    run->s_hold = run->backup_s_hold;
    run->head_on_checked = run->backup_head_on_checked;
    if (!run->head_on_checked) run->head_on_valid = 0;
    run->ev_n = run->ev_mark; /* r5-events: the iteration's events go with its changes */
}

static int hand_back(cr_run *run, int reason) {
    cr_kernel_restore(run);
    run->hit = 0;
    run->reason = reason;
    return 0;
}

/* the log row of the state at t with the forces held over [t, t + dt] */
static void log_row(cr_run *run) {
    double *row = run->log_rows + (int64_t)run->log_n * run->log_row;
    const cr_state *st = &run->st;
    int b, k;
    *row++ = st->t;
    for (b = 0; b < run->n_bodies; b++) {
        *row++ = st->pos[b][0];
        *row++ = st->pos[b][1];
        *row++ = st->pos[b][2];
    }
    if (run->spins)
        for (b = 0; b < run->n_bodies; b++) {
            *row++ = st->ang[b][0];
            *row++ = st->ang[b][1];
            *row++ = st->ang[b][2];
        }
    for (k = 0; k < run->n_pairs; k++) {
        const cr_rt *r = &run->rt[k];
        *row++ = r->x;
        *row++ = r->v_n;
        *row++ = r->F_n;
        *row++ = r->F_t;
        *row++ = r->beta;
        *row++ = r->omega;
        *row++ = r->F_c;
    }
}

int cr_kernel_begin(cr_run *run) {
    const cr_state *st = &run->st;
    int k, q;
    run->coasting = 0;
    run->n_guards = 0;
    run->n_rot = 0;
    run->n_set = 0;
    if (run->resume) { /* Python took this state's film states and impulses: the rest of its iteration */
        const double *vs = NULL;
        run->resume = 0;
        memcpy(run->rt_backup, run->rt, sizeof(cr_rt) * run->n_pairs);
        run->backup_dt_prev = run->dt_prev;
        run->backup_dt_accepted = run->dt_accepted;
        run->backup_s_hold = run->s_hold;
        run->backup_head_on_checked = run->head_on_checked;
        run->ev_mark = run->ev_n;
        if (run->hit) {
            cr_post_impulse_speeds(run, run->kin, run->imp, run->vpost);
            vs = run->vpost;
        }
        run->dt = cr_choose(run, run->kin, vs);
        cr_guards_start(run, run->kin, vs);
        cr_locate_prepare(run);
        q = cr_forces(run, run->dt);
        run->hit = 0;
        if (!q) return hand_back(run, CR_UNSUPPORTED);
        if (run->logging) log_row(run);
        goto prepared;
    }
    if (run->coast_on) {
        if (!coast_alive(run))
            run->coast_on = 0;
        else if (coast_state(run)) {
            run->coasting = 1;
            goto prepared;
        }
    }
    if (!state_ok(run, st)) {
        run->reason = CR_STATE;
        return 0;
    }
    cr_kinematics(run, st, run->kin);
    for (k = 0; k < run->n_pairs; k++)
        if (run->pair[k].kind == CR_WET && run->kin[k].x <= 0.0) {
            run->reason = CR_GAP;
            run->bad_pair = k;
            return 0;
        }
    memcpy(run->rt_backup, run->rt, sizeof(cr_rt) * run->n_pairs);
    run->backup_dt_prev = run->dt_prev;
    run->backup_dt_accepted = run->dt_accepted;
    run->backup_s_hold = run->s_hold;
    run->backup_head_on_checked = run->head_on_checked;
    run->ev_mark = run->ev_n;
    run->hit = 0;
    q = transitions_quiet(run);
    if (q <= 0) return hand_back(run, q < 0 ? CR_UNSUPPORTED : CR_EVENT);
    if (!run->hit && settled(run)) return hand_back(run, CR_SETTLED);
    if (st->t >= run->t_max) return hand_back(run, CR_TIME);
    if (run->steps >= run->max_steps) return hand_back(run, CR_STEPS);
    if (run->hit) { /* r5-events: as a resumed iteration, from the post-impulse speeds */
        cr_post_impulse_speeds(run, run->kin, run->imp, run->vpost);
        run->dt = cr_choose(run, run->kin, run->vpost);
        cr_guards_start(run, run->kin, run->vpost);
    } else {
        run->dt = cr_choose(run, run->kin, NULL);
        cr_guards_start(run, run->kin, NULL);
    }
    cr_locate_prepare(run);
    q = cr_forces(run, run->dt);
    run->hit = 0;
    if (!q) return hand_back(run, CR_UNSUPPORTED);
    if (run->logging) log_row(run);
prepared:
    if (run->n_strings) { /* PybulletStepper.step: the string forces from the state's positions */
        int s;
        memcpy(run->applied, run->forces, sizeof(double) * 6 * run->n_bodies);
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

int cr_kernel_after(cr_run *run) {
    if (!run->coasting) {
        cr_after_step(run);
        if (run->n_guards) {
            cr_kinematics(run, &run->st1, run->kin1);
            run->loc_G1 = cr_guards_value(run, run->kin1);
            if (run->loc_G1 < -1.0) {
                if (run->locate_on) return 2; /* the driver locates the event (cradle_locate.c) */
                cr_kernel_restore(run);
                run->reason = CR_CROSSED;
                return 0;
            }
        }
    }
    cr_kernel_commit(run);
    return 1;
}

void cr_kernel_commit(cr_run *run) {
    int k;
    if (!run->coasting) {
        /* PairPhysics.commit */
        for (k = 0; k < run->n_pairs; k++) {
            cr_rt *r = &run->rt[k];
            if (run->pair[k].kind == CR_DRY) {
                r->dry_state = r->dry_pending;
                r->dry_on = r->dry_on_pending;
            }
            if (run->pair[k].lub_index >= 0) {
                r->has_x_half = r->has_x_half_pending;
                r->x_half = r->x_half_pending;
            }
        }
        run->dt_accepted = run->dt_prev;
        if (run->logging) run->log_n++;
    }
    memcpy(&run->st, &run->st1, sizeof(cr_state));
    run->steps++;
}

void cr_kernel_log_row(cr_run *run) { log_row(run); }

/* ---------------------------------------------------------------- layout */
int cr_layout(void) { return CR_LAYOUT; }
int cr_sizeof_run(void) { return (int)sizeof(cr_run); }
int cr_sizeof_pair(void) { return (int)sizeof(cr_pair); }
int cr_sizeof_rt(void) { return (int)sizeof(cr_rt); }
int cr_sizeof_state(void) { return (int)sizeof(cr_state); }
