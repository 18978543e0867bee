/* Pair-physics kernels of the compiled loop: each function restates one function of the
 * Python loop with the same arithmetic (docs/compiled-loop.md; tests/test_native_kernels.py
 * checks every one against its Python reference).  SI units throughout.  The step kernel
 * of phase 1 uses only the kinematics; the others are the pair physics that phase 2's film
 * path keeps (the exact-decay lubrication and the coupled decay of before wt-i9a's
 * staggered films are in the history of this file, commit b03c989).
 *
 *   cr_decay_impulse         runners/rig/lubrication.py decay_impulse
 *   cr_lub_integral          runners/rig/lubrication.py lub_integral / film_integral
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

/* Largest of x_gt (current v_n), x_r (if elastic) and x_b (m), with its criterion */
double cr_rebound_gap(const cr_pair *pm, double v_n, int32_t *crit) {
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
        double theta = 2.0 * (1.0 - pm->nu * pm->nu) / (CR_PI * pm->E);
        double x_r = pow(PI6 * theta * pm->mu * pow(pm->a, 1.5) * v / sqrt(2.0), 0.4);
        if (x_r > best) {
            best = x_r;
            *crit = CR_ELASTO;
        }
    }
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
        rt->has_slip = 0;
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
    if (rt->has_slip) { /* the drive of the slip over the last step: its change less our impulse */
        const double *us0 = rt->slip_us, *J0 = rt->slip_J;
        double W0 = rt->slip_W, h0 = rt->slip_h;
        double q = ct * dt * dt * (z > 1e-4 ? (expm1(-z) + z) / (z * z) : 0.5 - z / 6.0) / h0;
        double Dx = u_t[0] - us0[0] + W0 * J0[0], Dy = u_t[1] - us0[1] + W0 * J0[1], Dz = u_t[2] - us0[2] + W0 * J0[2];
        double Dn = Dx * n[0] + Dy * n[1] + Dz * n[2];
        Jx += q * (Dx - Dn * n[0]);
        Jy += q * (Dy - Dn * n[1]);
        Jz += q * (Dz - Dn * n[2]);
    }
    rt->has_slip = 1;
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
