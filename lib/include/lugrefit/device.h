/* lugrefit — devices: the friction element in a damper, stepped like a
 * material in a structural simulation.
 *
 * A device is a description (immutable once made) of one of:
 *
 *   LF_DEVICE_PASSIVE  a fitted parameter set ("lugre" or "lugre+EFFECTS",
 *                      any lugrefit-params/1 file) used as a passive damper:
 *                      F = F_friction;
 *   LF_DEVICE_MFD      the Modified Friction Device (SPEC §3, model "mfd" or
 *                      "mfd+EFFECTS"): a friction element whose levels follow
 *                      the command voltage, a parallel spring and dashpot:
 *                        F = F_friction(V) + k·x + c·v,
 *                      with Fc(V), Fs(V) = Fc, Fs × (r0 + (1 − r0)·u),
 *                      u = clamp(V_eff/vmax, 0, 1), r0 = drag0/Fc (the
 *                      residual drag at 0 V, default 0) — "voltage_law":
 *                      "linear"; V_eff follows the command through a
 *                      first-order lag dV_eff/dt = (V − V_eff)/tau_v
 *                      (tau_v = 0: no lag); σ0, σ1, σ2, vs do not depend
 *                      on the voltage (at 0 V the element's viscous σ2·v
 *                      remains; levels at 0 V without drag are held at 1e-12
 *                      of full, which keeps the exact update finite);
 *   LF_DEVICE_MR       the modified Bouc–Wen MR damper of Spencer, Dyke,
 *                      Sain & Carlson (1997), model "mr-bouc-wen":
 *                        F  = c1·ẏ + k1·(x − x0)
 *                        ż  = −γ|ẋ−ẏ|·z·|z|^(n−1) − β(ẋ−ẏ)|z|^n + A(ẋ−ẏ)
 *                        ẏ  = (α·z + c0·ẋ + k0·(x − y)) / (c0 + c1)
 *                        α = αa + αb·u, c1 = c1a + c1b·u, c0 = c0a + c0b·u
 *                        u̇  = −η·(u − V)
 *                      (SI: x, y, z, x0 in m; γ, β in m^−n).
 *
 * Its state is stepped in the style of a structural material (OpenSees'
 * UniaxialMaterial): a *trial* step from the *committed* state, repeated
 * as often as an equilibrium iteration needs, then commit (or revert):
 *
 *   lf_device_trial(s, dx, h, V, &F)   dx [m] the displacement increment
 *                                      from the committed state over a step
 *                                      of h [s] > 0; V [V] the command held
 *                                      over the step (ignored by passive
 *                                      devices);
 *   lf_device_commit(s)                the trial becomes the committed state;
 *   lf_device_revert(s)                the trial is discarded.
 *
 * The friction element's step is the exact zero-order hold of lf_replay
 * (the very same function, lib/replay): the velocity v = dx/h is held over
 * the step, the bristle state advanced in closed form from the committed
 * state, so stepping a device through a sampled stroke with dx = x[i] −
 * x[i−1] reproduces `lugrefit replay --between linear` to round-off.  The
 * voltage lag is advanced exactly (exponential), and the friction levels of
 * a step use the mean of V_eff over it; while V_eff moves, the step is cut
 * into equal sub-steps (dx and h divided: the same exact update, which
 * composes exactly while the levels are constant) so that the level changes
 * by at most 0.5 % in each (at most 1024).  The MR damper's ODE (z, y) is not
 * linear: it is advanced by classical RK4 on equal sub-steps, their number
 * chosen per step from the fastest rate of the Bouc–Wen equation at that
 * velocity (h_sub·λ ≤ 0.05, λ = n·(γ+β)^(1/n)·A^((n−1)/n)·(|v| + |ẏ|) +
 * (A·α + k0)/(c0 + c1), at most 20000 sub-steps), with u exact over each sub-step
 * (checked against GSL's rk8pd at tight tolerances in tests/test_device.c).
 *
 * Effects a step-by-step simulator cannot evaluate inside a step are
 * refused when the device is made (LF_EUSAGE, with the reason): a sensor
 * delay (it shifts the whole force record in time) and inertia (the
 * replay's acceleration is a central difference that needs the next
 * step's velocity; model the mass in the structure instead).
 *
 * Units are SI throughout.  The library never prints.
 */
#ifndef LUGREFIT_DEVICE_H
#define LUGREFIT_DEVICE_H

#include <stddef.h>

#include "lugrefit/params.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

struct lf_registry;

typedef enum lf_device_kind {
    LF_DEVICE_PASSIVE = 0,
    LF_DEVICE_MFD = 1,
    LF_DEVICE_MR = 2
} lf_device_kind;

/* The MFD's parts besides the friction element (SPEC §3). */
typedef struct lf_mfd_params {
    double k;      /* [N/m]   parallel spring, >= 0 */
    double c;      /* [N·s/m] parallel dashpot, >= 0 */
    double vmax;   /* [V]     full command voltage, > 0 */
    double tau_v;  /* [s]     first-order actuator lag, >= 0 (0: none) */
    double drag0;  /* [N]     Coulomb level left at 0 V, 0 <= drag0 <= Fc */
} lf_mfd_params;

/* The modified Bouc–Wen parameters (Spencer et al. 1997), SI. */
typedef struct lf_mr_params {
    double alpha_a; /* [N/m] */
    double alpha_b; /* [N/(m·V)] */
    double c0a;     /* [N·s/m] */
    double c0b;     /* [N·s/(m·V)] */
    double c1a;     /* [N·s/m] */
    double c1b;     /* [N·s/(m·V)] */
    double k0;      /* [N/m] */
    double k1;      /* [N/m]  accumulator stiffness */
    double x0;      /* [m]    initial displacement of k1 */
    double gamma;   /* [m^-n] */
    double beta;    /* [m^-n] */
    double A;       /* [1] */
    double n;       /* [1]    >= 1 */
    double eta;     /* [1/s]  voltage filter rate, > 0 */
    double vmax;    /* [V]    full command voltage, > 0 */
} lf_mr_params;

/* The MR parameter names in lf_mr_params order, their SI units (as written
 * in device files; "m^-n" is written with the value of n, e.g. "1/m^2"),
 * and the count.  Static storage. */
#define LF_MR_NPARAMS 15
extern const char *const lf_mr_param_names[LF_MR_NPARAMS];

/* An immutable device description.  Opaque. */
typedef struct lf_device lf_device;

/* Reads a device file: model "mfd[+EFFECTS]" or "mr-bouc-wen" (SPEC §3),
 * or any lugrefit-params/1 set (a passive device; a set with a top-level
 * "device" block {"k", "c", "vmax"[, "tau_v", "drag0"]}, as in
 * fits/thesis-table2-mfd200.json, is read as an MFD).  reg: the effect
 * registry the model is parsed against (NULL = the built-ins).  Returns a
 * new device (free with lf_device_free) or NULL with err filled:
 * LF_ENOINPUT (unreadable), LF_EDATA (bad JSON, "PATH:LINE:COL:", missing
 * or out-of-range values, naming the parameter), LF_EUSAGE (an effect a
 * simulator cannot step, with the reason). */
lf_device *lf_device_read(const char *path, const struct lf_registry *reg, lf_error *err);

/* Same, from a NUL-terminated string; `name` (may be NULL) is used in
 * messages. */
lf_device *lf_device_parse(const char *text, const char *name, const struct lf_registry *reg,
                           lf_error *err);

/* A passive device from a parameter set (copied; ps stays the caller's). */
lf_device *lf_device_passive_new(const lf_paramset *ps, lf_error *err);

/* An MFD from its friction element at full voltage (copied; its model must
 * be "lugre[+EFFECTS]") and the other parts (copied). */
lf_device *lf_device_mfd_new(const lf_paramset *friction, const lf_mfd_params *mp,
                             lf_error *err);

/* An MR damper (parameters copied and checked: LF_EDATA names a bad one). */
lf_device *lf_device_mr_new(const lf_mr_params *mr, lf_error *err);

/* NULL is a no-op.  States made from the device must be freed first. */
void lf_device_free(lf_device *d);

/* Accessors; d must not be NULL.  The pointers returned are owned by d and
 * live as long as it: lf_device_friction is NULL for an MR damper,
 * lf_device_mfd NULL unless an MFD, lf_device_mr NULL unless an MR damper.
 * lf_device_model: the model string of the file ("mfd+thermal",
 * "mr-bouc-wen", "lugre"); lf_device_vmax: 0 for a passive device. */
lf_device_kind lf_device_kind_of(const lf_device *d);
const char *lf_device_model(const lf_device *d);
double lf_device_vmax(const lf_device *d);
const lf_paramset *lf_device_friction(const lf_device *d);
const lf_mfd_params *lf_device_mfd(const lf_device *d);
const lf_mr_params *lf_device_mr(const lf_device *d);

/* Provenance for the file written: NOTE becomes parameters.NAME.from
 * (NAME a parameter of the device), and lf_device_set_block adds a
 * top-level object KEY from a JSON text (e.g. "scaling").  Both copy their
 * arguments; LF_EUSAGE for an unknown name or malformed JSON. */
int lf_device_set_note(lf_device *d, const char *name, const char *note, lf_error *err);
int lf_device_set_block(lf_device *d, const char *key, const char *json_text, lf_error *err);

/* The device as a device file (lugrefit-params/1, SI, each value with its
 * unit, notes and blocks included, unknown keys of a file read kept):
 * a malloc'd string the caller frees, or NULL.  lf_device_write writes it
 * atomically (LF_ECANTCREAT when it cannot). */
char *lf_device_dump(const lf_device *d, lf_error *err);
int lf_device_write(const lf_device *d, const char *path, lf_error *err);

/* ---- state and stepping ------------------------------------------------ */

/* A device's state (committed and trial).  Opaque; it points at the device,
 * which must outlive it.  Made at rest: x = 0, z = 0 (bristles relaxed),
 * y = 0 and u = 0 for the MR damper, V_eff = 0. */
typedef struct lf_device_state lf_device_state;

lf_device_state *lf_device_state_alloc(const lf_device *d, lf_error *err);
/* NULL is a no-op. */
void lf_device_state_free(lf_device_state *s);

/* Back to rest at displacement x0 [m] (bristles relaxed; the MR damper's
 * y = x0, z = 0) with the voltage state V_eff (and the MR filter u) at volt0
 * [V] (clamped to [0, vmax]); committed = trial. */
void lf_device_state_reset(lf_device_state *s, double x0, double volt0);

/* One trial step from the committed state: displacement increment dx [m]
 * over h [s], command volt [V] held over the step (clamped to [0, vmax];
 * ignored by passive devices).  *force (may be NULL) gets the device force
 * at the end of the step [N], positive in the direction of positive x.
 * LF_EDATA when h <= 0 or an argument is not finite (the trial is then
 * left as it was); LF_EINTERNAL if the result is not finite. */
int lf_device_trial(lf_device_state *s, double dx, double h, double volt, double *force);

/* The tangent dF/d(dx) [N/m] of the current trial step (same dx, h, volt),
 * by a central difference of two more trial evaluations (the trial itself
 * is unchanged).  0 when no trial has been made since the last commit. */
double lf_device_tangent(lf_device_state *s);

/* The trial becomes the committed state. */
void lf_device_commit(lf_device_state *s);

/* The trial is discarded: trial = committed. */
void lf_device_revert(lf_device_state *s);

/* What a state holds, for output and recorders. */
typedef struct lf_device_vars {
    double x;        /* [m]   displacement */
    double v;        /* [m/s] velocity over the last step (dx/h) */
    double force;    /* [N]   device force */
    double friction; /* [N]   the friction element's part (MFD, passive);
                        the Bouc–Wen part α·z for the MR damper */
    double z;        /* [m]   bristle deflection (LuGre) or Bouc–Wen z */
    double y;        /* [m]   MR internal displacement y (0 otherwise) */
    double volt_eff; /* [V]   V_eff (MFD) or u (MR); 0 for passive */
} lf_device_vars;

/* trial = 1: the trial state; 0: the committed one.  s, out not NULL. */
void lf_device_get(const lf_device_state *s, int trial, lf_device_vars *out);

/* ---- loops under a sine (Figures 35–36 of the thesis) ------------------- */

typedef struct lf_loops_options {
    double amplitude;  /* [m]  stroke amplitude (default 0.0152) */
    double frequency;  /* [Hz] (default 0.66) */
    double rate;       /* [Hz] steps per second (default 2000) */
    size_t cycles;     /* 0 (default): run from rest until the cycle has settled
                          (below), at most max_cycles; N >= 1: exactly N cycles.
                          The last cycle run is recorded. */
    double settle;     /* a cycle has settled when its peak force and its
                          dissipated energy differ from the previous cycle's by
                          less than this, relative (default 1e-5); checked from
                          the third cycle on */
    size_t max_cycles; /* with cycles = 0: the most cycles run (default 500) */
} lf_loops_options;

/* Fills the defaults above. */
void lf_loops_default_options(lf_loops_options *o);

/* One loop: the device at a constant command voltage under
 * x(t) = amplitude·sin(2π·frequency·t), started at rest; arrays hold the
 * last cycle run (n samples, owned by the loop: free with lf_loop_free;
 * t from the start of that cycle, its first sample the end of the cycle
 * before, or the state at rest for a single cycle). */
typedef struct lf_loop {
    double volt;       /* [V] command */
    size_t n;
    double *t, *x, *v, *F; /* [s], [m], [m/s] (step velocity dx/h), [N] */
    double fmax, fmin; /* [N] largest and smallest force over the cycle */
    double peak;       /* [N] max |F| over the cycle */
    double energy;     /* [J] dissipated per cycle: the loop area, Σ ½(F_i + F_{i−1})·Δx_i */
    size_t cycles;     /* cycles run from rest (the recorded one the last) */
    double change;     /* largest relative change of peak and energy from the cycle
                          before (NaN after one cycle) */
    int settled;       /* 1: change < settle (always checked, also for a fixed
                          count); 0: not (the loop is still drifting) */
} lf_loop;

/* Runs one loop (o may be NULL: defaults).  LF_EDATA for bad options
 * (amplitude, frequency, rate not positive and finite; fewer than 8 or
 * more than 5e7 steps per cycle; settle not positive).  Without settling
 * in max_cycles it still returns LF_OK, with settled = 0. */
int lf_device_loop(const lf_device *d, double volt, const lf_loops_options *o, lf_loop *out,
                   lf_error *err);

/* Frees the arrays of a loop (not the struct).  NULL is a no-op. */
void lf_loop_free(lf_loop *l);

/* Draws loops side by side like the thesis's Figures 35–36: force against
 * displacement (left) and against velocity (right), one line per loop,
 * labelled by its voltage and its percentage of vmax ("passive" when
 * vmax <= 0), into a
 * PNG at path (written atomically).  title may be NULL.  LF_ECANTCREAT when
 * the file cannot be created, LF_EINTERNAL without PLplot's cairo driver.
 * Not thread-safe (PLplot). */
int lf_plot_loops(const char *path, const lf_loop *loops, size_t n, double vmax,
                  const char *title, lf_error *err);

/* ---- the similarity law (lugrefit scale) -------------------------------- */

/* Scale factors from a tested device to another one: force λF, length λx,
 * velocity λv (time λt = λx/λv).  A quantity of SI dimension
 * N^a·m^b·s^c scales by λF^a·λx^b·λt^c (J = N·m, W = N·m/s, kg = N·s²/m;
 * V and plain numbers are not scaled). */
typedef struct lf_scale_factors {
    double force;    /* λF > 0 */
    double length;   /* λx > 0 (1: pre-sliding displacement kept) */
    double velocity; /* λv > 0 (1: the same velocities) */
} lf_scale_factors;

/* The factor for a parameter of SI unit `unit` (as written in parameter
 * files: "N/m", "N.s/m", "1/J", "s/m", "1/m^2", "N/(m.V)", …).  LF_EUSAGE
 * for a unit it cannot read. */
int lf_scale_unit_factor(const char *unit, const lf_scale_factors *f, double *factor,
                         lf_error *err);

/* A new parameter set (same model) with every parameter multiplied by the
 * factor of its unit: σ0 by λF/λx, σ1 and σ2 by λF/λv, Fc and Fs by λF, vs
 * by λv, effect parameters likewise (fade [1/J] by 1/(λF·λx), tau [s] by
 * λt, gap [m] by λx, …).  With factors 1 it is the identity, bit for bit.
 * Uncertainty fields are not carried over.  LF_EDATA if a scaled value
 * leaves the model's bounds (naming it). */
lf_paramset *lf_scale_params(const lf_paramset *ps, const lf_scale_factors *f, lf_error *err);

/* The peak of k·x + c·v over x = A·sin(ωt): sqrt((k·A)² + (c·A·ω)²) [N]. */
double lf_scale_kc_peak(double k, double c, double amplitude, double frequency);

/* The rating test of a device: the peak |F| [N] of its loop (lf_device_loop
 * with o; NULL: the defaults, the thesis's 0.0152 m, 0.66 Hz sine, the
 * settled cycle) at full voltage (*peak_full) and at 0 V (*peak_zero).  A
 * passive device gives the same loop twice. */
int lf_device_rating(const lf_device *d, const lf_loops_options *o, double *peak_full,
                     double *peak_zero, lf_error *err);

/* An MFD designed from a fitted friction element (lugrefit scale): the
 * element scaled by the similarity law (f), its parts, and what the rating
 * test must show.  Fill with lf_mfd_design_init, set what is given, then
 * lf_mfd_design_solve. */
typedef struct lf_mfd_design {
    const lf_paramset *element;  /* the fitted element ("lugre[+EFFECTS]"), not owned */
    const lf_mfd_params *from;   /* NULL, or the parts of the MFD the element came from:
                                    a part left NAN below is that device's, scaled by the
                                    law (k by λF/λx, c by λF/λv, tau_v by λt, drag0 by
                                    λF; vmax kept); not owned */
    lf_scale_factors f;          /* λx, λv as given; λF as given, or solved (rating) */
    lf_mfd_params parts;         /* each part given, or NAN: from `from` (else k = c =
                                    tau_v = drag0 = 0, vmax = 12 V) */
    const double *base;          /* NULL, or LF_P_NBASE values that replace the scaled
                                    element's base parameters (NAN keeps one): a preset
                                    such as the thesis's Table 2; not owned */
    double rating;               /* NAN, or the peak [N] the rating test must show at
                                    full voltage: λF is solved for it */
    double zero_volt_force;      /* NAN, or the peak [N] it must show at 0 V: k and c
                                    are solved (the one of them left NAN, or both with
                                    k = kc_ratio·c when both are NAN) */
    double kc_ratio;             /* [1/s] k/c when both are solved (default 2, Table 2) */
    lf_loops_options test;       /* the rating test (default: lf_loops_default_options) */
    /* results of lf_mfd_design_solve */
    lf_mfd_params parts_made;    /* the parts of the device made */
    double peak_full, peak_zero; /* [N] its rating test, measured (lf_device_rating) */
} lf_mfd_design;

void lf_mfd_design_init(lf_mfd_design *ds, const lf_paramset *element);

/* Makes the device: λF solved (rating: the peak at vmax, monotone in λF, by
 * a bracketed regula falsi to 1e-9 relative), k and c solved likewise for
 * zero_volt_force at each λF, and the device's rating test measured.
 * Returns a new device (free with lf_device_free) or NULL: LF_EUSAGE with
 * the reason when a target cannot be met (the spring, dashpot and σ2·v
 * alone exceed it), LF_EDATA when a scaled value leaves its bounds. */
lf_device *lf_mfd_design_solve(lf_mfd_design *ds, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
