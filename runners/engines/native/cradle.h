/* The compiled step loop of stokes-cradle (issue 12): data layout shared by the kernels
 * (cradle_kernels.c), the step kernel (cradle_loop.c), the MuJoCo driver (cradle_mujoco.c)
 * and the Python side (runners/engines/native/layout.py mirrors every struct with ctypes; the
 * loader refuses a library whose CR_LAYOUT or struct sizes differ).
 *
 * Everything is SI.  The arithmetic restates the Python loop's expression by expression
 * (same operands, same order, same libm calls, no fused multiply-add: -ffp-contract=off)
 * so that the compiled loop reproduces it bit for bit; docs/compiled-loop.md.
 */
#ifndef CRADLE_H
#define CRADLE_H

#include <stdint.h>

#define CR_LAYOUT 2          /* bump on any change of the structs below */
#define CR_PI 3.14159265358979323846  /* rounds to math.pi */
#define CR_MAX_BODIES 8
#define CR_MAX_PAIRS 8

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

/* why the driver / the step kernel handed back to Python (cr_run.reason) */
enum {
    CR_BUDGET = 0,       /* the step budget is used up (or a log buffer is full) */
    CR_STATE = 1,        /* the state checks failed (non-finite, runaway energy) */
    CR_GAP = 2,          /* a wet gap <= 0 (jumped through the film; phase 2: the film path) */
    CR_EVENT = 3,        /* not a coasted state (a pair near or in its range, a finer step due) */
    CR_SETTLED = 4,      /* the outcome is settled at this state (phase 2: the film path) */
    CR_TIME = 5,         /* t >= t_max */
    CR_STEPS = 6,        /* steps >= max_steps */
    CR_UNSTABLE = 7,     /* MuJoCo reset its data in the last step (the state before it is kept) */
    CR_UNSUPPORTED = 8   /* a case the compiled loop does not take yet (phase 1: a pair has
                            engaged, its film is Python's): Python takes this state and every
                            later one */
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
} cr_pair;

/* one pair's mutable state: the fields of PairRuntime the quiet step reads or writes */
typedef struct {
    int32_t film, engaged, stuck, bounced;
    int32_t contact, has_v_prev, has_n_prev, crit;
    double x, x_prev, v_n, v_prev, g, Fn_prev, x_min, x_reb;
    double F_n, F_t, F_c, beta, omega, omega0, v_in;
    double n_prev[3];
    double dry_state, dry_pending;   /* xi_max of a history law (0 when none) */
    /* tangential lubrication: the last step's slip record rt.slip = (u_s, J, W, dt), or
     * none (has_slip 0), and the force on body i of the step (rt.Ft_i) */
    int32_t has_slip, pad;
    double slip_us[3], slip_J[3], slip_W, slip_h, Ft_i[3];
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

/* a whole run: constants, the mutable loop state, the engine handles, I/O buffers */
typedef struct {
    int32_t n_bodies, n_pairs, scene, strings;
    int32_t fixed, coupled, bridged, logging;
    int32_t reason, bad_pair, scaled, log_cap;
    int32_t log_n, n_strings;
    /* dt policy (runners/rig/dt_policy.py NumericalSettings / DtPolicy) */
    double dt_fixed, dt_coarse, gap_fraction, rebound_window, landing_overshoot;
    double film_steps, rotation_step, contact_steps, hard_overlap, dt_min;
    /* physics (PairPhysics) */
    double v_ref, v_arrest, arrest_g_tol;
    /* loop constants (run_loop.run) */
    double e_max, t_max, settle_speed, beta_stop;
    int64_t max_steps, steps;
    double dt_prev;                       /* PairPhysics._dt_prev */
    double halves[CR_MAX_BODIES][2];      /* (M/2, I/2) per body */
    /* MuJoCo stepper (runners/engines/mujoco.py MujocoStepper): units and clock */
    double lu, vu, wu, tu, fu, tqu;
    double t, tm, dt_cur, dtm;            /* _t, _tm, _dt (0 = unset), _dtm */
    double t_expected, dt_failed;         /* of a step that went unstable */
    void *m, *d;                          /* mjModel*, mjData* (from the bindings' _address) */
    void *mj_step;                        /* the wheel's mj_step */
    /* the pairs and the last state / kinematics / forces */
    cr_pair pair[CR_MAX_PAIRS];
    cr_rt rt[CR_MAX_PAIRS];
    cr_state st;
    cr_kin kin[CR_MAX_PAIRS];
    double forces[6 * CR_MAX_BODIES];     /* the flat force list of the step (N, N m) */
    cr_string pb_strings[2 * CR_MAX_BODIES]; /* PyBullet: the strings the stepper applies */
    double applied[6 * CR_MAX_BODIES];    /* PyBullet: forces plus string forces, as PybulletStepper.step */
    double dt;                            /* the step length chosen */
    double *log_rows;                     /* log_cap rows of CR_LOG_ROW(n_bodies, n_pairs) doubles */
} cr_run;

/* a log row: t, positions (3 per body), per pair (x, v_n, F_n, F_t, beta, omega, F_c) */
#define CR_LOG_PAIR 7
#define CR_LOG_ROW(nb, np) (1 + 3 * (nb) + CR_LOG_PAIR * (np))

/* ---- kernels (cradle_kernels.c), each the restatement of one Python function */
double cr_decay_impulse(double c, double v, double m, double dt);
double cr_lub_integral(double x1, double x2, double X);
double cr_film_integral(double x1, double x2, double X);
double cr_bridge_force(const cr_pair *pm, double x);
double cr_dry_force(const cr_pair *pm, double xi, double dxi, double state, double *new_state);
double cr_rebound_gap(const cr_pair *pm, double v_n, int32_t *crit);
int cr_lub_stops(const cr_pair *pm, double x, double speed, int has_target, double x_target);
void cr_tangential_lubrication(const cr_pair *pm, cr_rt *rt, double x, const double n[3], const double ut[3],
                               double dt, double inv_dt, double *out, int bi, int bj);
void cr_kinematics(const cr_run *run, const cr_state *st, cr_kin *kin);

/* ---- the step kernel (cradle_loop.c) and the MuJoCo driver (cradle_mujoco.c) */
int cr_kernel_begin(cr_run *run);        /* run->st filled: 1 = quiet step prepared (dt, forces), 0 = Python */
void cr_kernel_commit(cr_run *run);      /* the step was taken: commit the pending states, steps += 1 */
int cr_mj_advance(cr_run *run, int64_t budget);  /* MuJoCo: quiet steps until Python is needed */

#endif
