/* The rotating-frame step of a turning pair (issue 12 phase 2; docs/compiled-loop.md):
 * runners/rig/rotating_frame.py TurningPair restated expression by expression (the pair's
 * constants tp_* are TurningPair's, computed in Python by layout.pack_pair).  After each
 * engine step of an engaged turning pair, its radial motion and turn are advanced in the
 * rotating pair frame (exponential midpoint; speed-first where the film is stiff at the
 * step's end) and its two bodies put back on the arc about their centre of mass
 * (docs/physics.md sections 6 and 9.4; Donahue 2011 ch. 5.4, eqs 5.9-5.12).
 *
 *   rate, closing, advance_frozen   TurningPair.rate, .closing, _advance
 *   gap_from_film_integral          rotating_frame.gap_from_film_integral
 *   cr_tp_advance, speed_first      TurningPair.advance, ._speed_first
 *   crossing, on_arc, cr_tp_step    TurningPair.crossing, .on_arc, .step
 */
#include <math.h>

#include "cradle.h"

#define STIFF_END 3.0          /* rotating_frame.STIFF_END */
#define IDENTITY_MISMATCH 0.25 /* rotating_frame.IDENTITY_MISMATCH */

/* k(x) (1/s) */
static double rate(const cr_pair *p, double x) {
    double X = p->tp_X, f;
    if (x >= X) return 0.0;
    if (x <= 0.0) return INFINITY;
    f = 1.0 - x / X;
    return p->tp_K * f * f / x;
}

/* g (m/s^2, + closes the gap): bridge, centrifugal |L|^2/(m^2 d^3), external a_n */
static double closing(const cr_pair *p, double x, double L2, double a_n) {
    double d = x + p->tp_Rs, m = p->tp_m, g = -L2 / (m * m * d * d * d) - a_n;
    if (p->tp_bridge && x <= p->tp_x_rup) g += p->tp_bpref * (exp(p->tp_bA * (x > 0.0 ? x : 0.0) + p->tp_bB) + p->tp_bC);
    return g;
}

/* gap and speed after h under dv/dt = -k v + g, dx/dt = -v with k, g frozen (_advance) */
static void advance_frozen(double x, double v, double k, double g, double h, double *xo, double *vo) {
    double z = k * h, p1, p2, r;
    if (z < 1e-4) {
        p1 = 1.0 - 0.5 * z;
        p2 = 0.5 - z / 6.0;
    } else {
        double e = expm1(-z);
        p1 = -e / z;
        p2 = (e + z) / (z * z);
    }
    r = g - k * v;
    *xo = x - (h * v + h * h * p2 * r);
    *vo = v + h * p1 * r;
}

/* the gap x1 with S(x0 -> x1) = S; 0 (none) at or beyond the film's end */
static int gap_from_film_integral(double x0, double S, double X, double *x1) {
    double c, u, x;
    int it;
    if (x0 > X) x0 = X;
    c = log(x0) - 2.0 * x0 / X + 0.5 * pow(x0 / X, 2.0) - S;
    if (c >= -1.5 + log(X)) return 0;
    u = c;
    for (it = 0; it < 100; it++) {
        double q, f, d, du;
        x = exp(u);
        q = 1.0 - x / X;
        f = u - 2.0 * x / X + 0.5 * pow(x / X, 2.0) - c;
        d = q * q;
        if (f >= 0.0 || d <= 0.0) break;
        du = -f / d;
        u += du;
        if (du <= 1e-15 * (1.0 + fabs(u))) break;
    }
    x = exp(u);
    if (!(x < X)) return 0;
    *x1 = x;
    return 1;
}

/* TurningPair._speed_first: 1 with (x1, v1, gm), 0 for None */
static int speed_first(const cr_pair *p, double x0, double v0, double x1, double L2_0, double L2_m, double a_n,
                       double h, double *out3) {
    double K = p->tp_K, X = p->tp_X, zs = rate(p, x1) * h, gm = 0.0, v1 = v0;
    int it;
    for (it = 0; it < 12; it++) {
        double lag = zs > 1e-4 ? 1.0 / zs + exp(-zs) / expm1(-zs) : 0.5 - zs / 12.0;
        double xs = x1 + (x0 - x1) * lag, zs_new = rate(p, xs) * h;
        double L2s = L2_0 + 2.0 * (1.0 - lag) * (L2_m - L2_0), e = expm1(-zs_new), xb = 0.5 * (x0 + x1), p1, x_new;
        int done;
        p1 = zs_new < 1e-4 ? 1.0 - 0.5 * zs_new : -e / zs_new;
        v1 = v0 * exp(-rate(p, xb) * h) + h * p1 * closing(p, xs, L2s, a_n);
        gm = closing(p, xb, L2_m, a_n);
        if (!gap_from_film_integral(x0, (v0 + h * gm - v1) / K, X, &x_new)) return 0;
        done = fabs(x_new - x1) <= 1e-12 * x_new && fabs(zs_new - zs) <= 1e-9 * zs_new;
        x1 = x_new;
        zs = zs_new;
        if (done) break;
    }
    out3[0] = x1;
    out3[1] = v1;
    out3[2] = gm;
    return 1;
}

/* TurningPair.advance: out4 = (x1, v1, turn, g at the midpoint) */
void cr_tp_advance(const cr_pair *p, double x0, double v0, double L2_0, double L2_m, double a_n, double h,
                   double *out4) {
    double xm, vm, gm, x1, v1, K = p->tp_K, X = p->tp_X;
    advance_frozen(x0, v0, rate(p, x0), closing(p, x0, L2_0, a_n), 0.5 * h, &xm, &vm);
    if (xm <= 0.0) xm = 0.5 * x0;
    gm = closing(p, xm, L2_m, a_n);
    advance_frozen(x0, v0, rate(p, xm), gm, h, &x1, &v1);
    if (K != 0.0 && (x1 < X || x0 < X)) {
        double v_id;
        int stiff;
        if (x1 > 0.0) {
            double scale;
            if (x1 < x0)
                v_id = v0 + h * gm - K * cr_film_integral(x1, x0, X);
            else
                v_id = v0 + h * gm + K * cr_film_integral(x0, x1, X);
            scale = fabs(v0) > fabs(v1) ? fabs(v0) : fabs(v1);
            stiff = rate(p, x1) * h > STIFF_END || fabs(v_id - v1) > IDENTITY_MISMATCH * scale;
        } else {
            v_id = v1;
            stiff = 1;
        }
        {
            double out3[3];
            if (stiff && speed_first(p, x0, v0, x1 > 0.0 ? x1 : xm, L2_0, L2_m, a_n, h, out3)) {
                x1 = out3[0];
                v1 = out3[1];
                gm = out3[2];
            } else {
                v1 = v_id;
            }
        }
    }
    out4[0] = x1;
    out4[1] = v1;
    out4[2] = h * sqrt(L2_m) / (p->tp_m * (p->tp_Rs + x0) * (p->tp_Rs + x1));
    out4[3] = gm;
}

/* |L0 + f (L1 - L0)|^2 */
static double norm2_mid(const double L0[3], const double L1[3], double f) {
    double x = L0[0] + f * (L1[0] - L0[0]), y = L0[1] + f * (L1[1] - L0[1]), z = L0[2] + f * (L1[2] - L0[2]);
    return x * x + y * y + z * z;
}

/* m r x w */
static void cross_m(const double r[3], const double w[3], double m, double out[3]) {
    out[0] = m * (r[1] * w[2] - r[2] * w[1]);
    out[1] = m * (r[2] * w[0] - r[0] * w[2]);
    out[2] = m * (r[0] * w[1] - r[1] * w[0]);
}

/* TurningPair.crossing: (tau, v_n, turn) at the crossing of x_f */
static void crossing(const cr_pair *p, double x0, double v0, const double L0[3], const double L1[3], double a_n,
                     double h, double *out3) {
    double target = p->tp_x_f, L2_0 = L0[0] * L0[0] + L0[1] * L0[1] + L0[2] * L0[2], lo = 0.0, hi = h;
    double f_lo = x0 - target, f_hi, tau, out[4];
    int it;
    cr_tp_advance(p, x0, v0, L2_0, norm2_mid(L0, L1, 0.5), a_n, h, out);
    f_hi = out[0] - target;
    if (f_hi <= 0.0) {
        out3[0] = h;
        out3[1] = out[1];
        out3[2] = out[2];
        return;
    }
    tau = h;
    for (it = 0; it < 60; it++) {
        double t_new = lo + (hi - lo) * f_lo / (f_lo - f_hi), r;
        tau = lo < t_new && t_new < hi ? t_new : 0.5 * (lo + hi);
        cr_tp_advance(p, x0, v0, L2_0, norm2_mid(L0, L1, 0.5 * tau / h), a_n, tau, out);
        r = out[0] - target;
        if (fabs(r) <= 1e-12 * target || hi - lo <= 1e-15 * h) break;
        if (r > 0.0) {
            hi = tau;
            f_hi = r;
        } else {
            lo = tau;
            f_lo = r;
        }
    }
    out3[0] = tau;
    out3[1] = out[1];
    out3[2] = out[2];
}

/* TurningPair.on_arc: n0 turned by turn about L; w = -v_n n + (L x n)/(m d), r = d n */
static void on_arc(const cr_pair *p, const double n0[3], const double L[3], double x, double v_n, double turn,
                   double n[3], double w[3], double r[3]) {
    double Ln = sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2]), d, q;
    if (Ln > 0.0) {
        double ex = L[0] / Ln, ey = L[1] / Ln, ez = L[2] / Ln, pr = n0[0] * ex + n0[1] * ey + n0[2] * ez;
        double nx = n0[0] - pr * ex, ny = n0[1] - pr * ey, nz = n0[2] - pr * ez, qq, c, s, tx, ty, tz;
        qq = 1.0 / sqrt(nx * nx + ny * ny + nz * nz);
        nx = nx * qq;
        ny = ny * qq;
        nz = nz * qq;
        c = cos(turn);
        s = sin(turn);
        tx = ey * nz - ez * ny;
        ty = ez * nx - ex * nz;
        tz = ex * ny - ey * nx;
        n[0] = c * nx + s * tx;
        n[1] = c * ny + s * ty;
        n[2] = c * nz + s * tz;
    } else {
        n[0] = n0[0];
        n[1] = n0[1];
        n[2] = n0[2];
    }
    d = p->tp_Rs + x;
    q = 1.0 / (p->tp_m * d);
    w[0] = -v_n * n[0] + q * (L[1] * n[2] - L[2] * n[1]);
    w[1] = -v_n * n[1] + q * (L[2] * n[0] - L[0] * n[2]);
    w[2] = -v_n * n[2] + q * (L[0] * n[1] - L[1] * n[0]);
    r[0] = d * n[0];
    r[1] = d * n[1];
    r[2] = d * n[2];
}

/* TurningPair.step: s0, s1 = (p_i, p_j, u_i, u_j) before and after the engine step; out12 =
 * (p_i, p_j, u_i, u_j) after; v1, g_mid; the crossing (turn, n, w, u_i, u_j, tau) when
 * separating and the step passes x_f (*crossed) */
void cr_tp_step(const cr_pair *p, cr_rt *rt, const double *const s0[4], const double *const s1[4], double x0,
                const double n0[3], double v0, double dt, int separating, double *out12, double *v1,
                double *g_mid, double *cross14, int *crossed) {
    const double *pi0 = s0[0], *pj0 = s0[1], *ui0 = s0[2], *uj0 = s0[3];
    const double *pi1 = s1[0], *pj1 = s1[1], *ui1 = s1[2], *uj1 = s1[3];
    double m = p->tp_m, r0[3], w0[3], w1[3], inv = 1.0 / dt, a[3], am[3], L0[3], L1[3], d0, half;
    double n_m[3], w_m[3], r_m[3], a_n, tm[3], t0[3], L2_0, adv[4], Mi = p->tp_Mi, Mj = p->tp_Mj;
    double fi = p->tp_fi, fj = p->tp_fj, M, Vc[3], nn[3], w[3], r[3], Rc[3];
    const double *F = rt->Ft_i;
    int c;
    for (c = 0; c < 3; c++) {
        r0[c] = pj0[c] - pi0[c];
        w0[c] = uj0[c] - ui0[c];
        w1[c] = uj1[c] - ui1[c];
    }
    for (c = 0; c < 3; c++) a[c] = (w1[c] - w0[c]) * inv + F[c] / m;
    if (rt->has_a_ext != 0.0) {
        double cc = 0.5 * dt / rt->a_ext_h;
        if (cc > 1.0) cc = 1.0;
        for (c = 0; c < 3; c++) am[c] = a[c] + cc * (a[c] - rt->a_ext[c]);
    } else {
        for (c = 0; c < 3; c++) am[c] = a[c];
    }
    rt->has_a_ext = 1.0;
    for (c = 0; c < 3; c++) rt->a_ext[c] = a[c];
    rt->a_ext_h = dt;
    cross_m(r0, w0, m, L0);
    cross_m(r0, w1, m, L1);
    d0 = p->tp_Rs + x0;
    half = 0.5 * dt * sqrt(norm2_mid(L0, L1, 0.5)) / (m * d0 * d0);
    on_arc(p, n0, L1, x0 - 0.5 * dt * v0, 0.0, half, n_m, w_m, r_m);
    a_n = am[0] * n_m[0] + am[1] * n_m[1] + am[2] * n_m[2];
    cross_m(r_m, am, m, tm);
    cross_m(r0, a, m, t0);
    for (c = 0; c < 3; c++) L1[c] = L1[c] + dt * (tm[c] - t0[c]);
    L2_0 = L0[0] * L0[0] + L0[1] * L0[1] + L0[2] * L0[2];
    cr_tp_advance(p, x0, v0, L2_0, norm2_mid(L0, L1, 0.5), a_n, dt, adv);
    M = Mi + Mj;
    for (c = 0; c < 3; c++) Vc[c] = (Mi * ui1[c] + Mj * uj1[c]) / M;
    *crossed = 0;
    if (separating && adv[0] >= p->tp_x_f && p->tp_x_f > x0) {
        double cr3[3], f, L_c[3], n_c[3], w_c[3], r_c[3], V0[3], V_c[3];
        crossing(p, x0, v0, L0, L1, a_n, dt, cr3);
        f = cr3[0] / dt;
        for (c = 0; c < 3; c++) L_c[c] = L0[c] + f * (L1[c] - L0[c]);
        on_arc(p, n0, L_c, p->tp_x_f, cr3[1], cr3[2], n_c, w_c, r_c);
        for (c = 0; c < 3; c++) {
            V0[c] = (Mi * ui0[c] + Mj * uj0[c]) / M;
            V_c[c] = V0[c] + f * (Vc[c] - V0[c]);
        }
        cross14[0] = cr3[2];
        for (c = 0; c < 3; c++) {
            cross14[1 + c] = n_c[c];
            cross14[4 + c] = w_c[c];
            cross14[7 + c] = V_c[c] - fi * w_c[c];
            cross14[10 + c] = V_c[c] + fj * w_c[c];
        }
        cross14[13] = cr3[0];
        *crossed = 1;
    }
    on_arc(p, n0, L1, adv[0], adv[1], adv[2], nn, w, r);
    for (c = 0; c < 3; c++) Rc[c] = (Mi * pi1[c] + Mj * pj1[c]) / M;
    for (c = 0; c < 3; c++) {
        out12[c] = Rc[c] - fi * r[c];
        out12[3 + c] = Rc[c] + fj * r[c];
        out12[6 + c] = Vc[c] - fi * w[c];
        out12[9 + c] = Vc[c] + fj * w[c];
    }
    *v1 = adv[1];
    *g_mid = adv[3];
}
