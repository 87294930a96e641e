/* lugrefit — the building simulation (SPEC §4 `building`; thesis §5–6).
 *
 * A linear shear building (n floors, floor 1 at the bottom) shaken at its
 * base, with devices acting between floors: a device at storey s acts
 * between floor s−1 and floor s (floor 0 is the ground), its stroke is
 * the inter-storey drift y = x_s − x_{s−1} and its force F (positive when
 * it resists a positive stroke: a dissipative device's force has the sign
 * of its stroke velocity) pushes floor s back by F and floor s−1 forward.
 * In coordinates x relative to the ground:
 *
 *     M ẍ + C ẋ + K x + Λ F = −M 1 a_g(t),        Λ[s][d] = +1, Λ[s−1][d] = −1.
 *
 * How it is integrated.  The state z = [x; ẋ] (2n) obeys ż = A z + B_f F
 * + B_g a_g.  Over each step h the device forces and the ground
 * acceleration are held (zero-order hold) and the linear structure is
 * advanced exactly: z ← Φ z + Γ_f F̄ + Γ_g ā, with Φ = exp(A h) and the
 * Γ from the exponential of the block matrix [[A, B], [0, 0]]·h (Padé
 * 13 with scaling and squaring).  ā is the mean of the piecewise-linear
 * record over the step (lf_ground_resample).  F̄ is the mean force of each
 * device over the step: the device's own value when it can give one,
 * otherwise the mean of its forces at the two ends of the step; the end
 * force depends on the stroke increment, which depends on F̄, so each step
 * solves this by a fixed-point iteration on the devices' trial/revert,
 * started from the held forces extrapolated from the last two steps (it
 * contracts by about h²·k_dev/m per pass; about 1.1 passes per step reach
 * the default tolerance).  The devices advance their own states (LuGre
 * bristle state by the replay's exact-ZOH step, Bouc–Wen, voltage filter)
 * over the same step with the stroke increment and the held command
 * voltage.  Controllers sample every control_dt and hold their command; a
 * force that jumps at a sample (an actuator's, a lag-free MFD's level
 * dropped) enters the peaks and the held mean at its right limit.
 *
 * Units: SI throughout (kg, N/m, N·s/m, m, m/s, m/s², N, V, J, s).
 * Matrices are dense, row-major.  Ownership is stated per function; every
 * _free(NULL) is a no-op.  The library never prints.
 */
#ifndef LUGREFIT_BUILDING_H
#define LUGREFIT_BUILDING_H

#include <stddef.h>
#include <stdio.h>

#include "lugrefit/ground.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ================================================================ structure */

typedef struct lf_structure {
    size_t n;          /* floors = degrees of freedom */
    double *M, *K, *C; /* n×n, row-major [kg], [N/m], [N·s/m] */
    char name[256];
} lf_structure;

/* The thesis's 3-storey building (§5.2), as printed:
 *   M = diag(162240, 305830, 222760) kg,
 *   K = [3.1005 −1.1420 0; −1.1420 2.2584 −1.1164; 0 −1.1164 3.8247]·1e8 N/m,
 *   C = [6.2009 −2.2841 0; −2.2841 4.5168 −2.2327; 0 −2.2327 7.6494]·1e6 N·s/m
 * (C = 0.02 s · K to the printed digits).  The OCR labels K "x 10^8 N/in";
 * it is read as N/m like the rest.  K[3][3] = 3.8247e8 is not the shear
 * building's k3 = 1.1164e8: the top floor keeps a 2.708e8 N/m spring to a
 * fixed point (the first three floors of a taller building, with the
 * fourth floor held).  The README's "Building simulation" section
 * discusses both. */
lf_structure *lf_structure_thesis(lf_error *err);

/* n floors, all matrices zero.  NULL with err on failure. */
lf_structure *lf_structure_alloc(size_t n, lf_error *err);

/* Shear building from storey properties, bottom first: m[i] floor mass
 * [kg], k[i] and c[i] the stiffness [N/m] and damping [N·s/m] of storey
 * i+1 (between floor i and floor i+1); c may be NULL (no damping). */
lf_structure *lf_structure_shear(size_t n, const double *m, const double *k, const double *c,
                                 lf_error *err);

/* Reads a structure file ("format": "lugrefit-structure/1"), either
 *   {"storeys": [{"mass": kg, "stiffness": N/m, "damping": N.s/m}, …]}
 * (bottom first; a shear building), or full matrices
 *   {"M": [[…]] or [m1, …] (diagonal), "K": [[…]], "C": [[…]]};
 * when no damping is given, "damping": {"ratio": ζ, "modes": [i, j]}
 * (Rayleigh, ζ on modes i and j, 1-based; default modes 1 and 2) or
 * {"stiffness_proportional": β} (C = β K).  A number may also be written
 * {"value": v, "unit": "kg"} with its SI unit (any other unit is refused).
 * Optional "name".  Checks: M symmetric positive definite, K symmetric
 * positive definite, C symmetric positive semi-definite.  At most
 * LF_STRUCTURE_FILE_MAX_FLOORS floors (the simulation costs n² per step
 * and the control design n³; a hostile file of 10,000 storeys would run
 * for hours) and 16 MiB.  The file is opened as every lugrefit input
 * (a pipe works, a FIFO without a writer reads as empty, devices and
 * directories are refused); the "name" is kept escaped (it is printed).
 * LF_ENOINPUT when unreadable, LF_EDATA with "PATH:LINE:COL:" for
 * malformed JSON and "PATH: storeys[2].mass: …" for bad content. */
#define LF_STRUCTURE_FILE_MAX_FLOORS 200
lf_structure *lf_structure_read(const char *path, lf_error *err);

/* Checks the matrices as lf_structure_read does. */
int lf_structure_check(const lf_structure *s, lf_error *err);

void lf_structure_free(lf_structure *s);

/* Undamped modes: K φ = ω² M φ, ω ascending [rad/s], φ mass-normalised
 * (φᵀ M φ = I, columns of phi, n×n row-major: phi[i*n + j] = floor i of
 * mode j), participation Γ_j = φ_jᵀ M 1, and — when C is classical
 * (φᵀ C φ diagonal to 1e-9 of its largest entry) — the modal damping
 * ratios ζ_j (NaN otherwise, classical = 0). */
typedef struct lf_modes {
    size_t n;
    double *omega, *zeta, *gamma; /* [n] */
    double *phi;                  /* [n×n] */
    int classical;
} lf_modes;

int lf_structure_modes(const lf_structure *s, lf_modes **out, lf_error *err);
void lf_modes_free(lf_modes *m);

/* ======================================================== Riccati and LQR */

/* Solves the continuous algebraic Riccati equation
 *     Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0
 * by the ordered real Schur form of the Hamiltonian [[A, −B R⁻¹ Bᵀ],
 * [−Q, −Aᵀ]] (Laub 1979; LAPACK dgees with the stable eigenvalues
 * selected first), P = U21 U11⁻¹, symmetrised.  A n×n, B n×m, Q n×n
 * symmetric, R m×m symmetric positive definite; P n×n (caller-owned).
 * *rel_residual (may be NULL) = ‖residual‖_F / (‖Q‖_F + ‖AᵀP + PA‖_F +
 * ‖P B R⁻¹ Bᵀ P‖_F).  LF_EINTERNAL when the Hamiltonian has eigenvalues on
 * the imaginary axis or U11 is singular (no stabilising solution).
 * LAPACK is loaded with the first call of this or lf_structure_modes (the
 * module lugrefit-lapack.so, lugrefit/modules.h); both return LF_EINTERNAL,
 * naming the module, when it cannot be loaded. */
int lf_care_solve(size_t n, size_t m, const double *A, const double *B, const double *Q,
                  const double *R, double *P, double *rel_residual, lf_error *err);

/* LQR weights (thesis §5.3.1 leaves Q and R to the designer; these are
 * Bryson's rule): every inter-storey drift weighted 1/drift_ref², every
 * drift velocity 1/vel_ref² (vel_ref = 0: not weighted), every device
 * force 1/force_ref² (R diagonal).  The drifts are the peaks' (thesis §6):
 * storey 1 = x1, storey s = x_s − x_{s−1}, so Q = Dᵀ D / drift_ref² with
 * D x = [x1, x2 − x1, …]. */
typedef struct lf_lqr_options {
    double drift_ref; /* [m]; default 0.002 m: the ideal LQR force on the thesis's
                         building under El Centro then peaks at 281 kN with one
                         device at storey 1 (201 kN at 2.5 mm, 60 kN at 5 mm) */
    double vel_ref;   /* [m/s]; default 0 */
    double force_ref; /* [N]; default 200 kN (the devices' rating) */
} lf_lqr_options;

void lf_lqr_default_options(lf_lqr_options *opt);

/* ======================================================== devices */

/* A device as the simulation steps it: an adapter with an OpenSees-style
 * step interface (trial → commit or revert).  The simulation owns the
 * adapters handed to lf_building_add_device. */
typedef struct lf_bdevice_type {
    const char *name;
    /* Trial step from the committed state over h [s] with the stroke
     * increment dx [m] (velocity dx/h held over the step) and the command
     * voltage volt [V] held.  *f_end: the force at the end of the step [N];
     * *f_mean: the mean force over the step, or NaN when the device cannot
     * tell.  Returns LF_OK or a status (err filled). */
    int (*trial)(void *self, double dx, double h, double volt, double *f_end, double *f_mean,
                 lf_error *err);
    void (*commit)(void *self);
    void (*revert)(void *self);
    /* Back to the initial state (relaxed, at rest, zero voltage). */
    void (*reset)(void *self);
    /* Elastic energy held at the committed state [J] (NULL: none). */
    double (*stored)(const void *self);
    /* The actual (filtered) voltage at the committed state [V] (NULL: the
     * last command). */
    double (*voltage)(const void *self);
    void (*free)(void *self);
} lf_bdevice_type;

/* What a controller may know of a device.  For the sliding controller of
 * thesis §5.3.3 (has_law = 1): full-voltage friction levels Fc, Fs [N] and
 * Stribeck velocity vs [m/s] with levels proportional to the voltage,
 * viscous σ2 [N·s/m], parallel spring k [N/m] and dashpot c [N·s/m]. */
typedef struct lf_bdevice {
    const lf_bdevice_type *type;
    void *self;
    double vmax;    /* full voltage [V]; 0 = not controllable */
    double tau_v;   /* voltage lag [s] (0 = none) */
    double fscale;  /* force scale [N] (rating), for tolerances */
    double dt_hint; /* the largest integration step its force needs [s] (0 = any) */
    int has_law;
    double Fc, Fs, vs, sigma2, k, c;
    double drag0; /* Coulomb level left at 0 V [N] (levels r0 + (1 − r0)·V/vmax, r0 = drag0/Fc) */
    char label[96]; /* e.g. "mfd (fits/thesis-table2-mfd200.json)" */
} lf_bdevice;

/* A linear viscoelastic device, F = c·v + k·y (the test device: with a
 * held velocity over each step its mean force is exact).  Returns a new
 * adapter (free with lf_bdevice_free) or NULL. */
lf_bdevice *lf_bdevice_linear(double c, double k, lf_error *err);

struct lf_device;
/* An adapter for a device of device.h (an MFD, the MR damper, a fitted
 * set as a passive device), stepped by its own trial/commit/revert (the
 * friction element by the replay's exact-ZOH step).  The device is
 * borrowed: it must outlive the adapter (several adapters may share one).
 * The force at rest (the MR accumulator's preload k1·x0, which the
 * structure carries statically) is subtracted, so forces count from the
 * installed equilibrium.  The mean force over a step: MFD and passive
 * sets — the trapezoid of the friction element's force, the spring's
 * exact mean over the linear stroke and the dashpot's exact c·dx/h; MR —
 * NaN (the trapezoid of its end forces).  MFDs carry the sliding law's
 * model (has_law).  label (may be NULL) is appended to the model name in
 * d->label. */
lf_bdevice *lf_bdevice_from_device(const struct lf_device *dev, const char *label, lf_error *err);

/* Frees the adapter and what it owns (not a borrowed lf_device).  NULL is
 * a no-op. */
void lf_bdevice_free(lf_bdevice *d);

/* ======================================================== control */

typedef enum {
    LF_CONTROL_NONE = 0, /* the bare building: no device installed */
    LF_CONTROL_PASSIVE,  /* every device at a constant voltage (default its vmax) */
    LF_CONTROL_CLIPPED,  /* thesis §5.3.2 on the LQR required force */
    LF_CONTROL_SLIDING,  /* thesis §5.3.3: clipped inside the hysteresis, sliding mode outside */
    LF_CONTROL_ACTIVE    /* ideal actuators applying the LQR force exactly (the bound) */
} lf_control;

/* "none", "passive", "clipped", "sliding", "active".  LF_EUSAGE otherwise. */
int lf_control_parse(const char *text, lf_control *c, lf_error *err);
const char *lf_control_name(lf_control c);

/* The sliding controller (thesis §5.3.3 after its reference [1]).  With
 * the sliding surface s = F − F_req and V̇ = (V_cmd − V)/η (η the voltage
 * lag), the MFD's force while sliding (bristles at their steady state) is
 *     F = sign(ẏ)·g(ẏ)·(r0 + (1 − r0)·V/Vmax) + k·y + (c+σ2)·ẏ,
 * g(v) = Fc + (Fs − Fc)·exp(−(v/vs)²), r0 = drag0/Fc, so ∂F/∂V = α =
 * sign(ẏ)·g(ẏ)·(1 − r0)/Vmax and the command that makes ṡ = −ε·s is
 *     V_cmd = V + η/α · (Ḟ_req − k ẏ − (c+σ2) ÿ − sign(ẏ)·g′(ẏ)·ÿ·(r0 + (1 − r0)V/Vmax) − ε s)
 * (the thesis's law, its σ2, k, c and ε terms, with the Stribeck slope
 * added), clipped to [0, Vmax].  Inside the hysteresis, |ẏ| < v_hyst, the
 * clipped rule is used.  For a device without lag η = the control step h
 * (the command acts over the next step).
 *
 * The tracking bound.  On a force the device can reach (0 < V_cmd <
 * Vmax), ṡ = −ε s + d, so after 5/ε in a sliding segment
 *     |F − F_req| ≤ h_c·sup|Ḟ_friction,req| + h_c·sup|g′(ẏ)·ÿ| + D/ε,
 * the first two terms from holding the voltage between control samples
 * (h_c apart), D the part of ṡ the law does not model.  For bristles that
 * settle within a control step (g/(σ0·|ẏ|) ≤ h_c) D/ε stays below 0.5 %
 * of Fc (tests/test_building.c: a ±20 mm, 0.5 Hz stroke commanding 30–70 %
 * of Fc, measured 0.13–1.0 % against bounds of 0.8–2.0 %).  Table 2's MFD
 * (σ0 = 5e7 N/m) needs ≈ 60 ms to settle at these speeds: the law then
 * misses by about 20 % of Fc. */
/* The clipped rule: the thesis's (§5.3.2, its reference [1]) tests the
 * sign of the stroke velocity; Dyke, Spencer, Sain & Carlson (1996)
 * V = Vmax·H((F_req − F)·F) test the sign of the device force. */
typedef enum {
    LF_CLIPPED_THESIS = 0, /* Vmax when |F_req| > |F| and sign(ẏ) = sign(F_req), else 0 */
    LF_CLIPPED_DYKE        /* Vmax when (F_req − F)·F > 0, else 0 */
} lf_clipped_rule;

/* "thesis", "dyke".  LF_EUSAGE otherwise. */
int lf_clipped_rule_parse(const char *text, lf_clipped_rule *rule, lf_error *err);
const char *lf_clipped_rule_name(lf_clipped_rule rule);

typedef struct lf_sliding_options {
    double eps;    /* [1/s]; default 50 */
    double v_hyst; /* [m/s]; 0 = the device's vs (default) */
    lf_clipped_rule clipped; /* the rule inside the hysteresis; default thesis */
} lf_sliding_options;

void lf_sliding_default_options(lf_sliding_options *opt);

/* One command of the sliding law (exposed for tests and other drivers):
 * y, yd, ydd the stroke [m], velocity [m/s], acceleration [m/s²]; f the
 * device's force now [N], volt its actual voltage [V], freq and freq_dot
 * the required force [N] and its rate [N/s], h the control step [s].
 * Returns the voltage to command [V].  d->has_law must be set. */
double lf_sliding_voltage(const lf_bdevice *d, const lf_sliding_options *opt, double y, double yd,
                          double ydd, double f, double volt, double freq, double freq_dot,
                          double h);

/* The clipped rule of thesis §5.3.2: Vmax when |F_req| > |F| and
 * sign(ẏ) = sign(F_req), else 0. */
double lf_clipped_voltage(double vmax, double yd, double f, double freq);

/* Dyke et al. (1996): Vmax when (F_req − F)·F > 0, else 0 (F = 0: 0). */
double lf_clipped_voltage_dyke(double vmax, double f, double freq);

/* The rule chosen: yd the stroke velocity [m/s], f the device force and
 * freq the required force [N]. */
double lf_clipped_rule_voltage(lf_clipped_rule rule, double vmax, double yd, double f,
                               double freq);

/* ======================================================== simulation */

typedef struct lf_building lf_building;

/* A building: the structure (copied) and no device.  NULL on failure. */
lf_building *lf_building_alloc(const lf_structure *s, lf_error *err);

/* Installs dev at storey (1..n): between floor storey−1 and floor storey.
 * Takes ownership of dev (also on failure).  Several devices may share a
 * storey. */
int lf_building_add_device(lf_building *b, size_t storey, lf_bdevice *dev, lf_error *err);

/* Installs dev between floor lower and floor upper (0 = the ground,
 * lower < upper ≤ n): lower = upper − 1 is a storey; lower = 0 anchors
 * the device to the ground (a brace to a fixed frame — the reading of
 * the thesis's E_f = e_i, see the README).  Takes ownership of dev. */
int lf_building_add_device_between(lf_building *b, size_t lower, size_t upper, lf_bdevice *dev,
                                   lf_error *err);

size_t lf_building_ndevices(const lf_building *b);
const lf_structure *lf_building_structure(const lf_building *b);
/* Device i (0-based, in the order added) and the floors it joins (lower,
 * upper; either pointer may be NULL); NULL and 0, 0 when out of range. */
const lf_bdevice *lf_building_device(const lf_building *b, size_t i, size_t *lower, size_t *upper);

void lf_building_free(lf_building *b);

typedef struct lf_building_options {
    double dt;          /* integration step [s]; 0 (default) = auto: 0.0025 s, 0.00125 s
                           under clipped and sliding control (a near tie of the rule's
                           force comparison flips with the state's O(h²) error), or the
                           smallest dt_hint of the devices installed (an MR damper:
                           1.25 ms); the --convergence report checks the choice */
    double duration;    /* [s]; default 40; 0 = the record's length */
    lf_control control; /* default passive */
    double voltage;     /* passive voltage [V]; < 0 (default) = each device's vmax;
                           above a voltage-controlled device's vmax: LF_EUSAGE
                           (devices without a voltage ignore it) */
    lf_lqr_options lqr;
    lf_clipped_rule clipped_rule; /* clipped control, and the sliding controller inside its
                                     hysteresis (it overrides sliding.clipped); default
                                     thesis */
    lf_sliding_options sliding;
    double control_dt; /* the sampling step [s] of the controllers that sample
                          (clipped, sliding, active): they read the state and set the
                          voltages (or active forces) every control_dt, held in between;
                          a whole multiple of dt (else LF_EUSAGE); 0 (default) = auto,
                          the multiple of dt nearest to LF_CONTROL_DT_PREFERRED (5 ms,
                          200 Hz; at least dt); to sample every step give dt; none and
                          passive ignore it */
    int record;        /* keep the time histories (plots, CSV) */
    int max_iter;      /* coupling passes per step; default 8 */
    double tol;        /* coupling tolerance: the last pass's change of the held forces,
                          relative to each device's force scale; default 1e-3 (the
                          error left is about h²·k/m of it: peaks agree with 1e-7 to
                          7 digits at a third of the passes) */
} lf_building_options;

void lf_building_default_options(lf_building_options *opt);

/* The controllers' preferred sampling step [s] (200 Hz). */
#define LF_CONTROL_DT_PREFERRED 0.005

typedef struct lf_building_result {
    size_t n, nd, nsteps; /* floors, devices, steps */
    double dt, duration;
    double control_dt; /* the controller's sampling step [s]; 0 when none samples */
    lf_control control;
    lf_clipped_rule clipped_rule; /* the rule used (clipped, sliding) */
    /* per floor / storey [n] */
    double *peak_drift; /* max |x_s − x_{s−1}| [m] */
    double *peak_accel; /* max |ẍ_s + a_g| (absolute) [m/s²] */
    double *peak_disp;  /* max |x_s| relative to the ground [m] */
    /* per device [nd] */
    double *peak_force, *peak_stroke; /* [N], [m] */
    double *work;                     /* ∫ F dy: energy absorbed by the device [J] */
    double *dissipated;               /* work − energy still stored in it at the end [J] */
    double *mean_voltage;             /* time mean of the command [V] */
    /* energy of the whole run [J] */
    double e_input;             /* −∫ ẋᵀ M 1 a_g dt (relative input energy) */
    double e_kinetic, e_strain; /* at the end */
    double e_damping;           /* ∫ ẋᵀ C ẋ dt */
    double e_devices;           /* Σ work */
    double balance;             /* max over time |input − stored − dissipated| / max input */
    /* LQR (clipped, sliding, active) */
    double riccati_residual; /* relative; NaN when no LQR */
    size_t coupling_passes;  /* total trial passes over the run */
    double coupling_worst;   /* the largest last-pass change (relative; > tol: not converged) */
    double seconds;          /* wall time of the run */
    /* time histories when options.record: nsteps + 1 rows */
    double *t;                            /* [nsteps+1] */
    double *drift, *accel, *disp, *vel;   /* [(nsteps+1) × n]; vel: floor velocity
                                             relative to the ground [m/s] */
    double *force, *stroke, *volt, *freq; /* [(nsteps+1) × nd]; freq NaN when no LQR */
    double *energy;                       /* [(nsteps+1) × 4]: input, stored, damping, devices */
} lf_building_result;

/* Runs the building under the record g.  control NONE ignores the
 * installed devices; ACTIVE replaces each by an ideal actuator applying
 * the LQR force.  b's devices are reset before the run, so a building can
 * be run again.  *out: new result (free with lf_building_result_free). */
int lf_building_run(lf_building *b, const lf_ground *g, const lf_building_options *opt,
                    lf_building_result **out, lf_error *err);

void lf_building_result_free(lf_building_result *r);

/* The step actually used by lf_building_run for these options (resolves
 * dt = 0, auto). */
double lf_building_dt(const lf_building *b, const lf_building_options *opt);

/* The controller's sampling step lf_building_run uses for these options
 * (resolves control_dt = 0, auto) [s]; 0 for none and passive (no
 * controller samples).  Not checked against dt here. */
double lf_building_control_dt(const lf_building *b, const lf_building_options *opt);

/* The --dt convergence report: the run at the step dt of opt (auto
 * resolved) and at dt/2, every peak compared (drift, absolute
 * acceleration and displacement per floor; force and stroke per device):
 * change = |coarse − fine| / |fine|.  The controller's sampling step is
 * the same in both runs. */
typedef struct lf_convergence {
    double dt;           /* the coarse step [s] */
    double worst;        /* the largest relative change */
    char worst_what[64]; /* e.g. "peak_accel[2]" */
    size_t nchecked;
    lf_building_result *coarse, *fine; /* owned */
} lf_convergence;

int lf_building_convergence(lf_building *b, const lf_ground *g, const lf_building_options *opt,
                            lf_convergence **out, lf_error *err);
void lf_convergence_free(lf_convergence *c);

/* ======================================================== outputs */

/* The reduction of a peak against the uncontrolled one [%]:
 * 100·(1 − controlled/uncontrolled) (NaN when uncontrolled is 0). */
double lf_building_reduction(double controlled, double uncontrolled);

/* A plain-text report of a run beside the uncontrolled building: per
 * storey the peak drift, absolute acceleration and displacement with the
 * reductions; per device its floors, model, peak force and stroke, the
 * energy it absorbed and dissipated and its mean voltage; the energy
 * balance; the step and, with LQR, the Riccati residual.  unc may be NULL
 * (no reductions).  fp is the caller's (not closed). */
int lf_building_write_text(FILE *fp, const lf_building *b, const lf_building_result *r,
                           const lf_building_result *unc, lf_error *err);

/* The `building --json` document (SPEC §4), one line:
 *   {"peak_drift": [m,…], "peak_accel": [m/s²,…], "peak_disp": [m,…],
 *    "uncontrolled": {same keys}, "reduction_drift_pct": […],
 *    "peak_device_force": [N,…], and also "reduction_accel_pct",
 *    "reduction_disp_pct", "peak_device_stroke" [m], "devices": [{"lower",
 *    "upper", "model", "work" [J], "dissipated" [J], "mean_voltage" [V]}],
 *    "energy": {"input", "kinetic", "strain", "damping", "devices" [J],
 *    "balance"}, "control", "clipped_rule" (clipped and sliding), "dt",
 *    "control_dt" (null when nothing samples), "duration" [s],
 *    "riccati_residual", "ground": "…", "structure": "…", "seconds"}
 * (NaN written as null).  unc may be NULL: for a run under control none
 * the run itself is then the uncontrolled building (reductions 0); for
 * any other, no "uncontrolled" or reductions are written. */
int lf_building_write_json(FILE *fp, const lf_building *b, const lf_building_result *r,
                           const lf_building_result *unc, const lf_ground *g,
                           const lf_building_options *opt, lf_error *err);

/* The time histories of a run recorded with options.record, as CSV:
 * time [s], ground accel [m/s2], drift_S [m], accel_S [m/s2] (absolute),
 * disp_S [m], vel_S [m/s] (relative) for every floor, then force_D [N], stroke_D [m], volt_D [V],
 * freq_D [N] (the LQR required force) for every device.  Written
 * atomically to path.  LF_EUSAGE when r was not recorded. */
int lf_building_write_csv(const char *path, const lf_building_result *r, const lf_ground *g,
                          lf_error *err);

/* PNG time histories into the folder dir (which must exist), each written
 * atomically: drift.png (inter-storey drift, controlled over
 * uncontrolled, both peaks marked and given with the reduction),
 * accel.png (absolute acceleration), displacement.png, devices.png (each
 * device's force–stroke loop, its force and the LQR required force
 * against time, its command voltage — for the switching rules its mean
 * over 0.5 s), energy.png (input, stored, structural damping and device
 * energy against time).  Every title names the control, the devices'
 * storeys and the record.  At most six storeys are drawn: the first, the
 * top one and the devices' storeys first; at most four devices.  r must
 * be recorded; unc (recorded, may be NULL) is drawn beside it.  record:
 * the record's name for the titles (may be NULL).  Not thread-safe
 * (PLplot). */
int lf_building_plots(const char *dir, const lf_building *b, const lf_building_result *r,
                      const lf_building_result *unc, const char *record, lf_error *err);

/* ======================================================== the thesis's study */

/* One case of Table 14 (or of the MFD–MR comparison). */
typedef struct lf_study_row {
    char layout[16]; /* the storeys with a device: "1", "1,2", "1,3" */
    char damper[8];  /* "mfd" or "mr" */
    lf_control control;
    double red_drift[2];     /* our reduction of the peak drift of storeys 1 and 3 [%] */
    double thesis[2];        /* Table 14's (NaN when the thesis has none) */
    double ground_red[2];    /* ours with every device anchored to the ground (the
                                E_f = e_i reading) [%]; NaN when not run */
    double peak_force;       /* the largest device force [N] */
    double mean_voltage;     /* of the first device [V] */
    lf_building_result *res; /* owned */
} lf_study_row;

typedef struct lf_study {
    size_t nrows;
    lf_study_row *rows;
    lf_building_result *uncontrolled; /* owned */
    /* MFD against the MR damper at storey 1, the thesis's measure
     * 100·(1 − d_MFD/d_MR) of the storey-1 peak drift [%]:
     * passive (Table 3: "negligible", < 1 %) and clipped (Table 7: 5.33 %) */
    double mfd_vs_mr[2], thesis_mfd_vs_mr[2];
    /* the passive MFD against the sliding one at storey 1 (Table 11:
     * "-13.65 %"), 100·(1 − d_passive/d_sliding) */
    double passive_vs_sliding, thesis_passive_vs_sliding;
    /* sensitivities, storey-1 and storey-3 reductions [%]: the passive
     * one-MFD case with Table 2's sigma0 read literally (5e10 N/m), and the
     * clipped one-MFD case with the LQR drift weight 5 mm and 1 mm */
    double sigma0_literal[2], q_soft[2], q_hard[2];
    /* the structure's damping: C = 0.02·K gives modal ratios zeta[3] (the
     * first three modes); the passive one-MFD case on the same building with
     * a tenth of it (C = 0.002·K): storey-1 and 3 reductions [%] and the
     * uncontrolled storey-1 peak drift [m] */
    double zeta[3], light[2], light_unc_drift1;
    double beta; /* C = beta·K [s] when stiffness-proportional, else NaN */
    /* the ideal LQR actuators at the three layouts (1, 1–2, 1–3): storey-1
     * and 3 reductions [%] and the largest actuator force [N]; and one at
     * storey 1 with the drift weight that brings its peak force to the
     * force reference (the rating, lqr.force_ref, within 0.5 %) */
    double active[3][2], active_force[3];
    double rated_drift_ref, rated_force, rated[2];
    /* the record scaled so that the uncontrolled building's largest floor
     * displacement is the thesis's 5 mm target (§5.2): the factor, the
     * PGA [m/s²] and the passive one-MFD case's reductions [%] */
    double target_scale, target_pga, target[2];
    double seconds;    /* wall time of the study */
    size_t nruns;      /* building runs made */
    double dt;         /* the step used for the MFD cases [s] */
    double control_dt; /* the controllers' sampling step [s] */
    double drift_ref;  /* the LQR drift weight used [m] */
    double force_ref;  /* the LQR force weight used [N] (the rating) */
    double k1;         /* storey-1 stiffness, Σ_j K[0][j] [N/m] */
} lf_study;

/* Runs every case of the thesis's Table 14 on structure s (≥ 3 floors)
 * under g: one MFD at storey 1, two at storeys 1 and 2, two at storeys 1
 * and 3; passive (full voltage), clipped and sliding; the MR damper
 * passive and clipped at storey 1; the uncontrolled building; and the
 * sensitivities and the active rows above (the damping only when s's C is
 * classical or stiffness-proportional to 1e-3, as the thesis's is to its
 * printed digits: C is then scaled by 0.1).  mfd must be an MFD, mr an MR damper (both
 * borrowed).  opt: the base options (control, record and storeys ignored;
 * NULL = defaults).  *out: owned by the caller (lf_study_free). */
int lf_study_thesis(const lf_structure *s, const lf_ground *g, const struct lf_device *mfd,
                    const struct lf_device *mr, const lf_building_options *opt, lf_study **out,
                    lf_error *err);

void lf_study_free(lf_study *st);

/* Our table beside the thesis's, the ideal LQR actuators, the controls
 * ranked per layout beside the thesis's ranking, then why they differ:
 * numbered notes with the figures that support them (the record and its
 * scaling, Table 2's units, the devices' placement, the unknown Q and R
 * and what the LQR bounds, the controller's unknown lag and gain, the
 * damping, the MR damper, the thesis's own inconsistencies). */
int lf_study_write_text(FILE *fp, const lf_study *st, const lf_ground *g, lf_error *err);

/* {"cases": [{"layout", "damper", "control", "reduction_drift_pct": [s1, s3],
 *   "thesis_pct": [s1, s3], "ground_anchored_pct": [s1, s3], "peak_device_force",
 *   "peak_drift": […]}], "uncontrolled": {"peak_drift", "peak_accel", "peak_disp"},
 *   "mfd_vs_mr_pct": {"passive", "clipped", "thesis_passive", "thesis_clipped"},
 *   "passive_vs_sliding_pct", "active": [{"layout", "reduction_drift_pct",
 *   "peak_force"}], "active_at_rating": {"drift_ref", "peak_force",
 *   "reduction_drift_pct"}, "sensitivity": {…}, "dt", "seconds"} */
int lf_study_write_json(FILE *fp, const lf_study *st, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
