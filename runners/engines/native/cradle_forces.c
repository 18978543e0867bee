/* The pieces of one injected step of the compiled loop (issue 12 phase 2;
 * docs/compiled-loop.md), each the restatement of the Python loop's code of the day:
 *
 *   cr_body_velocity_changes  runners/rig/impulses.py body_velocity_changes
 *   cr_half_step_lags   runners/rig/staggered.py StaggeredNormal.half_step_lags
 *   cr_forces           runners/rig/pair_physics.py PairPhysics.forces_flat (no rebound
 *                       impulse: a quiet step), with StaggeredNormal._lubrication (the film
 *                       impulse exact over the half-step gaps, two films sharing a sphere
 *                       solved together), ._dry_impulses (velocity-Verlet dry kicks),
 *                       RotatingPairs._rotating and tangential_lubrication
 *   cr_after_step       runners/rig/tangential.py RotatingPairs.after_step
 *   cr_observe_pair     runners/rig/pair_physics.py: the per-pair record of a state (x, v_n, g, x_min, lag)
 *
 * The dt policy and the event guards are in cradle_events.c, which calls the pieces here
 * (never the other way round).
 */
#include <math.h>
#include <string.h>

#include "cradle.h"

#define TURNING 1e-3      /* film.TURNING */

/* ---------------------------------------------------------------- impulses */
/* impulses.body_velocity_changes: every body's velocity change (m/s) from the normal
 * impulses J[k] (N s, + pushes pair k apart) along the pairs' normals, summed in pair order */
void cr_body_velocity_changes(const cr_run *run, const cr_kin *kin, const double *J, double du[][3]) {
    int k, b;
    for (b = 0; b < CR_MAX_BODIES; b++) du[b][0] = du[b][1] = du[b][2] = 0.0;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        double Jk = J[k];
        int c;
        if (Jk == 0.0) continue;
        for (c = 0; c < 3; c++) {
            du[pm->i][c] -= Jk * kin[k].n[c] / pm->Mi;
            du[pm->j][c] += Jk * kin[k].n[c] / pm->Mj;
        }
    }
}

/* ---------------------------------------------------------------- half-step lags */
void cr_half_step_lags(cr_run *run, const cr_kin *kin, int pending, double *lags) {
    double Jhs[CR_MAX_PAIRS];
    int k, any_half = 0;
    for (k = 0; k < run->n_pairs; k++) lags[k] = 0.0;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        cr_rt *r = &run->rt[k];
        double Jh = 0.0, has, xh;
        if (pm->lub_index < 0) continue;
        has = pending ? r->has_x_half_pending : r->has_x_half;
        xh = pending ? r->x_half_pending : r->x_half;
        if (has != 0.0) {
            double x = kin[k].x, X = pm->x_max;
            if (x < X || xh < X) {
                Jh = pm->m * pm->K * cr_signed_integral(x, xh, X);
                if (Jh != 0.0) any_half = 1;
            }
        }
        Jhs[pm->lub_index] = Jh;
        if (!pending) {
            r->J_half = Jh;
            r->has_n_half = 1.0;
            r->n_half[0] = kin[k].n[0];
            r->n_half[1] = kin[k].n[1];
            r->n_half[2] = kin[k].n[2];
        }
    }
    if (!any_half) return;
    if (!run->coupled) {
        for (k = 0; k < run->n_pairs; k++)
            if (run->pair[k].lub_index >= 0) lags[k] = Jhs[run->pair[k].lub_index] / run->pair[k].m;
    } else if (run->head_on_valid) { /* lag = A J_half with the constant inverse-mass matrix */
        int nl = run->n_lub;
        for (k = 0; k < run->n_pairs; k++) {
            int a = run->pair[k].lub_index, b;
            double s = 0.0;
            if (a < 0) continue;
            for (b = 0; b < nl; b++) s += run->head_on_A[a * nl + b] * Jhs[b];
            lags[k] = s;
        }
    } else {
        double du[CR_MAX_BODIES][3], J[CR_MAX_PAIRS];
        for (k = 0; k < run->n_pairs; k++) J[k] = run->pair[k].lub_index < 0 ? 0.0 : Jhs[run->pair[k].lub_index];
        cr_body_velocity_changes(run, kin, J, du);
        for (k = 0; k < run->n_pairs; k++) {
            const cr_pair *pm = &run->pair[k];
            const double *n = kin[k].n, *di = du[pm->i], *dj = du[pm->j];
            lags[k] = -((di[0] - dj[0]) * n[0] + (di[1] - dj[1]) * n[1] + (di[2] - dj[2]) * n[2]);
        }
    }
}

/* ---------------------------------------------------------------- lubrication */
/* groups_sharing_bodies: union-find over the active pairs, in the Python list's order */
static int group_pairs(const cr_run *run, const int *act, int na, int groups[][CR_MAX_PAIRS], int *gsize) {
    int ng = 0, a;
    for (a = 0; a < na; a++) {
        int k = act[a], merged[CR_MAX_PAIRS], nm = 0, nw[CR_MAX_PAIRS], nn = 0, gi, t, keep;
        const cr_pair *pk = &run->pair[k];
        for (gi = 0; gi < ng; gi++) {
            int hit = 0;
            for (t = 0; t < gsize[gi] && !hit; t++) {
                const cr_pair *pq = &run->pair[groups[gi][t]];
                hit = pk->i == pq->i || pk->i == pq->j || pk->j == pq->i || pk->j == pq->j;
            }
            if (hit) merged[nm++] = gi;
        }
        nw[nn++] = k;
        for (t = 0; t < nm; t++) {
            int g2;
            for (g2 = 0; g2 < gsize[merged[t]]; g2++) nw[nn++] = groups[merged[t]][g2];
        }
        keep = 0;
        for (gi = 0; gi < ng; gi++) {
            int is_merged = 0;
            for (t = 0; t < nm; t++) is_merged |= merged[t] == gi;
            if (!is_merged) {
                if (keep != gi) {
                    memcpy(groups[keep], groups[gi], sizeof(groups[gi]));
                    gsize[keep] = gsize[gi];
                }
                keep++;
            }
        }
        ng = keep;
        /* sorted(new): insertion sort */
        for (t = 1; t < nn; t++) {
            int v = nw[t], s = t - 1;
            while (s >= 0 && nw[s] > v) {
                nw[s + 1] = nw[s];
                s--;
            }
            nw[s + 1] = v;
        }
        memcpy(groups[ng], nw, sizeof(int) * nn);
        gsize[ng++] = nn;
    }
    return ng;
}

/* StaggeredNormal._lubrication: adds to J, sets x_half_pending; 0 if a group of three or more
 * films shares spheres (the Python solve uses numpy there) */
static int lubrication(cr_run *run, const double *vstar, double dt, double *J, const int *is_rot) {
    const cr_kin *kin = run->kin;
    double hdt = 0.5 * dt, uu[CR_MAX_PAIRS], xss[CR_MAX_PAIRS];
    int act[CR_MAX_PAIRS], na = 0, k, groups[CR_MAX_PAIRS][CR_MAX_PAIRS], gsize[CR_MAX_PAIRS], ng, gi;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        cr_rt *r = &run->rt[k];
        double x, uk, xs, X = pm->x_max;
        if (pm->lub_index < 0) continue;
        if (is_rot[k]) {
            r->has_x_half_pending = 0.0;
            continue;
        }
        x = kin[k].x;
        uk = vstar[k] + r->lag;
        if (pm->bridge && r->F_c > 0.0) uk += r->F_c * dt / pm->m;
        xs = r->has_x_half != 0.0 ? r->x_half : x;
        if (x >= X && xs >= X && (uk <= 0.0 || x - uk * hdt >= X)) {
            r->has_x_half_pending = 1.0;
            r->x_half_pending = x - uk * hdt;
            continue;
        }
        uu[k] = uk;
        xss[k] = xs;
        act[na++] = k;
    }
    if (!na) return 1;
    if (run->coupled && na > 1) {
        ng = group_pairs(run, act, na, groups, gsize);
    } else {
        for (gi = 0; gi < na; gi++) {
            groups[gi][0] = act[gi];
            gsize[gi] = 1;
        }
        ng = na;
    }
    for (gi = 0; gi < ng; gi++) {
        if (gsize[gi] == 1) {
            const cr_pair *pm;
            double x, w, h;
            k = groups[gi][0];
            pm = &run->pair[k];
            x = kin[k].x;
            w = cr_staggered_speed(pm->K, pm->x_max, x, xss[k], uu[k], dt, 0.5);
            h = hdt;
            if (cr_step_overshoots(pm->K, pm->x_max, x, w, dt)) {
                w = cr_staggered_speed(pm->K, pm->x_max, x, xss[k], uu[k], dt, 1.0);
                h = dt;
            }
            J[k] += pm->m * pm->K * cr_signed_integral(x - w * h, xss[k], pm->x_max);
            run->rt[k].has_x_half_pending = 1.0;
            run->rt[k].x_half_pending = x - w * h;
        } else if (gsize[gi] == 2) {
            int p = groups[gi][0], q = groups[gi][1], mask = (1 << p) | (1 << q), c, found = -1;
            const cr_pair *P_ = &run->pair[p], *Q_ = &run->pair[q];
            double A[4], mK0, mK1, xp = kin[p].x, xq = kin[q].x, w[2], h, ep, eq;
            for (c = 0; c < run->n_cache; c++)
                if (run->cache_mask[c] == mask) found = c;
            if (found >= 0) {
                memcpy(A, run->cache_A[found], sizeof(A));
            } else {
                int ks[2] = {p, q};
                cr_coupling_matrix(run, kin, ks, 2, A);
                if (kin[p].n[1] == 0.0 && kin[p].n[2] == 0.0 && kin[q].n[1] == 0.0 && kin[q].n[2] == 0.0) {
                    if (run->n_cache >= CR_MAX_CACHE) return 0;
                    run->cache_mask[run->n_cache] = mask;
                    memcpy(run->cache_A[run->n_cache++], A, sizeof(A));
                }
            }
            mK0 = P_->m * P_->K;
            mK1 = Q_->m * Q_->K;
            cr_group2(mK0, mK1, P_->x_max, Q_->x_max, xp, xq, xss[p], xss[q], uu[p], uu[q], A[0], A[1], A[2], A[3],
                      dt, 0.5, w);
            h = hdt;
            if (cr_step_overshoots(P_->K, P_->x_max, xp, w[0], dt) || cr_step_overshoots(Q_->K, Q_->x_max, xq, w[1], dt)) {
                cr_group2(mK0, mK1, P_->x_max, Q_->x_max, xp, xq, xss[p], xss[q], uu[p], uu[q], A[0], A[1], A[2],
                          A[3], dt, 1.0, w);
                h = dt;
            }
            ep = xp - w[0] * h;
            eq = xq - w[1] * h;
            J[p] += mK0 * cr_signed_integral(ep, xss[p], P_->x_max);
            J[q] += mK1 * cr_signed_integral(eq, xss[q], Q_->x_max);
            run->rt[p].has_x_half_pending = 1.0;
            run->rt[p].x_half_pending = ep;
            run->rt[q].has_x_half_pending = 1.0;
            run->rt[q].x_half_pending = eq;
        } else {
            return 0;
        }
    }
    return 1;
}

/* StaggeredNormal._dry_impulses: velocity-Verlet kicks of the dry contacts, added to J */
static void dry_impulses(cr_run *run, double dt, double *J) {
    const cr_kin *kin = run->kin;
    double h_prev = 0.5 * run->dt_accepted, h_next = 0.5 * dt;
    double F0[CR_MAX_PAIRS], cc[CR_MAX_PAIRS], hm[CR_MAX_PAIRS], span[CR_MAX_PAIRS], ns[CR_MAX_PAIRS], xis[CR_MAX_PAIRS];
    double Fs[CR_MAX_PAIRS];
    int act[CR_MAX_PAIRS], na = 0, k, a;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        cr_rt *r = &run->rt[k];
        double x = kin[k].x, v = kin[k].v, xi = -x, xe;
        int was, on;
        if (pm->kind != CR_DRY) continue;
        was = r->dry_on != 0.0;
        on = r->contact != 0.0;
        if (!(was || on)) {
            r->dry_pending = xi > 0.0 ? r->dry_state : 0.0;
            r->dry_on_pending = 0.0;
            continue;
        }
        xe = xi > 0.0 ? xi : 1e-9 * pm->Ri;
        hm[na] = was ? h_prev : 0.0;
        F0[na] = cr_dry_force(pm, xe, v, r->dry_state, &ns[na]);
        cc[na] = hm[na] > 0.0 ? cr_dry_damping(pm, xe) : 0.0;
        span[na] = hm[na] + (on ? h_next : 0.0);
        xis[na] = xi;
        act[na++] = k;
    }
    if (!na) return;
    if (na == 2 && (cc[0] != 0.0 || cc[1] != 0.0)) {
        double A[4], m11, m12, m21, m22, det;
        cr_coupling_matrix(run, kin, act, 2, A);
        m11 = 1.0 + cc[0] * hm[0] * A[0];
        m12 = cc[0] * hm[0] * A[1];
        m21 = cc[1] * hm[1] * A[2];
        m22 = 1.0 + cc[1] * hm[1] * A[3];
        det = m11 * m22 - m12 * m21;
        Fs[0] = (m22 * F0[0] - m12 * F0[1]) / det;
        Fs[1] = (m11 * F0[1] - m21 * F0[0]) / det;
    } else {
        for (a = 0; a < na; a++) Fs[a] = F0[a] / (1.0 + cc[a] * hm[a] / run->pair[act[a]].m);
    }
    for (a = 0; a < na; a++) {
        cr_rt *r = &run->rt[act[a]];
        r->dry_pending = xis[a] > 0.0 ? ns[a] : 0.0;
        r->dry_on_pending = r->contact;
        J[act[a]] += Fs[a] * span[a];
    }
}

/* RotatingPairs._rotating: an engaged turning pair, not separated */
static int rotating(const cr_run *run, const cr_pair *pm, const cr_rt *r) {
    if (!(r->engaged != 0.0 && r->film != CR_SEPARATED)) return 0;
    return fabs(r->omega) * (r->x + pm->Ri + pm->Rj) > TURNING * run->v_ref;
}

int cr_forces(cr_run *run, double dt) {
    const cr_kin *kin = run->kin;
    double *out = run->forces, inv_dt, J[CR_MAX_PAIRS], *vstar = run->vstar;
    int k, is_rot[CR_MAX_PAIRS], any_dry = 0;
    memset(out, 0, sizeof(double) * 6 * run->n_bodies);
    run->dt_prev = dt;
    inv_dt = 1.0 / dt;
    run->n_rot = 0;
    for (k = 0; k < run->n_pairs; k++) {
        J[k] = run->hit ? run->imp[k] : 0.0;
        vstar[k] = kin[k].v;
        is_rot[k] = 0;
    }
    if (run->hit) { /* velocity change of each body from the rebound impulses, then v_n* of all pairs */
        double du[CR_MAX_BODIES][3];
        cr_body_velocity_changes(run, kin, run->imp, du);
        for (k = 0; k < run->n_pairs; k++) {
            const cr_pair *pm = &run->pair[k];
            const double *n = kin[k].n, *di = du[pm->i], *dj = du[pm->j];
            vstar[k] -= (dj[0] - di[0]) * n[0] + (dj[1] - di[1]) * n[1] + (dj[2] - di[2]) * n[2];
        }
    }
    for (k = 0; k < run->n_pairs; k++)
        if (run->pair[k].tangential && rotating(run, &run->pair[k], &run->rt[k])) {
            is_rot[k] = 1;
            run->rot[run->n_rot++] = k;
        }
    for (k = 0; k < run->n_pairs; k++) {
        run->rt[k].F_n = run->rt[k].F_t = run->rt[k].F_c = 0.0;
        if (run->pair[k].kind == CR_DRY) any_dry = 1;
    }
    if (run->bridged)
        for (k = 0; k < run->n_pairs; k++)
            if (run->pair[k].bridge)
                run->rt[k].F_c = run->rt[k].film != CR_SEPARATED ? cr_bridge_force(&run->pair[k], kin[k].x) : 0.0;
    if (run->n_lub && !lubrication(run, vstar, dt, J, is_rot)) return 0;
    if (any_dry) dry_impulses(run, dt, J);
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        cr_rt *r = &run->rt[k];
        const cr_kin *kn = &kin[k];
        double x = kn->x, F = J[k] * inv_dt;
        int bi = 6 * pm->i, bj = 6 * pm->j;
        r->F_n = F;
        if (pm->bridge) F -= r->F_c;
        r->Fn_prev = r->F_n;
        if (is_rot[k]) {
            r->F_n = r->Fn_prev = (run->hit ? run->imp[k] : 0.0) * inv_dt + pm->m * cr_film_rate(pm, x) * vstar[k];
            F = 0.0;
        }
        if (F != 0.0) {
            double ax = F * kn->n[0], ay = F * kn->n[1], az = F * kn->n[2];
            out[bi] -= ax;
            out[bi + 1] -= ay;
            out[bi + 2] -= az;
            out[bj] += ax;
            out[bj + 1] += ay;
            out[bj + 2] += az;
        }
        if (pm->tangential) cr_tangential_lubrication(pm, r, x, kn->n, kn->ut, dt, inv_dt, out, bi, bj);
    }
    return 1;
}

/* ---------------------------------------------------------------- the rotating frame */
void cr_after_step(cr_run *run) {
    int a;
    run->n_set = 0;
    for (a = 0; a < run->n_rot; a++) {
        int k = run->rot[a], c, crossed;
        const cr_pair *pm = &run->pair[k];
        cr_rt *r = &run->rt[k];
        int i = pm->i, j = pm->j, film = (int)r->film;
        const double *s0[4] = {run->st.pos[i], run->st.pos[j], run->st.vel[i], run->st.vel[j]};
        const double *s1[4] = {run->st1.pos[i], run->st1.pos[j], run->st1.vel[i], run->st1.vel[j]};
        double out[12], v1, g_mid, cross[14];
        cr_tp_step(pm, r, s0, s1, run->kin[k].x, run->kin[k].n, run->vstar[k], run->dt,
                   film == CR_REBOUND || film == CR_AGGLOMERATED, out, &v1, &g_mid, cross, &crossed);
        if (crossed) {
            r->has_cross_next = 1.0;
            memcpy(r->cross_next, cross, sizeof(cross));
            r->cross_next[13] = run->st.t + cross[13];
        }
        for (c = 0; c < 3; c++) {
            run->st1.pos[i][c] = out[c];
            run->st1.pos[j][c] = out[3 + c];
            run->st1.vel[i][c] = out[6 + c];
            run->st1.vel[j][c] = out[9 + c];
        }
        run->set_body[run->n_set++] = i;
        run->set_body[run->n_set++] = j;
        r->F_n = r->Fn_prev = pm->tp_m * (g_mid - (v1 - r->v_prev) / run->dt);
    }
}

/* PairPhysics' record of the state a pair is at, before its forces: the previous and the
 * current gap x (m), the approach speed v_n (m/s), its rate g (m/s^2, the measured change
 * of v_n over the last step dt_prev (s) plus the pair's own last force over its reduced
 * mass) and the smallest gap so far; with lags (the staggered half-step lags, m/s, or
 * NULL where none apply) the pair's lag is recorded and taken off its approach speed.
 * Returns the approach speed the step's physics sees (m/s).  One function for the loop's
 * coasted and full iterations and for the MuJoCo plugin. */
double cr_observe_pair(cr_run *run, int k, cr_kin *kn, const double *lags, double dt_prev) {
    const cr_pair *pm = &run->pair[k];
    cr_rt *r = &run->rt[k];
    double x = kn->x, v = kn->v;
    r->x_prev = r->x;
    r->x = x;
    r->v_n = v;
    if (r->has_v_prev != 0.0 && dt_prev > 0.0) r->g = (v - r->v_prev) / dt_prev + r->Fn_prev / pm->m;
    r->v_prev = v;
    r->has_v_prev = 1.0;
    if (lags) {
        double lag = lags[k];
        r->lag = lag;
        if (lag != 0.0) {
            v -= lag;
            r->v_n = v;
            kn->v = v;
        }
    }
    if (x < r->x_min) r->x_min = x;
    return v;
}

/* FilmStates' approach leg: the rebound gap x_reb (m) at the approach speed v (m/s), recorded
 * in the pair's runtime with the criterion that set it; 0 while the pair does not approach
 * (v <= 0), when nothing is recorded.  Shared by the loop and the MuJoCo plugin. */
double cr_approach_rebound_gap(cr_run *run, int k, double v) {
    cr_rt *r = &run->rt[k];
    int32_t crit;
    double x_reb;
    if (v <= 0.0) return 0.0;
    x_reb = cr_rebound_gap_of(run, k, v, &crit);
    r->x_reb = x_reb;
    r->crit = crit;
    return x_reb;
}
