/* The MuJoCo driver of the compiled loop (issue 12; docs/compiled-loop.md).
 *
 * cr_mj_advance: the step kernel at the current state (cradle_loop.c), a snapshot of
 * qpos/qvel/time when the step may be rejected (MujocoStepper.snapshot), write xfrc_applied
 * (push_flat), set the timestep and call the wheel's mj_step (MujocoStepper.step, with its
 * reset detector), read qpos/qvel (MujocoStepper.state), the kernel after the step (the
 * turning pairs' rotating frame, the event guards: a crossed event is located here by
 * trial steps from the snapshot, cradle_locate.c, and the located step committed), the
 * turning pairs' bodies written back
 * (set_linear_state), until Python is needed or the step budget (or the log buffer) is
 * used up.  The state the loop carries is the kernel's (SI, with the rotating-frame
 * corrections as computed), as the Python loop carries after_step's, never re-read.  Only public mjModel/mjData fields of the headers
 * the library is built against are touched; the loader checks the version and probes the
 * layout of every run's model (runners/engines/native/loader.py).  Built without the
 * headers, cr_mj_advance only says CR_UNSUPPORTED.
 */
#include <stdint.h>
#include <string.h>

#include "cradle.h"

#ifdef CR_WITH_MUJOCO
#include <mujoco/mujoco.h>
#endif

#ifdef CR_WITH_MUJOCO
typedef void (*mj_step_fn)(const mjModel *, mjData *);

/* MujocoStepper.state into st */
static void mj_read_state(cr_run *run, cr_state *st) {
    const mjData *d = (const mjData *)run->d;
    const double *qp = d->qpos, *qv = d->qvel;
    int b;
    st->t = run->t;
    for (b = 0; b < run->n_bodies; b++) {
        int j = 7 * b, k = 6 * b;
        double qx = qp[j + 4], qy = qp[j + 5], qz = qp[j + 6], ax, ay, az;
        if (run->scaled) {
            double lu = run->lu, vu = run->vu, wu = run->wu;
            st->pos[b][0] = qp[j] * lu;
            st->pos[b][1] = qp[j + 1] * lu;
            st->pos[b][2] = qp[j + 2] * lu;
            st->vel[b][0] = qv[k] * vu;
            st->vel[b][1] = qv[k + 1] * vu;
            st->vel[b][2] = qv[k + 2] * vu;
            ax = qv[k + 3] * wu;
            ay = qv[k + 4] * wu;
            az = qv[k + 5] * wu;
        } else {
            st->pos[b][0] = qp[j];
            st->pos[b][1] = qp[j + 1];
            st->pos[b][2] = qp[j + 2];
            st->vel[b][0] = qv[k];
            st->vel[b][1] = qv[k + 1];
            st->vel[b][2] = qv[k + 2];
            ax = qv[k + 3];
            ay = qv[k + 4];
            az = qv[k + 5];
        }
        if (qx == 0.0 && qy == 0.0 && qz == 0.0) {
            st->ang[b][0] = ax;
            st->ang[b][1] = ay;
            st->ang[b][2] = az;
        } else { /* world omega = R(q) omega_body */
            double qw = qp[j + 3];
            double cx = qy * az - qz * ay, cy = qz * ax - qx * az, cz = qx * ay - qy * ax;
            st->ang[b][0] = ax + 2.0 * (qw * cx + qy * cz - qz * cy);
            st->ang[b][1] = ay + 2.0 * (qw * cy + qz * cx - qx * cz);
            st->ang[b][2] = az + 2.0 * (qw * cz + qx * cy - qy * cx);
        }
    }
}

/* MujocoStepper.push_flat + step: 0 if MuJoCo reset its data (unstable) */
static int mj_push_step(cr_run *run) {
    mjModel *m = (mjModel *)run->m;
    mjData *d = (mjData *)run->d;
    double *xf = d->xfrc_applied + 6, dt = run->dt, tm, t_expected, t;
    int c, n6 = 6 * run->n_bodies;
    if (run->scaled) {
        for (c = 0; c < n6; c++) xf[c] = run->forces[c] * ((c % 6) < 3 ? run->fu : run->tqu);
    } else {
        memcpy(xf, run->forces, sizeof(double) * n6);
    }
    if (dt != run->dt_cur) {
        m->opt.timestep = run->scaled ? dt / run->tu : dt;
        run->dt_cur = dt;
        run->dtm = m->opt.timestep;
    }
    tm = run->tm;
    t_expected = tm + run->dtm;
    ((mj_step_fn)run->mj_step)(m, d);
    t = d->time;
    if (t != t_expected || (tm == 0.0 && (d->warning[mjWARN_BADQPOS].number || d->warning[mjWARN_BADQVEL].number ||
                                          d->warning[mjWARN_BADQACC].number))) {
        run->t_expected = t_expected;
        run->dt_failed = dt;
        return 0;
    }
    run->tm = t;
    run->t = run->scaled ? run->t + dt : t;
    return 1;
}

/* MujocoStepper.snapshot / restore: qpos, qvel, model time and SI time */
static void mj_snapshot(cr_run *run) {
    const mjData *d = (const mjData *)run->d;
    memcpy(run->snap_qpos, d->qpos, sizeof(double) * 7 * run->n_bodies);
    memcpy(run->snap_qvel, d->qvel, sizeof(double) * 6 * run->n_bodies);
    run->snap_tm = run->tm;
    run->snap_t = run->t;
}

static void mj_restore(cr_run *run) {
    mjData *d = (mjData *)run->d;
    memcpy(d->qpos, run->snap_qpos, sizeof(double) * 7 * run->n_bodies);
    memcpy(d->qvel, run->snap_qvel, sizeof(double) * 6 * run->n_bodies);
    d->time = run->snap_tm;
    run->tm = run->snap_tm;
    run->t = run->snap_t;
}

/* MujocoStepper.set_linear_state of the bodies the rotating frame put back on the arc */
static void mj_set_bodies(cr_run *run) {
    mjData *d = (mjData *)run->d;
    int s;
    for (s = 0; s < run->n_set; s++) {
        int b = run->set_body[s], c;
        double *qp = d->qpos + 7 * b, *qv = d->qvel + 6 * b;
        for (c = 0; c < 3; c++) {
            if (run->scaled) {
                qp[c] = run->st.pos[b][c] / run->lu;
                qv[c] = run->st.vel[b][c] / run->vu;
            } else {
                qp[c] = run->st.pos[b][c];
                qv[c] = run->st.vel[b][c];
            }
        }
    }
}

/* a trial of the located step (run_loop._TrialStep; cradle_locate.c): back to the snapshot,
 * the retry fields back, the iteration's forces for dt (the log row rewritten with them), the
 * step, the rotating frame, G at the new state */
static int mj_trial(cr_run *run, double dt, double *G) {
    int ok;
    mj_restore(run);
    cr_locate_retry(run);
    run->dt = dt;
    ok = cr_forces(run, dt);
    run->hit = 0;
    if (!ok) return -1;
    if (run->logging) cr_kernel_log_row(run);
    if (!mj_push_step(run)) return 0;
    mj_read_state(run, &run->st1);
    cr_after_step(run);
    cr_kinematics(run, &run->st1, run->kin1);
    *G = cr_guards_value(run, run->kin1);
    return 1;
}

/* the step crossed an event: locate it (1: the located step committed), or hand back (0) */
static int mj_locate(cr_run *run) {
    int q = cr_locate(run, mj_trial);
    if (q > 0) {
        cr_kernel_commit(run);
        return 1;
    }
    if (q < 0) { /* a trial the kernel does not take: Python retakes the iteration and locates it */
        cr_kernel_restore(run);
        mj_restore(run);
        run->reason = CR_CROSSED;
    }
    return 0;
}

int cr_mj_advance(cr_run *run, int64_t budget) {
    int64_t n = 0;
    while (n < budget) {
        int after;
        if (!cr_kernel_begin(run)) return (int)n;
        if (run->n_guards) mj_snapshot(run);
        if (!mj_push_step(run)) {
            run->reason = CR_UNSTABLE;
            return (int)n;
        }
        mj_read_state(run, &run->st1);
        after = cr_kernel_after(run);
        if (after == 2 && !mj_locate(run)) return (int)n;
        if (!after) {
            mj_restore(run);
            return (int)n;
        }
        if (run->n_set) mj_set_bodies(run);
        n++;
        if (run->logging && run->log_n >= run->log_cap) break;
    }
    run->reason = CR_BUDGET;
    return (int)n;
}

int cr_mujoco_header_version(void) { return mjVERSION_HEADER; }

/* The bench's bare baseline (runners/bench/step_cost.py): n calls of the wheel's mj_step
 * over the dt sequence dts (s; the model's time unit tu), setting opt.timestep only when
 * dt changes, nothing else: what a step costs with no Python and no pair physics */
void cr_mj_bare(void *mp, void *dp, void *mj_step, const double *dts, int64_t n, double tu) {
    mjModel *m = (mjModel *)mp;
    mjData *d = (mjData *)dp;
    double last = -1.0;
    int64_t i;
    for (i = 0; i < n; i++) {
        if (dts[i] != last) {
            m->opt.timestep = dts[i] / tu;
            last = dts[i];
        }
        ((mj_step_fn)mj_step)(m, d);
    }
}

/* the layout as this library sees it, for the loader's check against the bindings */
void cr_mj_probe(void *mp, void *dp, double *out) {
    mjModel *m = (mjModel *)mp;
    mjData *d = (mjData *)dp;
    out[0] = (double)(uintptr_t)d->qpos;
    out[1] = (double)(uintptr_t)d->qvel;
    out[2] = (double)(uintptr_t)d->xfrc_applied;
    out[3] = d->time;
    out[4] = m->opt.timestep;
    out[5] = (double)m->nq;
    out[6] = (double)m->nv;
    out[7] = (double)m->nbody;
}
#else
int cr_mj_advance(cr_run *run, int64_t budget) {
    (void)budget;
    run->reason = CR_UNSUPPORTED;
    return 0;
}

int cr_mujoco_header_version(void) { return 0; }

void cr_mj_bare(void *mp, void *dp, void *mj_step, const double *dts, int64_t n, double tu) {
    (void)mp;
    (void)dp;
    (void)mj_step;
    (void)dts;
    (void)n;
    (void)tu;
}

void cr_mj_probe(void *mp, void *dp, double *out) {
    (void)mp;
    (void)dp;
    out[0] = out[1] = out[2] = out[3] = out[4] = out[5] = out[6] = out[7] = 0.0;
}
#endif

