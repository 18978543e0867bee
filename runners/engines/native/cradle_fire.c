/* Film events and rebound impulses fired inside the compiled loop (issue 22; docs/compiled-loop.md,
 * "events fired in C"), each the restatement of the Python loop's code of the day:
 *
 *   cr_fire_wet       runners/rig/film.py FilmStates._wet (with _engage, _record_out)
 *   cr_fire_impulses  runners/rig/impulses.py ReboundImpulses._resolve_simultaneous and _chain
 *                     (simultaneous_impulses up to two pairs, post_impulse_speeds)
 *
 * Each event is written to run->ev (time, pair, kind code, the numbers its detail text and
 * the Python-only runtime fields need); driver.py replays them into RigRun.events in order
 * (runners/engines/native/fired.py formats the texts).  What these functions cannot do as
 * Python does - a jump through the film (a failure), three or more pairs solved at once
 * (numpy), a chain that does not settle, a full event buffer - returns 0: the kernel puts
 * everything back (cr_kernel_restore, which also drops this iteration's events) and Python
 * takes the iteration.
 */
#include <math.h>
#include <string.h>

#include "cradle.h"

/* one event record; 0 if the buffer is full (Python takes the iteration) */
static double *ev_push(cr_run *run, int k, int code) {
    double *e;
    if (run->ev_n >= CR_EV_CAP) return NULL;
    e = run->ev[run->ev_n++];
    memset(e, 0, sizeof(double) * CR_EV_DOUBLES);
    e[0] = run->st.t;
    e[1] = (double)k;
    e[2] = (double)code;
    return e;
}

/* FilmStates._engage: the engagement record (n, u_j - u_i into e[at..at+5]) */
static void engage(cr_run *run, const cr_pair *pm, cr_rt *r, const double n[3], double v, double *e, int at) {
    const double *ui = run->st.vel[pm->i], *uj = run->st.vel[pm->j];
    int c;
    r->engaged = 1.0;
    r->v_in = v;
    r->has_n_prev = 1.0;
    for (c = 0; c < 3; c++) {
        r->n_prev[c] = n[c];
        e[at + c] = n[c];
        e[at + 3 + c] = uj[c] - ui[c];
    }
}

/* FilmStates._record_out with post = 0: u_j - u_i and n at separation into e[at..at+5] */
static void record_out(const cr_run *run, const cr_pair *pm, const double n[3], double *e, int at) {
    const double *ui = run->st.vel[pm->i], *uj = run->st.vel[pm->j];
    double s = 0.0 * (1.0 / pm->Mi + 1.0 / pm->Mj);
    int c;
    for (c = 0; c < 3; c++) {
        e[at + c] = uj[c] - ui[c] + s * n[c];
        e[at + 3 + c] = n[c];
    }
}

/* an event with (x, v) and nothing else */
static int ev_xv(cr_run *run, int k, int code, double x, double v) {
    double *e = ev_push(run, k, code);
    if (!e) return 0;
    e[3] = x;
    e[4] = v;
    return 1;
}

/* the film holds the pair (agglomerated): the event (code) with (x, v) */
static int stick(cr_run *run, cr_rt *r, int k, int code, double x, double v) {
    r->film = CR_AGGLOMERATED;
    r->stuck = 1.0;
    return ev_xv(run, k, code, x, v);
}

/* the rebound impulse m (1 + e_dry) v (eq. 2.4) and the film in rebound: the event (code)
 * with (x, v, x_reb, criterion); NULL if the event buffer is full (Python takes it) */
static double *rebound(cr_run *run, const cr_pair *pm, cr_rt *r, int k, int code, double x, double v, double x_reb,
                       double crit) {
    double *e;
    run->imp[k] = pm->m * (1.0 + pm->e_dry) * v;
    r->film = CR_REBOUND;
    r->bounced = 1.0;
    e = ev_push(run, k, code);
    if (!e) return NULL;
    e[3] = x;
    e[4] = v;
    e[5] = x_reb;
    e[6] = crit;
    return e;
}

/* the pair leaves its film at x_f: the event (code) with (x, v) and the out record */
static int separate(cr_run *run, const cr_pair *pm, cr_rt *r, int k, int code, double x, double v) {
    double *e;
    r->film = CR_SEPARATED;
    e = ev_push(run, k, code);
    if (!e) return 0;
    e[3] = x;
    e[4] = v;
    record_out(run, pm, run->kin[k].n, e, 5);
    return 1;
}

/* FilmStates._wet at a state of a wet pair that engaged or is in its range (not a turning
 * pair): its transition, events and impulse (run->imp[k]); 1 done, 0 Python takes it.
 * Over 80 lines as _wet is: one branch per film state over plain doubles, kept in _wet's
 * order so that the two read side by side. */
int cr_fire_wet(cr_run *run, int k, double x, double v) {
    const cr_pair *pm = &run->pair[k];
    cr_rt *r = &run->rt[k];
    const double *n = run->kin[k].n;
    double va = run->v_arrest, x_reb, *e;
    int32_t crit;
    int film;
    if (r->engaged == 0.0) {
        if (!(x <= pm->x_range * (1.0 + 1e-5) && v > va)) return 1;
        e = ev_push(run, k, CR_EV_FILM_CONTACT);
        if (!e) return 0;
        e[3] = x;
        e[4] = v;
        engage(run, pm, r, n, v, e, 5);
    }
    film = (int)r->film;
    if (film != CR_APPROACH && v > 0.0 && x < pm->x_f) {
        x_reb = cr_rebound_gap_of(run, k, v, &crit);
        if (x <= x_reb && film == CR_REBOUND && pm->bridge && r->g > 0.0) {
            r->film = CR_AGGLOMERATED;
            r->stuck = 1.0;
            e = ev_push(run, k, CR_EV_HELD);
            if (!e) return 0;
            e[3] = x;
            e[4] = v;
            e[5] = x_reb;
            return 1;
        }
        if (x <= x_reb) {
            r->x_reb = x_reb;
            r->crit = crit;
            e = rebound(run, pm, r, k, CR_EV_REBOUND_AGAIN, x, v, x_reb, crit);
            if (!e) return 0;
            e[7] = film;
            return 1;
        }
    }
    if (film == CR_APPROACH) {
        x_reb = cr_approach_rebound_gap(run, k, v); /* records x_reb and the criterion when v > 0 */
        if (v > 0.0 && x <= x_reb) {
            double x_lim = x_reb < pm->x_range ? x_reb : pm->x_range;
            if (r->x_prev > x_lim && x < (1.0 - run->rebound_tolerance) * x_lim) return 0; /* jumped: Python fails */
            return rebound(run, pm, r, k, CR_EV_REBOUND, x, v, x_reb, r->crit) != NULL;
        } else if (v < va && cr_lub_stops(pm, x, v, 1, pm->x_b > x_reb ? pm->x_b : x_reb)) {
            return stick(run, r, k, CR_EV_ARRESTED, x, v);
        }
    } else if (film == CR_REBOUND) {
        if (x >= pm->x_f) {
            return separate(run, pm, r, k, CR_EV_SEPARATED, x, v);
        } else if (v >= 0.0 || (v > -va && !pm->bridge && cr_lub_stops(pm, x, -v, 0, 0.0))) {
            return stick(run, r, k, CR_EV_STOPPED, x, v);
        }
    } else if (film == CR_AGGLOMERATED) {
        if (x >= pm->x_f) {
            return separate(run, pm, r, k, CR_EV_SEPARATED_STUCK, x, v);
        } else if (v > va) {
            r->film = CR_APPROACH;
            return ev_xv(run, k, CR_EV_REAPPROACH, x, v);
        }
    } else if (v > va && x < pm->x_f) { /* separated */
        r->film = CR_APPROACH;
        return ev_xv(run, k, CR_EV_FRESH, x, v);
    }
    return 1;
}

/* impulses.simultaneous_impulses for up to two pairs at once: J (N s) of the pairs ks
 * rebounding from approach speeds sp (m/s); 0 if the active set has three or more pairs
 * (the Python solve uses numpy) */
static int simultaneous(const cr_run *run, const int *ks, const double *sp, int P, double *J) {
    int active[CR_MAX_PAIRS], na = P, a;
    for (a = 0; a < P; a++) {
        active[a] = a;
        J[a] = 0.0;
    }
    while (na) {
        double b[CR_MAX_PAIRS], sol[2];
        int sub[CR_MAX_PAIRS], worst = 0;
        for (a = 0; a < na; a++) {
            sub[a] = ks[active[a]];
            b[a] = (1.0 + run->pair[sub[a]].e_dry) * sp[active[a]];
        }
        if (na == 1) {
            sol[0] = b[0] * run->pair[sub[0]].m;
        } else if (na == 2) {
            double A[4], det;
            cr_coupling_matrix(run, run->kin, sub, 2, A);
            det = A[0] * A[3] - A[1] * A[2];
            sol[0] = (A[3] * b[0] - A[1] * b[1]) / det;
            sol[1] = (A[0] * b[1] - A[2] * b[0]) / det;
        } else {
            return 0;
        }
        for (a = 1; a < na; a++) /* min(range(len(sol)), key=...): the first smallest */
            if (sol[a] < sol[worst]) worst = a;
        if (sol[worst] >= 0.0) {
            for (a = 0; a < na; a++) J[active[a]] = sol[a];
            return 1;
        }
        for (a = worst; a + 1 < na; a++) active[a] = active[a + 1];
        na--;
    }
    return 1;
}

/* ReboundImpulses._resolve_simultaneous then _chain on run->imp (some non-zero), with the
 * chain's events; 1 done, 0 Python takes the iteration.  Over 80 lines: the two Python
 * methods in one, as the chain's rounds reuse the resolved impulses in place. */
int cr_fire_impulses(cr_run *run) {
    int ks[CR_MAX_PAIRS], nf = 0, k, a, round;
    double sp[CR_MAX_PAIRS], J[CR_MAX_PAIRS], vstar[CR_MAX_PAIRS];
    for (k = 0; k < run->n_pairs; k++)
        if (run->imp[k] != 0.0) ks[nf++] = k;
    if (nf >= 2) {
        for (a = 0; a < nf; a++) {
            const cr_pair *pm = &run->pair[ks[a]];
            sp[a] = run->imp[ks[a]] / (pm->m * (1.0 + pm->e_dry));
        }
        if (!simultaneous(run, ks, sp, nf, J)) return 0;
        for (a = 0; a < nf; a++) run->imp[ks[a]] = J[a];
    }
    for (round = 0; round < 200; round++) {
        double xr[CR_MAX_PAIRS];
        int32_t cr[CR_MAX_PAIRS];
        int nd = 0;
        cr_post_impulse_speeds(run, run->kin, run->imp, vstar);
        for (k = 0; k < run->n_pairs; k++) {
            const cr_pair *pm = &run->pair[k];
            const cr_rt *r = &run->rt[k];
            double v = vstar[k], x = run->kin[k].x;
            if (v <= 0.0) continue;
            if (pm->kind == CR_WET) {
                int32_t crit;
                double x_reb;
                if (r->film == CR_SEPARATED || (r->film == CR_AGGLOMERATED && x >= pm->x_f)) continue;
                if (r->engaged == 0.0 && !(x < pm->x_range)) continue;
                x_reb = cr_rebound_gap_of(run, k, v, &crit);
                if (x > x_reb) continue;
                xr[nd] = x_reb;
                cr[nd] = crit;
            } else if (pm->kind == CR_HARD) {
                if (x > 0.0) continue;
                xr[nd] = 0.0;
                cr[nd] = -1;
            } else {
                continue;
            }
            ks[nd] = k;
            sp[nd++] = v;
        }
        if (!nd) return 1;
        if (!simultaneous(run, ks, sp, nd, J)) return 0;
        for (a = 0; a < nd; a++) {
            const cr_pair *pm;
            cr_rt *r;
            double *e, v = sp[a];
            k = ks[a];
            if (J[a] <= 0.0) continue; /* dropped from this round's set; checked again in the next */
            pm = &run->pair[k];
            r = &run->rt[k];
            e = ev_push(run, k, pm->kind == CR_WET ? CR_EV_CHAIN : CR_EV_CHAIN_HARD);
            if (!e) return 0;
            e[3] = run->kin[k].x;
            e[4] = v;
            e[5] = xr[a];
            e[6] = cr[a];
            if (r->engaged == 0.0) {
                e[7] = 1.0;
                engage(run, pm, r, run->kin[k].n, v, e, 8);
            }
            if (pm->kind == CR_WET) {
                r->x_reb = xr[a];
                r->crit = cr[a];
            }
            run->imp[k] += J[a];
            r->film = pm->kind == CR_WET ? CR_REBOUND : CR_SEPARATED;
            r->bounced = 1.0;
        }
    }
    return 0; /* the chain did not settle: Python raises */
}
