/* The compiled step loop of stokes-cradle (issue 12): data layout shared by the kernels
 * (cradle_kernels.c, cradle_turning.c), the step kernel (cradle_loop.c, cradle_forces.c,
 * cradle_events.c),
 * the MuJoCo driver (cradle_mujoco.c) and the Python side (runners/engines/native/layout.py
 * mirrors every struct with ctypes; the loader refuses a library whose CR_LAYOUT or struct
 * sizes differ).
 *
 * Everything is SI.  The arithmetic restates the Python loop's expression by expression
 * (same operands, same order, same libm calls, no fused multiply-add: -ffp-contract=off)
 * so that the compiled loop reproduces it bit for bit; docs/compiled-loop.md.
 */
#ifndef CRADLE_H
#define CRADLE_H

#include <stdint.h>

#define CR_LAYOUT 5          /* bump on any change of the structs below */
#define CR_PI 3.14159265358979323846  /* rounds to math.pi */
#define CR_MAX_BODIES 8
#define CR_MAX_PAIRS 8
#define CR_MAX_GUARDS (3 * CR_MAX_PAIRS)
#define CR_MAX_CACHE 8       /* coupling matrices of two-film groups kept (PairPhysics._coupled_info) */

/* pair kinds (runners/rig/pair_model.py PairModel.kind) */
enum { CR_WET = 0, CR_DRY = 1, CR_HARD = 2 };
/* film states (forces/rebound.py FilmState) */
enum { CR_APPROACH = 0, CR_REBOUND = 1, CR_SEPARATED = 2, CR_AGGLOMERATED = 3 };
/* rebound criteria (runners/rig/film.py rebound_gap), -1 = none yet ("") */
enum { CR_ROUGHNESS = 0, CR_GLASS = 1, CR_ELASTO = 2 };
/* dry laws (forces/dry.py DRY_LAWS), -1 = not a dry pair */
enum { CR_HERTZ = 0, CR_LSD = 1, CR_KK = 2, CR_LH = 3, CR_WBCE = 4, CR_WBVE = 5, CR_THORNTON = 6 };
/* scene families for settled() (runners/rig/outcomes.py) */
enum { CR_HEAD_ON = 0, CR_OBLIQUE = 1 };
/* event guards (runners/rig/events.py) */
enum { CR_G_ENTRY = 0, CR_G_REB = 1, CR_G_EXIT = 2, CR_G_ARREST = 3, CR_G_TOUCH = 4, CR_G_RELEASE = 5, CR_G_HARD = 6 };

/* why the driver / the step kernel handed back to Python (cr_run.reason) */
enum {
    CR_BUDGET = 0,       /* the step budget is used up (or the log buffer is full) */
    CR_STATE = 1,        /* the state checks failed (non-finite, runaway energy): Python says why */
    CR_GAP = 2,          /* a wet gap <= 0 (jumped through the film): Python's diagnostic */
    CR_EVENT = 3,        /* the state changes a film or contact state, or delivers an impulse */
    CR_SETTLED = 4,      /* the outcome is settled at this state */
    CR_TIME = 5,         /* t >= t_max */
    CR_STEPS = 6,        /* steps >= max_steps */
    CR_UNSTABLE = 7,     /* MuJoCo reset its data in the last step (the state before it is kept) */
    CR_UNSUPPORTED = 8,  /* a state the compiled loop does not take (three or more films sharing spheres,
                            a turning pair's separation crossing): Python takes this iteration */
    CR_CROSSED = 9       /* the step would cross an event (G < -1): engine and runtimes restored, Python
                            retakes the iteration and locates the event (runners/rig/events.py) */
};

/* one pair's constants: PairModel plus the derived numbers the Python loop uses, computed
 * once in Python (layout.py) so their rounding is Python's */
typedef struct {
    int32_t i, j, kind, law;
    int32_t lubrication, tangential, tangential_frozen, bridge;
    int32_t x_gt_exact, elastic, published_capillary, history;   /* history: the dry law keeps xi_max */
    double Ri, Rj, Mi, Mj, Ii, Ij, a, m, e_dry;
    double mu, x0, x_f, x_max, p_gt, x_b, E, nu, K;
    double sigma, volume_star, contact_angle, x_rupture;
    double t_contact, x_range, x_tangential, inv_mass_sum;
    double c6;            /* 6 pi mu a^2 (N s), _PI6 * mu * a * a */
    double lp[8];         /* dry law coefficients, layout.py DRY_PARAMS order */
    /* events.py EventGuards / PairPhysics.touch_band: the dry overlap scale and touch band */
    double dry_scale, touch_band;
    /* rotating_frame.TurningPair's constants (tangential pairs) */
    double tp_Rs, tp_m, tp_Mi, tp_Mj, tp_fi, tp_fj, tp_K, tp_X, tp_x_f;
    double tp_bA, tp_bB, tp_bC, tp_bpref, tp_x_rup;
    int32_t tp_bridge, lub_index;  /* lub_index: position in PairPhysics._lub_pairs, -1 if none */
} cr_pair;

/* one pair's mutable state: the fields of PairRuntime a step reads or writes.  Every field
 * is a double (flags 0/1, film and criterion codes), so Python packs it with one slice
 * assignment (layout.py RT_FIELDS names them in order). */
typedef struct {
    double film, engaged, stuck, bounced, contact;
    double has_v_prev, v_prev, has_n_prev, n_prev[3], crit;
    double x, x_prev, v_n, g, Fn_prev, x_min, x_reb;
    double F_n, F_t, F_c, beta, omega, omega0, v_in;
    double dry_state, dry_pending;   /* xi_max of a history law (0 when none) */
    /* tangential lubrication: the last step's slip record rt.slip = (u_s, J, W, dt), or none,
     * and the force on body i of the step (rt.Ft_i) */
    double has_slip, slip_us[3], slip_J[3], slip_W, slip_h, Ft_i[3];
    /* staggered films (runners/rig/staggered.py): the half-step gaps, lag, J_half along n_half */
    double has_x_half, x_half, has_x_half_pending, x_half_pending, lag, J_half, has_n_half, n_half[3];
    /* dry contacts: the law's force acts over the last / this step's half; the released
     * contact's pending record; the last time the pair was not closing */
    double dry_on, dry_on_pending, out_pending, has_t_rest, t_rest;
    /* rotating frame: the last step's external acceleration (a, dt), the crossing of x_f the
     * last step found (turn, n, u_j - u_i, u_i, u_j, t) */
    double has_a_ext, a_ext[3], a_ext_h;
    double has_cross_next, cross_next[14];
} cr_rt;

/* a pull-only string of the PyBullet stepper (runners/engines/pybullet.py: its forces are
 * the stepper's own; MuJoCo's are tendons) */
typedef struct {
    int32_t sphere, pad;
    double px, py, pz, L, k;
} cr_string;

/* one state of the bodies (SI, world frame) */
typedef struct {
    double t;
    double pos[CR_MAX_BODIES][3], vel[CR_MAX_BODIES][3], ang[CR_MAX_BODIES][3];
} cr_state;

/* the kinematics of one pair (PairPhysics.kinematics) */
typedef struct {
    double x, n[3], v, ut[3];
} cr_kin;

/* r5-events: the events the kernel fires (cradle_fire.c), one code per detail text of
 * runners/rig/film.py and impulses.py (runners/engines/native/fired.py formats them) */
#define CR_EV_CAP 64
#define CR_EV_DOUBLES 16
enum {
    CR_EV_FILM_CONTACT = 1,     /* approach: film contact (x, v, n, u_j - u_i) */
    CR_EV_HELD = 2,             /* agglomerated: rebound reversed inside the rebound gap (x, v, x_reb) */
    CR_EV_REBOUND_AGAIN = 3,    /* rebound of a stuck/rebounding/separated pair (x, v, x_reb, crit, film) */
    CR_EV_REBOUND = 4,          /* rebound from approach (x, v, x_reb, crit) */
    CR_EV_ARRESTED = 5,         /* agglomerated: approach arrested (x, v) */
    CR_EV_SEPARATED = 6,        /* separated at x_f (x, v, u_j - u_i, n) */
    CR_EV_STOPPED = 7,          /* agglomerated: rebound stopped (x, v) */
    CR_EV_SEPARATED_STUCK = 8,  /* separated after sticking (x, v, u_j - u_i, n) */
    CR_EV_REAPPROACH = 9,       /* approach: re-approach (x, v) */
    CR_EV_FRESH = 10,           /* approach: fresh collision (x, v) */
    CR_EV_CHAIN = 11,           /* rebound after a neighbour's impulse (x, v, x_reb, crit, engaged here, n, du) */
    CR_EV_CHAIN_HARD = 12       /* hard-sphere collision after a neighbour's impulse (x, v, -, -, engaged here, n, du) */
};

/* a whole run: constants, the mutable loop state, the engine handles, I/O buffers */
typedef struct {
    int32_t n_bodies, n_pairs, scene, strings;
    int32_t fixed, coupled, bridged, logging;
    int32_t reason, bad_pair, scaled, log_cap;
    int32_t log_n, n_strings, spins, n_lub;
    /* the free-flight fast path (run_loop._coast / _Coast): on while the loop would still
     * try it, usable as _Coast.usable */
    int32_t coast_on, coast_usable, head_on_checked, head_on_valid;
    int32_t s_hold, n_cache, n_guards, n_rot;
    int32_t n_set, coasting, has_snap, resume;  /* resume: the state's transitions were Python's (below) */
    int32_t set_body[2 * CR_MAX_PAIRS];   /* PyBullet: bodies after_step put back on the arc, in order */
    int32_t cache_mask[CR_MAX_CACHE];
    int32_t guard_k[CR_MAX_GUARDS], guard_kind[CR_MAX_GUARDS];
    int32_t rot[CR_MAX_PAIRS];
    /* dt policy (runners/rig/dt_policy.py NumericalSettings / DtPolicy) */
    double dt_fixed, dt_coarse, gap_fraction, rebound_window, landing_overshoot;
    double film_steps, rotation_step, contact_steps, hard_overlap, dt_min;
    /* physics (PairPhysics), events (EventGuards) */
    double v_ref, v_arrest, arrest_g_tol, ev_tol, rebound_tolerance;
    /* loop constants (run_loop.run) */
    double e_max, t_max, settle_speed, beta_stop;
    int64_t max_steps, steps;
    double dt_prev, dt_accepted;          /* PairPhysics._dt_prev, _dt_accepted */
    double halves[CR_MAX_BODIES][2];      /* (M/2, I/2) per body */
    double head_on_A[CR_MAX_PAIRS * CR_MAX_PAIRS];  /* PairPhysics._head_on_A (lub-pair order) */
    double cache_A[CR_MAX_CACHE][4];
    double guard_sc[CR_MAX_GUARDS], guard_c[CR_MAX_GUARDS];
    /* MuJoCo stepper (runners/engines/mujoco.py MujocoStepper): units and clock */
    double lu, vu, wu, tu, fu, tqu;
    double t, tm, dt_cur, dtm;            /* _t, _tm, _dt (0 = unset), _dtm */
    double t_expected, dt_failed;         /* of a step that went unstable */
    void *m, *d;                          /* mjModel*, mjData* (from the bindings' _address) */
    void *mj_step;                        /* the wheel's mj_step */
    /* the pairs, the state, the state after the step, kinematics, forces */
    cr_pair pair[CR_MAX_PAIRS];
    cr_rt rt[CR_MAX_PAIRS];
    cr_rt rt_backup[CR_MAX_PAIRS];        /* the runtimes at the start of the iteration */
    cr_state st, st1;
    cr_kin kin[CR_MAX_PAIRS], kin1[CR_MAX_PAIRS];
    double vstar[CR_MAX_PAIRS];           /* the approach speeds the step's forces start from */
    /* a resumed iteration (run->resume): Python took the state's film states and rebound
     * impulses (kin holds its kinematics, v less the half-step lag), the kernel the rest */
    double imp[CR_MAX_PAIRS], vpost[CR_MAX_PAIRS];
    int32_t hit, pad3;
    double forces[6 * CR_MAX_BODIES];     /* the flat force list of the step (N, N m) */
    cr_string pb_strings[2 * CR_MAX_BODIES]; /* PyBullet: the strings the stepper applies */
    double applied[6 * CR_MAX_BODIES];    /* PyBullet: forces plus string forces, as PybulletStepper.step */
    double dt;                            /* the step length chosen */
    double snap_qpos[7 * CR_MAX_BODIES], snap_qvel[6 * CR_MAX_BODIES], snap_tm, snap_t;
    double backup_dt_prev, backup_dt_accepted;
    int32_t backup_s_hold, backup_head_on_checked;
    int32_t log_row, rg_init;             /* doubles per log row; the memo below set up */
    /* rebound_gap_of: per pair the last speed asked and its gap (a pure memo, as rt.rg_v /
     * rt.rg), and the speed-independent factor of x_r */
    int32_t rg_has[CR_MAX_PAIRS], rg_crit[CR_MAX_PAIRS];
    double rg_v[CR_MAX_PAIRS], rg_x[CR_MAX_PAIRS], rg_el[CR_MAX_PAIRS];
    double *log_rows;                     /* log_cap rows of log_row doubles */
    /* r5-locate: the located step in C (cradle_locate.c, events.py EventGuards.locate) */
    int32_t locate_on, loc_hit;           /* a crossed step is located here (MuJoCo); the iteration's hit for its trials */
    int32_t loc_max_trials, loc_pad;      /* events.MAX_TRIALS */
    int64_t loc_rejected, loc_located, loc_unlocated;  /* EventGuards' counters, since Python last took them */
    int64_t loc_steps;                    /* steps located here, since Python last took them */
    double loc_G0, loc_G1;                /* G at the step's start (EventGuards.start), after it (< -1: crossed) */
    cr_rt rt_retry[CR_MAX_PAIRS];         /* the runtimes before the step's forces (PairPhysics.retry_token) */
    /* end r5-locate */
    /* r5-events: film events and rebound impulses fired in C (cradle_fire.c) for unlogged runs
     * (fire_on), recorded here in order and replayed by driver.py; ev_mark: ev_n at the start
     * of the iteration (cr_kernel_restore drops the iteration's events with its changes) */
    int32_t fire_on, ev_n, ev_mark, ev_pad;
    double ev[CR_EV_CAP][CR_EV_DOUBLES];  /* t, pair, kind code, then the kind's numbers (fired.py) */
} cr_run;

/* a log row: t, positions (3 per body), spins (3 per body, if run->spins), then per pair
 * (x, v_n, F_n, F_t, beta, omega, F_c) */
#define CR_LOG_PAIR 7

/* ---- kernels (cradle_kernels.c), each the restatement of one Python function */
double cr_decay_impulse(double c, double v, double m, double dt);
double cr_lub_integral(double x1, double x2, double X);
double cr_film_integral(double x1, double x2, double X);
double cr_signed_integral(double a, double b, double X);
double cr_staggered_speed(double K, double X, double x, double xs, double u, double dt, double h);
int cr_step_overshoots(double K, double X, double x, double w, double dt);
void cr_group2(double mK0, double mK1, double X0, double X1, double x0, double x1, double xs0, double xs1,
               double u0, double u1, double a00, double a01, double a10, double a11, double dt, double h,
               double *w);
double cr_bridge_force(const cr_pair *pm, double x);
double cr_dry_force(const cr_pair *pm, double xi, double dxi, double state, double *new_state);
double cr_dry_damping(const cr_pair *pm, double xi);
double cr_release_overlap(const cr_pair *pm, double state);
double cr_rebound_gap(const cr_pair *pm, double v_n, int32_t *crit);
double cr_rebound_gap_of(cr_run *run, int k, double v_n, int32_t *crit);
int cr_lub_stops(const cr_pair *pm, double x, double speed, int has_target, double x_target);
void cr_tangential_lubrication(const cr_pair *pm, cr_rt *rt, double x, const double n[3], const double ut[3],
                               double dt, double inv_dt, double *out, int bi, int bj);
double cr_film_rate(const cr_pair *pm, double x);
void cr_kinematics(const cr_run *run, const cr_state *st, cr_kin *kin);
void cr_coupling_matrix(const cr_run *run, const cr_kin *kin, const int *ks, int P, double *A);

/* ---- the rotating-frame step (cradle_turning.c) */
void cr_tp_advance(const cr_pair *pm, double x0, double v0, double L2_0, double L2_m, double a_n, double h,
                   double *out4);
void cr_tp_step(const cr_pair *pm, cr_rt *rt, const double *const s0[4], const double *const s1[4], double x0,
                const double n0[3], double v0, double dt, int separating, double *out12, double *v1,
                double *g_mid, double *cross14, int *crossed);

/* ---- the step kernel (cradle_loop.c, cradle_forces.c, cradle_events.c) and the MuJoCo driver (cradle_mujoco.c) */
int cr_kernel_begin(cr_run *run);        /* run->st filled: 1 = step prepared (dt, forces), 0 = Python */
int cr_kernel_after(cr_run *run);        /* run->st1 filled: 1 = step accepted (committed), 0 = crossed */
void cr_kernel_restore(cr_run *run);     /* the runtimes back to the start of the iteration */
int cr_mj_advance(cr_run *run, int64_t budget);  /* MuJoCo: steps until Python is needed */
void cr_mj_bare(void *m, void *d, void *mj_step, const double *dts, int64_t n, double tu); /* the bench baseline */
/* cradle_forces.c, then cradle_events.c (which calls cradle_forces.c, never the reverse): the pieces of one iteration */
void cr_body_velocity_changes(const cr_run *run, const cr_kin *kin, const double *J, double du[][3]);
void cr_half_step_lags(cr_run *run, const cr_kin *kin, int pending, double *lags);
double cr_observe_pair(cr_run *run, int k, cr_kin *kn, const double *lags, double dt_prev); /* a pair's state record */
double cr_approach_rebound_gap(cr_run *run, int k, double v); /* approach leg: x_reb recorded */
int cr_forces(cr_run *run, double dt);   /* PairPhysics.forces_flat (no impulses): 0 = not supported */
double cr_choose(cr_run *run, const cr_kin *kin, const double *vstar);
void cr_guards_start(cr_run *run, const cr_kin *kin, const double *vstar);
void cr_post_impulse_speeds(const cr_run *run, const cr_kin *kin, const double *imp, double *out);
double cr_guards_value(cr_run *run, const cr_kin *kin1);
void cr_after_step(cr_run *run);         /* RotatingPairs.after_step on run->st -> run->st1 */
/* r5-locate: the located step (cradle_locate.c); a trial steps the engine by dt from the step's
 * snapshot and gives G there: 1 = stepped, 0 = the engine failed, -1 = its forces are not taken here */
typedef int (*cr_trial_fn)(cr_run *run, double dt, double *G);
void cr_kernel_commit(cr_run *run);      /* the accepted step: PairPhysics.commit, st <- st1, steps + 1 */
void cr_kernel_log_row(cr_run *run);     /* (re)write the log row of the step being taken */
void cr_locate_prepare(cr_run *run);     /* after cr_guards_start, before the first cr_forces of a step */
void cr_locate_retry(cr_run *run);       /* before a trial's forces */
int cr_locate(cr_run *run, cr_trial_fn trial);  /* 1 accepted (st1), 0 unstable, -1 hand back as crossed */
/* r5-events (cradle_fire.c): FilmStates._wet and the impulse chain fired in C; 0 = Python takes the iteration */
int cr_fire_wet(cr_run *run, int k, double x, double v);
int cr_fire_impulses(cr_run *run);

#endif
