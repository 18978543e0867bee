/* Pair-physics kernels of the compiled loop: each function restates one function of the
 * Python loop with the same arithmetic (docs/compiled-loop.md; tests/test_native_kernels.py
 * checks every one against its Python reference).  SI units throughout.
 *
 *   cr_decay_impulse         runners/rig/lubrication.py decay_impulse
 *   cr_lub_integral          runners/rig/lubrication.py lub_integral / film_integral
 *   cr_signed_integral       runners/rig/lubrication.py signed_integral
 *   cr_staggered_speed       runners/rig/lubrication.py staggered_speed
 *   cr_step_overshoots       runners/rig/lubrication.py step_overshoots
 *   cr_group2                runners/rig/lubrication.py _group2
 *   cr_coupling_matrix       runners/rig/lubrication.py coupling_matrix
 *   cr_dry_damping           forces/dry.py DryLaw.damping
 *   cr_release_overlap       forces/dry.py DryLaw.release_overlap
 *   cr_film_rate             runners/rig/rotating_frame.py film_rate
 *   cr_bridge_force          runners/rig/capillary.py bridge_force (forces/capillary.py
 *                            bridge_force_scalar)
 *   cr_dry_force             forces/dry.py DryLaw.force of the seven laws
 *   cr_rebound_gap           runners/rig/film.py rebound_gap
 *   cr_lub_stops             runners/rig/film.py FilmStates._lub_stops
 *   cr_tangential_lubrication runners/rig/tangential.py tangential_lubrication
 *   cr_kinematics            runners/rig/pair_physics.py PairPhysics.kinematics
 */
#include <math.h>
#include <string.h>

#include "cradle.h"

#define PI6 (6.0 * CR_PI)
#define P_ATM 101325.0

/* I(x1, x2; X) = ln(x2/x1) - 2 (x2 - x1)/X + (x2^2 - x1^2)/(2 X^2) (docs/physics.md section 4) */
double cr_lub_integral(double x1, double x2, double X) {
    return log(x2 / x1) - 2.0 * (x2 - x1) / X + (x2 * x2 - x1 * x1) / (2.0 * X * X);
}

/* I over the part of [x1, x2] inside the film (x < X); 0 if none */
double cr_film_integral(double x1, double x2, double X) {
    if (x2 > X) x2 = X;
    if (x1 >= x2) return 0.0;
    return cr_lub_integral(x1, x2, X);
}

/* m v (1 - exp(-c dt/m)) (N s): the exact decay of v under the resistance c over dt */
double cr_decay_impulse(double c, double v, double m, double dt) {
    return -m * v * expm1(-c * dt / m);
}

/* Capillary attraction F_c (N, positive pulls together), Mikami regression, zero beyond rupture */
double cr_bridge_force(const cr_pair *pm, double x) {
    double a = pm->a, V = pm->volume_star, phi = pm->contact_angle, lnv, A, B, C, e, prefactor;
    if (x > pm->x_rupture) return 0.0;
    if (x > 2.0 * a * pow(V, 1.0 / 3.0)) return 0.0;
    lnv = log(V);
    A = -1.1 * pow(V, -0.53);
    B = (-0.34 * lnv - 0.96) * phi * phi - 0.019 * lnv + 0.48;
    C = 0.0042 * lnv + 0.078;
    e = exp(A * (x > 0.0 ? x : 0.0) / (2.0 * a) + B);
    prefactor = pm->published_capillary ? 4.0 * CR_PI * a * pm->sigma : 2.0 * CR_PI * a * pm->sigma;
    return prefactor * (e + C);
}

/* The dry laws' force (N, repulsive positive) at overlap xi > 0 and rate dxi; *new_state
 * gets the law's new xi_max (history laws) or 0.  lp: layout.py DRY_PARAMS order. */
double cr_dry_force(const cr_pair *pm, double xi, double dxi, double state, double *new_state) {
    const double *p = pm->lp;
    double xm = state;
    *new_state = 0.0;
    if (xi <= 0.0) return 0.0;
    switch (pm->law) {
    case CR_HERTZ: /* k */
        return p[0] * xi * sqrt(xi);
    case CR_LSD: /* kn, gamma */
        return p[0] * xi + p[1] * dxi;
    case CR_KK: { /* k, gamma2 */
        double s = sqrt(xi);
        return s * (p[0] * xi + p[1] * dxi);
    }
    case CR_LH: /* k, gamma */
        return p[0] * xi * sqrt(xi) + p[1] * dxi;
    case CR_WBCE: /* kL, kU */
    case CR_WBVE: { /* kL, S */
        double kL = p[0], kU, F;
        if (xi >= xm) {
            *new_state = xi;
            return kL * xi;
        }
        kU = pm->law == CR_WBCE ? p[1] : kL + p[1] * kL * xm;
        F = kU * (xi - xm) + kL * xm;
        *new_state = xm;
        return F > 0.0 ? F : 0.0;
    }
    case CR_THORNTON: { /* k, xi_y, F_y, k_p */
        double k = p[0], xi_y = p[1], F_y = p[2], k_p = p[3], Fm, xp, d;
        if (xi >= xm) {
            *new_state = xi;
            if (xi <= xi_y) return k * xi * sqrt(xi);
            return F_y + k_p * (xi - xi_y);
        }
        *new_state = xm;
        if (xm <= xi_y) return k * xi * sqrt(xi);
        Fm = xm <= xi_y ? k * xm * sqrt(xm) : F_y + k_p * (xm - xi_y);
        xp = xm - pow(Fm / k, 2.0 / 3.0);
        d = xi - xp;
        return d > 0.0 ? k * d * sqrt(d) : 0.0;
    }
    }
    return 0.0;
}

/* Largest of x_gt (current v_n), x_r (if elastic) and x_b (m), with its criterion;
 * el = PI6 theta mu a^1.5, the speed-independent factor of x_r (film.rebound_gap) */
static double rebound_gap_el(const cr_pair *pm, double el, double v_n, int32_t *crit) {
    double v = v_n > 0.0 ? v_n : 0.0, q = 3.0 * pm->mu * pm->a * v, dp = pm->p_gt - P_ATM, x_gt, best;
    if (pm->x_gt_exact) {
        double X2 = pm->x_max * pm->x_max;
        x_gt = q > 0.0 ? sqrt(q * X2 / (dp * X2 + q)) : 0.0;
    } else {
        x_gt = sqrt(q / dp);
    }
    best = pm->x_b;
    *crit = CR_ROUGHNESS;
    if (x_gt > best) {
        best = x_gt;
        *crit = CR_GLASS;
    }
    if (pm->elastic) {
        double x_r = pow(el * v / sqrt(2.0), 0.4);
        if (x_r > best) {
            best = x_r;
            *crit = CR_ELASTO;
        }
    }
    return best;
}

/* The elastic factor of x_r: PI6 theta mu a^1.5 with theta = 2 (1 - nu^2)/(pi E), the
 * product left-associative as in film.rebound_gap, so the bits are the same */
static double elastic_factor(const cr_pair *pm) {
    double theta = 2.0 * (1.0 - pm->nu * pm->nu) / (CR_PI * pm->E);
    return PI6 * theta * pm->mu * pow(pm->a, 1.5);
}

double cr_rebound_gap(const cr_pair *pm, double v_n, int32_t *crit) {
    return rebound_gap_el(pm, pm->elastic ? elastic_factor(pm) : 0.0, v_n, crit);
}

/* cr_rebound_gap of pair k of a run, remembered for the last speed (film.rebound_gap_of),
 * with the elastic factor computed once per run */
double cr_rebound_gap_of(cr_run *run, int k, double v_n, int32_t *crit) {
    double best;
    if (!run->rg_init) {
        int p;
        for (p = 0; p < run->n_pairs; p++) {
            run->rg_has[p] = 0;
            if (run->pair[p].elastic) run->rg_el[p] = elastic_factor(&run->pair[p]);
        }
        run->rg_init = 1;
    }
    if (run->rg_has[k] && run->rg_v[k] == v_n) {
        *crit = run->rg_crit[k];
        return run->rg_x[k];
    }
    best = rebound_gap_el(&run->pair[k], run->pair[k].elastic ? run->rg_el[k] : 0.0, v_n, crit);
    run->rg_has[k] = 1;
    run->rg_v[k] = v_n;
    run->rg_x[k] = best;
    run->rg_crit[k] = *crit;
    return best;
}

/* Would lubrication alone stop the pair before it gets to x_target (approach), or out to
 * min(x_f, x_max) (rebound: has_target 0)? */
int cr_lub_stops(const cr_pair *pm, double x, double speed, int has_target, double x_target) {
    double lo, hi;
    if (x <= 0.0 || x >= pm->x_max) return !has_target && x < pm->x_f && speed <= 0.0;
    if (!has_target) {
        lo = x;
        hi = pm->x_f < pm->x_max ? pm->x_f : pm->x_max;
    } else {
        lo = x_target;
        hi = x;
    }
    if (lo >= hi) return 0;
    return speed < pm->K * cr_lub_integral(lo, hi, pm->x_max);
}

/* Tangential lubrication of one pair over dt, added to the flat force list out (forces at
 * bi/bj, torques at +3): the exact decay of the mid-plane slip under c_t with the drive D
 * measured over the last step (rt->slip); sets rt->F_t, rt->Ft_i and the slip record */
void cr_tangential_lubrication(const cr_pair *pm, cr_rt *rt, double x, const double n[3], const double u_t[3],
                               double dt, double inv_dt, double *out, int bi, int bj) {
    double xl, ct, Ri, Rj, li, lj, Wt, z, e1, Jx, Jy, Jz, Fx, Fy, Fz, cx, cy, cz;
    if (x >= pm->x_tangential) {
        rt->has_slip = 0.0;
        rt->Ft_i[0] = rt->Ft_i[1] = rt->Ft_i[2] = 0.0;
        return;
    }
    xl = pm->tangential_frozen ? pm->x0 : (x > 1e-3 * pm->x_b ? x : 1e-3 * pm->x_b);
    ct = 2.0 * CR_PI * pm->mu * pm->a * log(2.0 * pm->a / xl);
    Ri = pm->Ri;
    Rj = pm->Rj;
    li = Ri + 0.5 * x;
    lj = Rj + 0.5 * x;
    Wt = (Ri + Rj) / (Ri + Rj + x) * (pm->inv_mass_sum + li * li / pm->Ii + lj * lj / pm->Ij);
    z = ct * Wt * dt;
    e1 = -expm1(-z) / Wt;
    Jx = e1 * u_t[0];
    Jy = e1 * u_t[1];
    Jz = e1 * u_t[2];
    if (rt->has_slip != 0.0) { /* the drive of the slip over the last step: its change less our impulse */
        const double *us0 = rt->slip_us, *J0 = rt->slip_J;
        double W0 = rt->slip_W, h0 = rt->slip_h;
        double q = ct * dt * dt * (z > 1e-4 ? (expm1(-z) + z) / (z * z) : 0.5 - z / 6.0) / h0;
        double Dx = u_t[0] - us0[0] + W0 * J0[0], Dy = u_t[1] - us0[1] + W0 * J0[1], Dz = u_t[2] - us0[2] + W0 * J0[2];
        double Dn = Dx * n[0] + Dy * n[1] + Dz * n[2];
        Jx += q * (Dx - Dn * n[0]);
        Jy += q * (Dy - Dn * n[1]);
        Jz += q * (Dz - Dn * n[2]);
    }
    rt->has_slip = 1.0;
    rt->slip_us[0] = u_t[0];
    rt->slip_us[1] = u_t[1];
    rt->slip_us[2] = u_t[2];
    rt->slip_J[0] = Jx;
    rt->slip_J[1] = Jy;
    rt->slip_J[2] = Jz;
    rt->slip_W = Wt;
    rt->slip_h = dt;
    Fx = Jx * inv_dt;
    Fy = Jy * inv_dt;
    Fz = Jz * inv_dt;
    rt->F_t = sqrt(Fx * Fx + Fy * Fy + Fz * Fz);
    out[bi] += Fx;
    out[bi + 1] += Fy;
    out[bi + 2] += Fz;
    out[bj] -= Fx;
    out[bj + 1] -= Fy;
    out[bj + 2] -= Fz;
    cx = n[1] * Fz - n[2] * Fy;
    cy = n[2] * Fx - n[0] * Fz;
    cz = n[0] * Fy - n[1] * Fx;
    out[bi + 3] += li * cx;
    out[bi + 4] += li * cy;
    out[bi + 5] += li * cz;
    out[bj + 3] += lj * cx;
    out[bj + 4] += lj * cy;
    out[bj + 5] += lj * cz;
    rt->Ft_i[0] = Fx;
    rt->Ft_i[1] = Fy;
    rt->Ft_i[2] = Fz;
}

/* [(x, n, v_n, u_t)] per pair from a state (u_t only for tangential pairs, else 0) */
void cr_kinematics(const cr_run *run, const cr_state *st, cr_kin *kin) {
    int k;
    for (k = 0; k < run->n_pairs; k++) {
        const cr_pair *pm = &run->pair[k];
        const double *ri = st->pos[pm->i], *rj = st->pos[pm->j], *ui = st->vel[pm->i], *uj = st->vel[pm->j];
        double dx = rj[0] - ri[0], dy = rj[1] - ri[1], dz = rj[2] - ri[2];
        double dist = sqrt(dx * dx + dy * dy + dz * dz);
        double nx = dx / dist, ny = dy / dist, nz = dz / dist;
        cr_kin *kn = &kin[k];
        kn->v = -((uj[0] - ui[0]) * nx + (uj[1] - ui[1]) * ny + (uj[2] - ui[2]) * nz);
        if (pm->tangential) {
            const double *wi = st->ang[pm->i], *wj = st->ang[pm->j];
            double half = 0.5 * (dist - pm->Ri - pm->Rj), li = pm->Ri + half, lj = pm->Rj + half;
            double sx = li * wi[0] + lj * wj[0], sy = li * wi[1] + lj * wj[1], sz = li * wi[2] + lj * wj[2];
            double gx = (uj[0] - ui[0]) - (sy * nz - sz * ny);
            double gy = (uj[1] - ui[1]) - (sz * nx - sx * nz);
            double gz = (uj[2] - ui[2]) - (sx * ny - sy * nx);
            double gn = gx * nx + gy * ny + gz * nz, kap = (pm->Ri + pm->Rj) / dist;
            kn->ut[0] = kap * (gx - gn * nx);
            kn->ut[1] = kap * (gy - gn * ny);
            kn->ut[2] = kap * (gz - gn * nz);
        } else {
            kn->ut[0] = kn->ut[1] = kn->ut[2] = 0.0;
        }
        kn->x = dist - pm->Ri - pm->Rj;
        kn->n[0] = nx;
        kn->n[1] = ny;
        kn->n[2] = nz;
    }
}

/* F(b) - F(a), F the antiderivative of (1 - x/X)^2/x held constant beyond X (log1p form) */
double cr_signed_integral(double a, double b, double X) {
    double d;
    if (a >= X) a = X;
    if (b >= X) b = X;
    d = b - a;
    if (d == 0.0) return 0.0;
    return log1p(d / a) - 2.0 * d / X + d * (a + b) / (2.0 * X * X);
}

/* The half-step speed w of one pair: w = u - K [F(xs) - F(x - h w dt)] (safeguarded Newton) */
double cr_staggered_speed(double K, double X, double x, double xs, double u, double dt, double h) {
    double hdt = h * dt, xs_c = xs < X ? xs : X, X2 = 2.0 * X * X, wmax = x / hdt, lo = -INFINITY, hi = wmax;
    double xc = x < X ? x : X, d0 = xs_c - xc, w0, xm, w, tol;
    int it;
    w0 = d0 != 0.0 ? u - K * (log1p(d0 / xc) - 2.0 * d0 / X + d0 * (xs_c + xc) / X2) : u;
    xm = x - 0.5 * w0 * hdt;
    if (0.0 < xm && xm < X) {
        double f = 1.0 - xm / X;
        w = w0 / (1.0 + K * hdt * f * f / xm);
    } else {
        w = w0;
    }
    if (!(w < wmax)) w = w0 < wmax ? 0.5 * ((0.0 > w0 ? 0.0 : w0) + wmax) : 0.5 * wmax;
    tol = 1e-13 * (fabs(u) + fabs(w0) + 1e-300);
    for (it = 0; it < 100; it++) {
        double xe = x - w * hdt, xe_c, d, r, w_new;
        if (xe <= 0.0) {
            hi = w;
            w = lo > -INFINITY ? 0.5 * (lo + hi) : hi - 1.0 - fabs(hi);
            continue;
        }
        xe_c = xe < X ? xe : X;
        d = xs_c - xe_c;
        r = w - u + (d != 0.0 ? K * (log1p(d / xe_c) - 2.0 * d / X + d * (xs_c + xe_c) / X2) : 0.0);
        if (r > 0.0) {
            hi = w;
            if (w - r > lo) lo = w - r;
        } else if (r < 0.0) {
            lo = w;
        } else {
            return w;
        }
        if (xe < X) {
            double f = 1.0 - xe / X;
            w_new = w - r / (1.0 + K * hdt * f * f / xe);
        } else {
            w_new = w - r;
        }
        if (!(lo <= w_new && w_new <= hi)) w_new = 0.5 * (lo + hi);
        if (fabs(w_new - w) <= tol) return w_new;
        w = w_new;
    }
    return w;
}

/* Would the staggered step carry the pair past the point where its lubrication stops it? */
int cr_step_overshoots(double K, double X, double x, double w, double dt) {
    double x1 = x - w * dt, v1;
    if (x1 <= 0.0) return 1;
    if (w == 0.0) return 0;
    v1 = w - K * cr_signed_integral(x1, x - 0.5 * w * dt, X);
    return v1 * w < 0.0;
}

/* staggered_group for two pairs (Newton on the 2x2 residual, damped): w[0], w[1] */
void cr_group2(double mK0, double mK1, double X0, double X1, double x0, double x1, double xs0, double xs1,
               double u0, double u1, double a00, double a01, double a10, double a11, double dt, double h,
               double *w) {
    double hdt = h * dt, w0, w1, c0, c1, Y0, Y1, tol;
    int it;
    w0 = cr_staggered_speed(mK0 * a00, X0, x0, xs0, u0, dt, h);
    w1 = cr_staggered_speed(mK1 * a11, X1, x1, xs1, u1, dt, h);
    c0 = xs0 < X0 ? xs0 : X0;
    c1 = xs1 < X1 ? xs1 : X1;
    Y0 = 2.0 * X0 * X0;
    Y1 = 2.0 * X1 * X1;
    tol = 1e-13 * (fabs(u0) + fabs(u1) + fabs(w0) + fabs(w1) + 1e-300);
    for (it = 0; it < 100; it++) {
        double e0 = x0 - w0 * hdt, e1 = x1 - w1 * hdt, q0, q1, d0, d1, J0, J1, r0, r1, D0, D1;
        double j11, j12, j21, j22, det, s0, s1, lam;
        q0 = e0 < X0 ? e0 : X0;
        q1 = e1 < X1 ? e1 : X1;
        d0 = c0 - q0;
        d1 = c1 - q1;
        J0 = d0 != 0.0 ? mK0 * (log1p(d0 / q0) - 2.0 * d0 / X0 + d0 * (c0 + q0) / Y0) : 0.0;
        J1 = d1 != 0.0 ? mK1 * (log1p(d1 / q1) - 2.0 * d1 / X1 + d1 * (c1 + q1) / Y1) : 0.0;
        r0 = w0 - u0 + a00 * J0 + a01 * J1;
        r1 = w1 - u1 + a10 * J0 + a11 * J1;
        if (e0 < X0) {
            double f = 1.0 - e0 / X0;
            D0 = mK0 * hdt * f * f / e0;
        } else {
            D0 = 0.0;
        }
        if (e1 < X1) {
            double f = 1.0 - e1 / X1;
            D1 = mK1 * hdt * f * f / e1;
        } else {
            D1 = 0.0;
        }
        j11 = 1.0 + a00 * D0;
        j12 = a01 * D1;
        j21 = a10 * D0;
        j22 = 1.0 + a11 * D1;
        det = j11 * j22 - j12 * j21;
        s0 = -(j22 * r0 - j12 * r1) / det;
        s1 = -(-j21 * r0 + j11 * r1) / det;
        lam = 1.0;
        while (x0 - (w0 + lam * s0) * hdt <= 0.0 || x1 - (w1 + lam * s1) * hdt <= 0.0) lam *= 0.5;
        w0 += lam * s0;
        w1 += lam * s1;
        if ((fabs(s0) + fabs(s1)) * lam <= tol) break;
    }
    w[0] = w0;
    w[1] = w1;
}

/* A_pq = sum over shared bodies of (G_pb . G_qb)/M_b for the pairs ks[0..P) (A[a * P + b]) */
void cr_coupling_matrix(const cr_run *run, const cr_kin *kin, const int *ks, int P, double *A) {
    int a, b;
    for (a = 0; a < P; a++) {
        const cr_pair *pp = &run->pair[ks[a]];
        const double *npv = kin[ks[a]].n;
        for (b = 0; b < P; b++) {
            const cr_pair *pq = &run->pair[ks[b]];
            const double *nq = kin[ks[b]].n;
            int body[2] = {pp->i, pp->j}, body2[2] = {pq->i, pq->j}, u, w;
            double sp[2] = {1.0, -1.0}, Mp[2] = {pp->Mi, pp->Mj}, sq[2] = {1.0, -1.0}, s = 0.0;
            for (u = 0; u < 2; u++)
                for (w = 0; w < 2; w++)
                    if (body[u] == body2[w]) s += sp[u] * sq[w] / Mp[u];
            A[a * P + b] = s * (npv[0] * nq[0] + npv[1] * nq[1] + npv[2] * nq[2]);
        }
    }
}

/* dF/d(dxi) of the dry laws (N s/m) */
double cr_dry_damping(const cr_pair *pm, double xi) {
    switch (pm->law) {
    case CR_LSD:
    case CR_LH:
        return pm->lp[1];
    case CR_KK:
        return xi > 0.0 ? pm->lp[1] * sqrt(xi) : 0.0;
    }
    return 0.0;
}

/* The overlap below which the unloading force is zero (m): 0, xi0 (Walton-Braun), xi_p (Thornton) */
double cr_release_overlap(const cr_pair *pm, double xm) {
    const double *p = pm->lp;
    if (pm->law == CR_WBCE || pm->law == CR_WBVE) {
        double kU;
        if (xm <= 0.0) return 0.0;
        kU = pm->law == CR_WBCE ? p[1] : p[0] + p[1] * p[0] * xm;
        return xm * (1.0 - p[0] / kU);
    }
    if (pm->law == CR_THORNTON) {
        double k = p[0], xi_y = p[1], F_y = p[2], k_p = p[3], Fm;
        if (!(xm > 0.0)) return 0.0;
        if (xm <= xi_y) return 0.0;
        Fm = F_y + k_p * (xm - xi_y);
        return xm - pow(Fm / k, 2.0 / 3.0);
    }
    return 0.0;
}

/* k(x) = K (1 - x/x_max)^2/x (1/s), zero outside the film */
double cr_film_rate(const cr_pair *pm, double x) {
    double X = pm->x_max, f;
    if (x >= X || !pm->lubrication) return 0.0;
    if (x <= 0.0) return INFINITY;
    f = 1.0 - x / X;
    return pm->K * f * f / x;
}
