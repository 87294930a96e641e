/* The bounded least-squares backends (lib/fit/lsq.h): Ceres and NLopt.
 *
 * Certified problems: NIST StRD nonlinear regression from the NIST start
 * values — Misra1a (lower difficulty), Thurber, MGH09, BoxBOD (higher).
 * Tolerances (relative):
 *   Ceres, default options          parameters 1e-6 (MGH09 3e-6), SSR 1e-8
 *   Ceres, tolerances 1e-15         parameters 2e-7,              SSR 1e-10
 *   NLopt local, Misra1a            parameters 1e-5,              SSR 1e-9
 *     (LN_BOBYQA scaled and unscaled; LD_LBFGS, LN_SBPLX, LD_SLSQP,
 *     LN_NELDERMEAD, LD_TNEWTON_PRECOND_RESTART, LD_VAR2, LN_PRAXIS in
 *     variables scaled to order one, as the fit driver's are)
 *   NLopt local, MGH09              parameters 1e-3,              SSR 1e-7
 *     (its b2..b4 have standard errors of 60-100 %)
 *   NLopt global, bounded boxes     parameters 1e-5,              SSR 1e-8
 *     (GN_DIRECT_L, GN_CRS2_LM, G_MLSL_LDS, GN_MLSL_LDS, GN_ISRES on
 *     BoxBOD around its hard start (1, 1) and on scaled Misra1a; 20000
 *     evaluations, fixed seed)
 * Also: Rosenbrock as least squares (zero residual); bounds (an optimum
 * outside the box ends on the bound, a variable pinned by lo = hi, all
 * pinned); the callback contract — > 0 rejects a trial point (every
 * backend walks around a rejected region that the first step lands in),
 * NaN / huge residuals returned with status 0 count as rejected, < 0 is
 * fatal (LF_EINTERNAL, u unchanged, no call after the fatal one, also from
 * inside MLSL's and AUGLAG's local optimisers), a Jacobian rejected at an
 * accepted Ceres point ends the run at the best point so far; budgets;
 * usage errors (unknown or uncompiled algorithm names, global algorithms
 * without finite bounds or budget, a start outside the bounds or
 * rejected); and that nothing reaches stdout or stderr (both redirected to
 * a file around solves taking each of these paths).
 *
 * Throughout, final_cost must be ½ Σ r² at the returned u (recomputed
 * here) and u must lie within the bounds; for the certified runs the
 * summary's evaluation counts must be the callback's own. */
#include "testutil.h"

#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fit/lsq.h"

/* ------------------------------------------------------------ problems */

struct tctx;
/* f = the model at observation i, df[p] its derivatives (df may be NULL). */
typedef void (*model_fn)(const struct tctx *c, size_t i, const double *b, double *f,
                         double *df);

typedef struct tctx {
    size_t n, p;
    const double *x, *y;
    model_fn model;
    const double *scale;     /* non-NULL: the variables are u = b / scale */
    /* contract hooks */
    int reject_var;          /* >= 0: reject u[reject_var] in (reject_lo, reject_hi) */
    double reject_lo, reject_hi;
    int fatal_after;         /* > 0: return -7 from this call on (counting calls, or
                                only Jacobian calls when fatal_on_jacobian) */
    int fatal_on_jacobian;
    int reject_jacobian_after; /* > 0: reject Jacobian requests after this many */
    int nan_var;             /* >= 0: r[0] = bad_value (NaN unless set; status 0!) and a
                                flat Jacobian row when u[nan_var] < nan_below */
    double nan_below, bad_value;
    int plateau_after;       /* > 0: from this call on, r = (bad_value, 0, ...), J = 0 */
    /* counters */
    int calls, jacobian_calls, rejected, jacobian_rejected, fatal_fired, calls_after_fatal;
    int nan_hits;
} tctx;

static void ctx_init(tctx *c, size_t n, size_t p, const double *x, const double *y,
                     model_fn model)
{
    memset(c, 0, sizeof *c);
    c->n = n;
    c->p = p;
    c->x = x;
    c->y = y;
    c->model = model;
    c->reject_var = -1;
    c->nan_var = -1;
}

static int t_eval(void *vctx, const double *u, double *r, double *J)
{
    tctx *c = vctx;
    size_t i;
    if (c->fatal_fired)
        c->calls_after_fatal++;
    c->calls++;
    if (J)
        c->jacobian_calls++;
    if (c->fatal_after > 0 &&
        (c->fatal_on_jacobian ? (J && c->jacobian_calls >= c->fatal_after)
                              : c->calls >= c->fatal_after)) {
        c->fatal_fired = 1;
        return -7;
    }
    if (c->reject_var >= 0 && u[c->reject_var] > c->reject_lo &&
        u[c->reject_var] < c->reject_hi) {
        c->rejected++;
        return 1;
    }
    if (J && c->reject_jacobian_after > 0 && c->jacobian_calls > c->reject_jacobian_after) {
        c->jacobian_rejected++;
        return 1;
    }
    if (c->plateau_after > 0 && c->calls >= c->plateau_after) {
        memset(r, 0, c->n * sizeof *r);
        r[0] = c->bad_value;
        if (J)
            memset(J, 0, c->n * c->p * sizeof *J);
        return 0;
    }
    if (c->scale) {
        double b[8];
        size_t j;
        assert_true(c->p <= 8);
        for (j = 0; j < c->p; j++)
            b[j] = u[j] * c->scale[j];
        for (i = 0; i < c->n; i++) {
            double f;
            c->model(c, i, b, &f, J ? J + i * c->p : NULL);
            r[i] = f - (c->y ? c->y[i] : 0.0);
            for (j = 0; J && j < c->p; j++)
                J[i * c->p + j] *= c->scale[j];
        }
    } else {
        for (i = 0; i < c->n; i++) {
            double f;
            c->model(c, i, u, &f, J ? J + i * c->p : NULL);
            r[i] = f - (c->y ? c->y[i] : 0.0);
        }
    }
    if (c->nan_var >= 0 && u[c->nan_var] < c->nan_below) {
        c->nan_hits++;
        r[0] = c->bad_value != 0.0 ? c->bad_value : NAN;
        if (J)
            memset(J, 0, c->p * sizeof *J);
    }
    return 0;
}

/* Σ r² at u, without touching the counters. */
static double ssr_at(const tctx *c0, const double *u)
{
    tctx c = *c0;
    double r[64], s = 0.0;
    size_t i;
    assert_true(c.n <= 64);
    c.fatal_after = 0;
    c.reject_var = -1;
    c.nan_var = -1;
    assert_int_equal(t_eval(&c, u, r, NULL), 0);
    for (i = 0; i < c.n; i++)
        s += r[i] * r[i];
    return s;
}

static lf_lsq_problem make_problem(tctx *c, const double *lo, const double *hi)
{
    lf_lsq_problem pb;
    pb.nres = c->n;
    pb.nu = c->p;
    pb.lo = lo;
    pb.hi = hi;
    pb.eval = t_eval;
    pb.ctx = c;
    return pb;
}

/* NIST Misra1a: y = b1*(1-exp(-b2*x)), 14 observations. */
static const double MISRA1A_X[14] = {77.6,  114.9, 141.1, 190.8, 239.9, 289.0, 332.8,
                                     378.4, 434.8, 477.3, 536.8, 593.1, 689.1, 760.0};
static const double MISRA1A_Y[14] = {10.07, 14.73, 17.94, 23.93, 29.61, 35.18, 40.02,
                                     44.82, 50.76, 55.05, 61.01, 66.40, 75.47, 81.78};
static const double MISRA1A_B[2] = {2.3894212918E+02, 5.5015643181E-04};
static const double MISRA1A_SSR = 1.2455138894E-01;

/* NIST BoxBOD: the same model, 6 observations. */
static const double BOXBOD_X[6] = {1, 2, 3, 5, 7, 10};
static const double BOXBOD_Y[6] = {109, 149, 149, 191, 213, 224};
static const double BOXBOD_B[2] = {2.1380940889E+02, 5.4723748542E-01};
static const double BOXBOD_SSR = 1.1680088766E+03;

static void m_exp1(const tctx *c, size_t i, const double *b, double *f, double *df)
{
    double x = c->x[i], e = exp(-b[1] * x);
    *f = b[0] * (1.0 - e);
    if (df) {
        size_t j;
        df[0] = 1.0 - e;
        df[1] = b[0] * x * e;
        for (j = 2; j < c->p; j++) /* unused extra variables (rank deficiency) */
            df[j] = 0.0;
    }
}

/* NIST MGH09 (Kowalik & Osborne): y = b1*(x²+x*b2) / (x²+x*b3+b4). */
static const double MGH09_X[11] = {4.0, 2.0, 1.0, 0.5, 0.25, 0.167, 0.125, 0.1,
                                   0.0833, 0.0714, 0.0625};
static const double MGH09_Y[11] = {0.1957, 0.1947, 0.1735, 0.1600, 0.0844, 0.0627,
                                   0.0456, 0.0342, 0.0323, 0.0235, 0.0246};
static const double MGH09_B[4] = {1.9280693458E-01, 1.9128232873E-01, 1.2305650693E-01,
                                  1.3606233068E-01};
static const double MGH09_SSR = 3.0750560385E-04;

static void m_mgh09(const tctx *c, size_t i, const double *b, double *f, double *df)
{
    double x = c->x[i], num = x * x + x * b[1], den = x * x + x * b[2] + b[3];
    *f = b[0] * num / den;
    if (df) {
        df[0] = num / den;
        df[1] = b[0] * x / den;
        df[2] = -b[0] * num * x / (den * den);
        df[3] = -b[0] * num / (den * den);
    }
}

/* NIST Thurber: y = (b1 + b2 x + b3 x² + b4 x³) / (1 + b5 x + b6 x² + b7 x³). */
static const double THURBER_X[37] = {
    -3.067, -2.981, -2.921, -2.912, -2.840, -2.797, -2.702, -2.699, -2.633, -2.481,
    -2.363, -2.322, -1.501, -1.460, -1.274, -1.212, -1.100, -1.046, -0.915, -0.714,
    -0.566, -0.545, -0.400, -0.309, -0.109, -0.103, 0.010,  0.119,  0.377,  0.790,
    0.963,  1.006,  1.115,  1.572,  1.841,  2.047,  2.200};
static const double THURBER_Y[37] = {
    80.574,   84.248,   87.264,   87.195,   89.076,   89.608,   89.868,   90.101,
    92.405,   95.854,   100.696,  101.060,  401.672,  390.724,  567.534,  635.316,
    733.054,  759.087,  894.206,  990.785,  1090.109, 1080.914, 1122.643, 1178.351,
    1260.531, 1273.514, 1288.339, 1327.543, 1353.863, 1414.509, 1425.208, 1421.384,
    1442.962, 1464.350, 1468.705, 1447.894, 1457.628};
static const double THURBER_B[7] = {1.2881396800E+03, 1.4910792535E+03, 5.8323836877E+02,
                                    7.5416644291E+01, 9.6629502864E-01, 3.9797285797E-01,
                                    4.9727297349E-02};
static const double THURBER_SSR = 5.6427082397E+03;

static void m_thurber(const tctx *c, size_t i, const double *b, double *f, double *df)
{
    double x = c->x[i], x2 = x * x, x3 = x2 * x;
    double num = b[0] + b[1] * x + b[2] * x2 + b[3] * x3;
    double den = 1.0 + b[4] * x + b[5] * x2 + b[6] * x3;
    *f = num / den;
    if (df) {
        double q = num / (den * den);
        df[0] = 1.0 / den;
        df[1] = x / den;
        df[2] = x2 / den;
        df[3] = x3 / den;
        df[4] = -q * x;
        df[5] = -q * x2;
        df[6] = -q * x3;
    }
}

/* Rosenbrock as least squares: r = (10 (u1 - u0²), 1 - u0). */
/* A flat, curved valley under noise: r_0 = 10·(b1 − b0²) (the valley
 * b1 = b0²), r_1 = 0.05·(1 − b0) (its slope toward (1, 1), shallow), and
 * n − 2 residuals of a fixed "noise" pattern of rms 1 that no parameter
 * moves.  Levenberg–Marquardt crawls along the parabola. */
static void m_valley(const tctx *c, size_t i, const double *b, double *f, double *df)
{
    (void)c;
    if (df)
        df[0] = df[1] = 0.0;
    if (i == 0) {
        *f = 10.0 * (b[1] - b[0] * b[0]);
        if (df) {
            df[0] = -20.0 * b[0];
            df[1] = 10.0;
        }
    } else if (i == 1) {
        *f = 0.05 * (1.0 - b[0]);
        if (df)
            df[0] = -0.05;
    } else {
        *f = sqrt(2.0) * sin(0.7 * (double)i); /* rms ≈ 1 */
    }
}

static void m_rosenbrock(const tctx *c, size_t i, const double *b, double *f, double *df)
{
    (void)c;
    if (i == 0) {
        *f = 10.0 * (b[1] - b[0] * b[0]);
        if (df) {
            df[0] = -20.0 * b[0];
            df[1] = 10.0;
        }
    } else {
        *f = 1.0 - b[0];
        if (df) {
            df[0] = -1.0;
            df[1] = 0.0;
        }
    }
}

/* r = (atan u, 0.1): Gauss–Newton from u = 1.5 overshoots to -1.69. */
static void m_atan(const tctx *c, size_t i, const double *b, double *f, double *df)
{
    (void)c;
    if (i == 0) {
        *f = atan(b[0]);
        if (df)
            df[0] = 1.0 / (1.0 + b[0] * b[0]);
    } else {
        *f = 0.1;
        if (df)
            df[0] = 0.0;
    }
}

/* r = u - target (targets outside the box [0,1]²). */
static const double SHIFT_T[2] = {3.0, -2.0};
static void m_shift(const tctx *c, size_t i, const double *b, double *f, double *df)
{
    (void)c;
    *f = b[i] - SHIFT_T[i];
    if (df) {
        df[0] = i == 0 ? 1.0 : 0.0;
        df[1] = i == 1 ? 1.0 : 0.0;
    }
}

/* ------------------------------------------------------------- checks */

static void check_rel(const char *what, double got, double want, double tol)
{
    if (!tu_close_rel(got, want, tol))
        fail_msg("%s: got %.12g, want %.12g (rel. error %.3g > %.3g)", what, got, want,
                 fabs(got - want) / fmax(fabs(want), 1e-300), tol);
}

/* The summary agrees with u, and u is inside the bounds. */
static void check_consistent(const tctx *c, const lf_lsq_problem *pb, const double *u,
                             const lf_lsq_summary *s)
{
    size_t j;
    for (j = 0; j < pb->nu; j++)
        if ((pb->lo && !(u[j] >= pb->lo[j])) || (pb->hi && !(u[j] <= pb->hi[j])))
            fail_msg("u[%zu] = %.17g is outside [%.17g, %.17g] (%s)", j, u[j],
                     pb->lo ? pb->lo[j] : -HUGE_VAL, pb->hi ? pb->hi[j] : HUGE_VAL, s->message);
    check_rel("final_cost = ½ Σ r²(u)", s->final_cost, 0.5 * ssr_at(c, u), 1e-12);
    assert_true(s->final_cost <= s->initial_cost);
    assert_true(s->evaluations > 0);
    assert_true(s->message[0] != '\0');
}

static void check_certified(const char *name, const double *u, const double *cert, size_t p,
                            double ssr, double ssr_cert, double tol_b, double tol_ssr)
{
    char what[96];
    size_t j;
    for (j = 0; j < p; j++) {
        snprintf(what, sizeof what, "%s b%zu", name, j + 1);
        check_rel(what, u[j], cert[j], tol_b);
    }
    snprintf(what, sizeof what, "%s SSR", name);
    check_rel(what, ssr, ssr_cert, tol_ssr);
}

/* Solves a NIST problem from start with Ceres and checks it. */
static void ceres_certified(const char *name, size_t n, size_t p, const double *x,
                            const double *y, model_fn model, const double *start,
                            const double *cert, double ssr_cert, int tight, double tol_b)
{
    tctx c;
    lf_lsq_problem pb;
    lf_lsq_options opt;
    lf_lsq_summary s;
    lf_error err;
    double u[8];
    int rc;

    ctx_init(&c, n, p, x, y, model);
    pb = make_problem(&c, NULL, NULL);
    lf_lsq_default_options(&opt);
    memcpy(u, start, p * sizeof *u);
    if (tight) /* 1e-15: as far as double precision takes these problems */
        opt.function_tolerance = opt.parameter_tolerance = 1e-15;
    rc = lf_lsq_ceres(&pb, &opt, u, &s, &err);
    if (rc != LF_OK)
        fail_msg("%s: %s", name, err.msg);
    if (!s.converged)
        fail_msg("%s: not converged: %s", name, s.message);
    check_consistent(&c, &pb, u, &s);
    check_certified(name, u, cert, p, 2.0 * s.final_cost, ssr_cert, tol_b, tight ? 1e-10 : 1e-8);
    assert_true(s.iterations > 0);
    assert_true(s.jacobian_evaluations > 0 && s.jacobian_evaluations <= s.evaluations);
    assert_int_equal(s.evaluations, c.calls);
    assert_int_equal(s.jacobian_evaluations, c.jacobian_calls);
    check_rel("initial_cost", s.initial_cost, 0.5 * ssr_at(&c, start), 1e-12);
}

/* ---------------------------------------------------------- capturing */

typedef struct {
    int saved_out, saved_err, fd;
    char path[4096];
} capture;

static void capture_begin(capture *cap)
{
    snprintf(cap->path, sizeof cap->path, "%s/out.txt", tu_tmpdir());
    fflush(stdout);
    fflush(stderr);
    cap->fd = open(cap->path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    assert_true(cap->fd >= 0);
    cap->saved_out = dup(1);
    cap->saved_err = dup(2);
    assert_true(cap->saved_out >= 0 && cap->saved_err >= 0);
    assert_true(dup2(cap->fd, 1) >= 0 && dup2(cap->fd, 2) >= 0);
}

/* Restores the streams; returns the number of bytes written meanwhile and
 * copies the start of them to text. */
static long capture_end(capture *cap, char *text, size_t size)
{
    struct stat st;
    FILE *fp;
    size_t got = 0;
    fflush(stdout);
    fflush(stderr);
    dup2(cap->saved_out, 1);
    dup2(cap->saved_err, 2);
    close(cap->saved_out);
    close(cap->saved_err);
    close(cap->fd);
    assert_int_equal(stat(cap->path, &st), 0);
    text[0] = '\0';
    fp = fopen(cap->path, "rb");
    if (fp) {
        got = fread(text, 1, size - 1, fp);
        text[got] = '\0';
        fclose(fp);
    }
    unlink(cap->path);
    return (long)st.st_size;
}

/* -------------------------------------------------------------- tests */

static void test_default_options(void **state)
{
    lf_lsq_options opt;
    (void)state;
    memset(&opt, 0xff, sizeof opt);
    lf_lsq_default_options(&opt);
    assert_int_equal(opt.max_iterations, 200);
    assert_true(opt.function_tolerance == 1e-12);
    assert_true(opt.gradient_tolerance == 1e-14);
    assert_true(opt.parameter_tolerance == 1e-10);
    assert_int_equal(opt.max_evaluations, 20000);
    assert_true(opt.max_seconds == 0.0);
    assert_int_equal(opt.threads, 1);
    lf_lsq_default_options(NULL); /* no-op */
}

static void test_ceres_misra1a(void **state)
{
    const double start1[2] = {500, 1e-4}, start2[2] = {250, 5e-4};
    (void)state;
    ceres_certified("Misra1a/start1", 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1, start1,
                    MISRA1A_B, MISRA1A_SSR, 0, 1e-6);
    ceres_certified("Misra1a/start2", 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1, start2,
                    MISRA1A_B, MISRA1A_SSR, 0, 1e-6);
    ceres_certified("Misra1a/start1/tight", 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1, start1,
                    MISRA1A_B, MISRA1A_SSR, 1, 2e-7);
}

static void test_ceres_thurber(void **state)
{
    const double start1[7] = {1000, 1000, 400, 40, 0.7, 0.3, 0.03};
    const double start2[7] = {1300, 1500, 500, 75, 1, 0.4, 0.05};
    (void)state;
    ceres_certified("Thurber/start1", 37, 7, THURBER_X, THURBER_Y, m_thurber, start1,
                    THURBER_B, THURBER_SSR, 0, 1e-6);
    ceres_certified("Thurber/start2", 37, 7, THURBER_X, THURBER_Y, m_thurber, start2,
                    THURBER_B, THURBER_SSR, 0, 1e-6);
    ceres_certified("Thurber/start1/tight", 37, 7, THURBER_X, THURBER_Y, m_thurber, start1,
                    THURBER_B, THURBER_SSR, 1, 2e-7);
}

static void test_ceres_mgh09(void **state)
{
    const double start2[4] = {0.25, 0.39, 0.415, 0.39};
    (void)state;
    /* b2..b4 have standard errors of 60-100 %: the default tolerances stop
     * 1.5e-6 from the certified b2 */
    ceres_certified("MGH09/start2", 11, 4, MGH09_X, MGH09_Y, m_mgh09, start2, MGH09_B,
                    MGH09_SSR, 0, 3e-6);
    ceres_certified("MGH09/start2/tight", 11, 4, MGH09_X, MGH09_Y, m_mgh09, start2, MGH09_B,
                    MGH09_SSR, 1, 2e-7);
}

static void test_ceres_boxbod(void **state)
{
    const double start2[2] = {100, 0.75};
    (void)state;
    /* From start 1 (1, 1) Levenberg–Marquardt walks off to b2 -> inf, where
     * the model is the constant b1 = mean(y) = 172.5 (a known trap); the
     * global test below finds the certified point from there. */
    ceres_certified("BoxBOD/start2", 6, 2, BOXBOD_X, BOXBOD_Y, m_exp1, start2, BOXBOD_B,
                    BOXBOD_SSR, 0, 1e-6);
    ceres_certified("BoxBOD/start2/tight", 6, 2, BOXBOD_X, BOXBOD_Y, m_exp1, start2,
                    BOXBOD_B, BOXBOD_SSR, 1, 2e-7);
}

/* Rosenbrock: a zero-residual solution at (1, 1). */
static void test_rosenbrock(void **state)
{
    static const char *const algs[] = {"ceres", "LN_BOBYQA", "LD_LBFGS", "LD_SLSQP"};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof algs / sizeof *algs; k++) {
        tctx c;
        lf_lsq_problem pb;
        lf_lsq_options opt;
        lf_lsq_summary s;
        lf_error err;
        double u[2] = {-1.2, 1.0};
        int rc;
        ctx_init(&c, 2, 2, NULL, NULL, m_rosenbrock);
        pb = make_problem(&c, NULL, NULL);
        lf_lsq_default_options(&opt);
        rc = k == 0 ? lf_lsq_ceres(&pb, &opt, u, &s, &err)
                    : lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err);
        if (rc != LF_OK)
            fail_msg("%s: %s", algs[k], err.msg);
        check_consistent(&c, &pb, u, &s);
        if (fabs(u[0] - 1.0) > 1e-5 || fabs(u[1] - 1.0) > 1e-5 || s.final_cost > 1e-12)
            fail_msg("Rosenbrock/%s: u = (%.9g, %.9g), cost %g (%s)", algs[k], u[0], u[1],
                     s.final_cost, s.message);
        check_rel("Rosenbrock initial cost", s.initial_cost, 0.5 * 24.2, 1e-12);
    }
}

/* The stall rule: along a flat, curved valley Ceres stops once 10 accepted
 * steps lowered Σ r² by less than stall_variances residual variances —
 * converged, in far fewer iterations, at a sum of squares that the full
 * run lowers by less than 0.1 variances. */
static void test_stall(void **state)
{
    tctx c;
    lf_lsq_problem pb;
    lf_lsq_options opt;
    lf_lsq_summary full, st;
    lf_error err;
    double u_full[2] = {-1.5, 2.25}, u_st[2] = {-1.5, 2.25}, var;
    const size_t n = 62;
    (void)state;
    ctx_init(&c, n, 2, NULL, NULL, m_valley);
    pb = make_problem(&c, NULL, NULL);
    lf_lsq_default_options(&opt);
    assert_true(opt.stall_variances == 0.0); /* off by default */
    assert_int_equal(opt.stall_window, 10);
    opt.max_iterations = 5000;
    if (lf_lsq_ceres(&pb, &opt, u_full, &full, &err) != LF_OK)
        fail_msg("%s", err.msg);
    check_consistent(&c, &pb, u_full, &full);
    assert_true(full.converged);
    opt.stall_variances = 1e-2;
    ctx_init(&c, n, 2, NULL, NULL, m_valley);
    if (lf_lsq_ceres(&pb, &opt, u_st, &st, &err) != LF_OK)
        fail_msg("%s", err.msg);
    check_consistent(&c, &pb, u_st, &st);
    var = 2.0 * st.final_cost / (double)(n - 2);
    print_message("  valley: %d iterations to (%.4g, %.4g) without the stall rule, %d with it "
                  "to (%.4g, %.4g); the rest lowers the SSR by %.3g variances (%s)\n",
                  full.iterations, u_full[0], u_full[1], st.iterations, u_st[0], u_st[1],
                  2.0 * (st.final_cost - full.final_cost) / var, st.message);
    assert_true(st.converged);
    assert_non_null(strstr(st.message, "converged: the last 10 steps"));
    assert_true(st.iterations >= 10);
    assert_true(2 * st.iterations < full.iterations);
    assert_true(2.0 * (st.final_cost - full.final_cost) < 0.1 * var);
    /* a bad value is a usage error */
    opt.stall_variances = -1.0;
    assert_int_equal(lf_lsq_ceres(&pb, &opt, u_st, &st, &err), LF_EUSAGE);
}

/* Misra1a with NLopt's local algorithms, in variables scaled to order one
 * (u = b / (100, 1e-4), as the fit driver's log-parameters are) and, for
 * the derivative-free ones, which rescale internally, also unscaled.
 * Names in any case, with or without the NLOPT_ prefix. */
static const double MISRA1A_SCALE[2] = {100.0, 1e-4};

static void test_nlopt_local_certified(void **state)
{
    static const struct {
        const char *name;
        int scaled;
    } runs[] = {{"LN_BOBYQA", 1},  {"LN_BOBYQA", 0},      {"LD_LBFGS", 1},
                {"ln_bobyqa", 1},  {"NLOPT_LD_LBFGS", 1}, {"nlopt_ln_sbplx", 1},
                {"LD_SLSQP", 1},   {"LN_NELDERMEAD", 1},
                {"LD_TNEWTON_PRECOND_RESTART", 1}, {"LD_VAR2", 1}, {"LN_PRAXIS", 1}};
    const double start1[2] = {500, 1e-4};
    size_t k, j;
    (void)state;
    for (k = 0; k < sizeof runs / sizeof *runs; k++) {
        tctx c;
        lf_lsq_problem pb;
        lf_lsq_options opt;
        lf_lsq_summary s;
        lf_error err;
        double u[2], b[2];
        char name[64];
        int rc;
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        if (runs[k].scaled)
            c.scale = MISRA1A_SCALE;
        pb = make_problem(&c, NULL, NULL);
        lf_lsq_default_options(&opt);
        for (j = 0; j < 2; j++)
            u[j] = start1[j] / (c.scale ? c.scale[j] : 1.0);
        rc = lf_lsq_nlopt(&pb, runs[k].name, &opt, u, &s, &err);
        if (rc != LF_OK)
            fail_msg("%s: %s", runs[k].name, err.msg);
        check_consistent(&c, &pb, u, &s);
        for (j = 0; j < 2; j++)
            b[j] = u[j] * (c.scale ? c.scale[j] : 1.0);
        snprintf(name, sizeof name, "Misra1a/%s%s", runs[k].name,
                 runs[k].scaled ? "/scaled" : "");
        if (!s.converged)
            fail_msg("%s: %s", name, s.message);
        check_certified(name, b, MISRA1A_B, 2, 2.0 * s.final_cost, MISRA1A_SSR, 1e-5, 1e-9);
        assert_int_equal(s.evaluations, c.calls);
        if (strstr(runs[k].name, "LD_") || strstr(runs[k].name, "ld_"))
            assert_true(s.jacobian_evaluations > 0);
        else
            assert_int_equal(s.jacobian_evaluations, 0);
    }
}

/* MGH09 from start 2 with LN_BOBYQA and LD_LBFGS. */
static void test_nlopt_harder(void **state)
{
    static const char *const algs[] = {"LN_BOBYQA", "LD_LBFGS"};
    const double mgh_start[4] = {0.25, 0.39, 0.415, 0.39};
    size_t k;
    (void)state;
    for (k = 0; k < 2; k++) {
        tctx c;
        lf_lsq_problem pb;
        lf_lsq_options opt;
        lf_lsq_summary s;
        lf_error err;
        double u[4];
        char name[64];
        ctx_init(&c, 11, 4, MGH09_X, MGH09_Y, m_mgh09);
        pb = make_problem(&c, NULL, NULL);
        lf_lsq_default_options(&opt);
        memcpy(u, mgh_start, sizeof u);
        if (lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err) != LF_OK)
            fail_msg("%s: %s", algs[k], err.msg);
        check_consistent(&c, &pb, u, &s);
        snprintf(name, sizeof name, "MGH09/%s", algs[k]);
        /* MGH09's b2..b4 are poorly determined (standard errors ~ 100 %). */
        check_certified(name, u, MGH09_B, 4, 2.0 * s.final_cost, MGH09_SSR, 1e-3, 1e-7);
    }
}

/* Global algorithms on bounded boxes. */
static void test_nlopt_global(void **state)
{
    static const char *const algs[] = {"GN_DIRECT_L", "GN_CRS2_LM", "G_MLSL_LDS", "GN_MLSL_LDS",
                                       "GN_ISRES"};
    const double lo[2] = {1.0, 0.01}, hi[2] = {1000.0, 5.0};
    const double mlo[2] = {1.0, 1.0}, mhi[2] = {10.0, 10.0}; /* scaled Misra1a */
    size_t k;
    (void)state;
    for (k = 0; k < sizeof algs / sizeof *algs; k++) {
        tctx c;
        lf_lsq_problem pb;
        lf_lsq_options opt;
        lf_lsq_summary s;
        lf_error err;
        double u[2] = {1.0, 1.0};
        char name[64];
        ctx_init(&c, 6, 2, BOXBOD_X, BOXBOD_Y, m_exp1);
        pb = make_problem(&c, lo, hi);
        lf_lsq_default_options(&opt);
        if (strstr(algs[k], "MLSL")) /* its bookkeeping grows with the samples */
            opt.max_evaluations = 5000;
        if (lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err) != LF_OK)
            fail_msg("%s: %s", algs[k], err.msg);
        check_consistent(&c, &pb, u, &s);
        snprintf(name, sizeof name, "BoxBOD/%s", algs[k]);
        check_certified(name, u, BOXBOD_B, 2, 2.0 * s.final_cost, BOXBOD_SSR, 1e-5, 1e-8);
        assert_true(s.evaluations <= opt.max_evaluations + 1);

        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        c.scale = MISRA1A_SCALE;
        pb = make_problem(&c, mlo, mhi);
        u[0] = 5.0;
        u[1] = 1.0;
        if (lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err) != LF_OK)
            fail_msg("%s: %s", algs[k], err.msg);
        check_consistent(&c, &pb, u, &s);
        snprintf(name, sizeof name, "Misra1a/%s", algs[k]);
        u[0] *= MISRA1A_SCALE[0];
        u[1] *= MISRA1A_SCALE[1];
        check_certified(name, u, MISRA1A_B, 2, 2.0 * s.final_cost, MISRA1A_SSR, 1e-5, 1e-8);
    }
}

/* An optimum outside the box ends on the bound: r = u - (3, -2) on
 * [0,1]² ends at (1, 0); Misra1a with b2 <= 5e-4 ends on b2 = 5e-4. */
static void test_bounds(void **state)
{
    static const char *const algs[] = {"ceres", "LN_BOBYQA", "LD_LBFGS", "GN_DIRECT_L",
                                       "LD_MMA"};
    const double lo[2] = {0.0, 0.0}, hi[2] = {1.0, 1.0};
    const double pin_lo[4] = {0.0, 0.5, 0.25, 0.5}, pin_hi[4] = {1.0, 0.5, 0.25, 0.5};
    /* scaled Misra1a (u = b / (100, 1e-4)), b2 <= 5e-4 */
    const double mlo[2] = {-INFINITY, 0.0}, mhi[2] = {INFINITY, 5.0};
    const double mglo[2] = {1.0, 0.0}, mghi[2] = {10.0, 5.0};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof algs / sizeof *algs; k++) {
        tctx c;
        lf_lsq_problem pb;
        lf_lsq_options opt;
        lf_lsq_summary s;
        lf_error err;
        double u[2] = {0.5, 0.5};
        int global = algs[k][0] == 'G';
        ctx_init(&c, 2, 2, NULL, NULL, m_shift);
        pb = make_problem(&c, lo, hi);
        lf_lsq_default_options(&opt);
        if ((k == 0 ? lf_lsq_ceres(&pb, &opt, u, &s, &err)
                    : lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err)) != LF_OK)
            fail_msg("%s: %s", algs[k], err.msg);
        check_consistent(&c, &pb, u, &s);
        if (fabs(u[0] - 1.0) > 1e-6 || fabs(u[1]) > 1e-6)
            fail_msg("box/%s: u = (%.9g, %.9g) (%s)", algs[k], u[0], u[1], s.message);
        check_rel("box cost", s.final_cost, 0.5 * (4.0 + 4.0), 1e-6);

        /* u1 pinned by lo = hi = 0.5 */
        u[0] = u[1] = 0.5;
        pb = make_problem(&c, pin_lo, pin_hi);
        if ((k == 0 ? lf_lsq_ceres(&pb, &opt, u, &s, &err)
                    : lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err)) != LF_OK)
            fail_msg("pinned/%s: %s", algs[k], err.msg);
        check_consistent(&c, &pb, u, &s);
        if (fabs(u[0] - 1.0) > 1e-6 || u[1] != 0.5)
            fail_msg("pinned/%s: u = (%.9g, %.9g) (%s)", algs[k], u[0], u[1], s.message);
        /* both pinned: nothing to do */
        pb = make_problem(&c, pin_lo + 2, pin_hi + 2);
        u[0] = 0.25;
        u[1] = 0.5;
        if ((k == 0 ? lf_lsq_ceres(&pb, &opt, u, &s, &err)
                    : lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err)) != LF_OK)
            fail_msg("all pinned/%s: %s", algs[k], err.msg);
        check_consistent(&c, &pb, u, &s);
        assert_true(u[0] == 0.25 && u[1] == 0.5);
        check_rel("all pinned cost", s.final_cost, 0.5 * (2.75 * 2.75 + 2.5 * 2.5), 1e-12);

        /* Misra1a, b2 capped below its optimum 5.5e-4: ends on b2 = 5e-4 */
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        c.scale = MISRA1A_SCALE;
        pb = make_problem(&c, global ? mglo : mlo, global ? mghi : mhi);
        u[0] = 5.0;
        u[1] = 1.0;
        if ((k == 0 ? lf_lsq_ceres(&pb, &opt, u, &s, &err)
                    : lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err)) != LF_OK)
            fail_msg("%s: %s", algs[k], err.msg);
        check_consistent(&c, &pb, u, &s);
        if (fabs(u[1] - 5.0) > (global ? 1e-5 : 1e-8))
            fail_msg("Misra1a capped/%s: b2 = %.12g, not on the bound (%s)", algs[k], u[1],
                     s.message);
    }
}

/* > 0 rejects a trial point: r = (atan u, 0.1) from u = 1.5, where the
 * callback rejects u < -1 (the Gauss–Newton step lands at -1.69). */
static void test_reject_contract(void **state)
{
    static const char *const algs[] = {"ceres", "ceres-bounded", "LN_BOBYQA", "LD_LBFGS",
                                       "LN_SBPLX", "LN_COBYLA", "GN_DIRECT_L", "GN_CRS2_LM",
                                       "G_MLSL_LDS", "GN_MLSL_LDS", "AUGLAG", "LN_AUGLAG"};
    const double lo[1] = {-10.0}, hi[1] = {10.0};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof algs / sizeof *algs; k++) {
        tctx c;
        lf_lsq_problem pb;
        lf_lsq_options opt;
        lf_lsq_summary s;
        lf_error err;
        double u[1] = {1.5};
        ctx_init(&c, 2, 1, NULL, NULL, m_atan);
        c.reject_var = 0;
        c.reject_lo = -INFINITY;
        c.reject_hi = -1.0;
        pb = make_problem(&c, k == 0 ? NULL : lo, k == 0 ? NULL : hi);
        lf_lsq_default_options(&opt);
        if ((k <= 1 ? lf_lsq_ceres(&pb, &opt, u, &s, &err)
                    : lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err)) != LF_OK)
            fail_msg("%s: %s", algs[k], err.msg);
        check_consistent(&c, &pb, u, &s);
        if (fabs(u[0]) > 1e-5)
            fail_msg("atan/%s: u = %.9g (%s; %d rejected)", algs[k], u[0], s.message,
                     c.rejected);
        check_rel("atan cost", s.final_cost, 0.005, 1e-8);
        if (c.rejected == 0) /* the rejected region was tried */
            fail_msg("atan/%s: nothing rejected", algs[k]);
        if (k <= 1)
            assert_true(s.converged);
    }
}

/* Ceres and a callback that returns NaN residuals with status 0: treated
 * as a rejected point, not passed on to Ceres (which would log). */
static void test_nonfinite_is_rejected(void **state)
{
    tctx c;
    lf_lsq_problem pb;
    lf_lsq_options opt;
    lf_lsq_summary s;
    lf_error err;
    double u[1] = {1.5};
    const double lo[1] = {-10.0}, hi[1] = {10.0};
    int i;
    (void)state;
    ctx_init(&c, 2, 1, NULL, NULL, m_atan);
    c.nan_var = 0;
    c.nan_below = -1.0; /* where the Gauss-Newton overshoot lands */
    pb = make_problem(&c, NULL, NULL);
    lf_lsq_default_options(&opt);
    assert_int_equal(lf_lsq_ceres(&pb, &opt, u, &s, &err), LF_OK);
    check_consistent(&c, &pb, u, &s);
    assert_true(fabs(u[0]) < 1e-5);
    assert_true(c.nan_hits > 0);
    c.nan_hits = 0;
    /* so is a Σ r² above 1e200, bounded (Ceres' line search) or not, and
     * in NLopt */
    c.bad_value = 1e150;
    for (i = 0; i < 3; i++) {
        u[0] = 1.5;
        pb = make_problem(&c, i ? lo : NULL, i ? hi : NULL);
        assert_int_equal(i < 2 ? lf_lsq_ceres(&pb, &opt, u, &s, &err)
                               : lf_lsq_nlopt(&pb, "LD_LBFGS", &opt, u, &s, &err),
                         LF_OK);
        check_consistent(&c, &pb, u, &s);
        assert_true(fabs(u[0]) < 1e-5);
        assert_true(c.nan_hits > 0);
        c.nan_hits = 0;
    }
    c.bad_value = 0.0;
    pb = make_problem(&c, NULL, NULL);
    /* a NaN at the start is a usage error */
    c.nan_below = 2.0;
    u[0] = 1.5;
    assert_int_equal(lf_lsq_ceres(&pb, &opt, u, &s, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "start"));
    assert_int_equal(lf_lsq_nlopt(&pb, "LN_BOBYQA", &opt, u, &s, &err), LF_EUSAGE);
    assert_true(u[0] == 1.5);
}

/* < 0 is fatal: LF_EINTERNAL, u unchanged, the run stops at once. */
static void test_fatal_contract(void **state)
{
    static const char *const algs[] = {"ceres", "ceres-jacobian", "LN_BOBYQA", "LD_LBFGS",
                                       "GN_CRS2_LM", "G_MLSL_LDS", "AUGLAG"};
    const double lo[2] = {100.0, 1e-5}, hi[2] = {1000.0, 1e-2};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof algs / sizeof *algs; k++) {
        tctx c;
        lf_lsq_problem pb;
        lf_lsq_options opt;
        lf_lsq_summary s;
        lf_error err;
        double u[2] = {500.0, 1e-4};
        int rc;
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        c.fatal_after = 4;
        c.fatal_on_jacobian = k == 1;
        pb = make_problem(&c, lo, hi);
        lf_lsq_default_options(&opt);
        rc = k <= 1 ? lf_lsq_ceres(&pb, &opt, u, &s, &err)
                    : lf_lsq_nlopt(&pb, algs[k], &opt, u, &s, &err);
        if (rc != LF_EINTERNAL)
            fail_msg("%s: status %d, want LF_EINTERNAL (%s)", algs[k], rc, s.message);
        assert_non_null(strstr(err.msg, "(-7)"));
        assert_true(u[0] == 500.0 && u[1] == 1e-4);
        assert_int_equal(s.converged, 0);
        if (c.calls_after_fatal != 0)
            fail_msg("%s: %d calls after the fatal one", algs[k], c.calls_after_fatal);
    }
    /* fatal at the start point */
    {
        tctx c;
        lf_lsq_problem pb;
        lf_lsq_options opt;
        lf_error err;
        double u[2] = {500.0, 1e-4};
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        c.fatal_after = 1;
        pb = make_problem(&c, NULL, NULL);
        lf_lsq_default_options(&opt);
        assert_int_equal(lf_lsq_ceres(&pb, &opt, u, NULL, &err), LF_EINTERNAL);
        c.calls = c.fatal_fired = 0;
        assert_int_equal(lf_lsq_nlopt(&pb, "LN_BOBYQA", &opt, u, NULL, &err), LF_EINTERNAL);
        assert_true(u[0] == 500.0 && u[1] == 1e-4);
    }
}

/* Ceres: the callback accepts the residuals of an accepted point but
 * rejects its Jacobian.  The run ends there with the best point so far. */
static void test_ceres_jacobian_rejected(void **state)
{
    tctx c;
    lf_lsq_problem pb;
    lf_lsq_options opt;
    lf_lsq_summary s;
    lf_error err;
    double u[2] = {500.0, 1e-4};
    (void)state;
    ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
    c.reject_jacobian_after = 3;
    pb = make_problem(&c, NULL, NULL);
    lf_lsq_default_options(&opt);
    assert_int_equal(lf_lsq_ceres(&pb, &opt, u, &s, &err), LF_OK);
    assert_int_equal(s.converged, 0);
    assert_non_null(strstr(s.message, "Jacobian"));
    assert_int_equal(c.jacobian_rejected, 1);
    check_consistent(&c, &pb, u, &s);
    assert_true(s.final_cost < s.initial_cost);
    assert_true(u[0] != 500.0);
}

static void test_usage_errors(void **state)
{
    tctx c;
    lf_lsq_problem pb;
    lf_lsq_options opt;
    lf_lsq_summary s;
    lf_error err;
    double u[2] = {500.0, 1e-4};
    const double lo[2] = {100.0, 1e-5}, hi[2] = {1000.0, 1e-2};
    const double half_lo[2] = {100.0, -INFINITY};
    (void)state;
    ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
    pb = make_problem(&c, NULL, NULL);
    lf_lsq_default_options(&opt);

    assert_int_equal(lf_lsq_nlopt(&pb, "LN_BOBYQAX", &opt, u, &s, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "LN_BOBYQAX"));
    assert_non_null(strstr(err.msg, "LN_BOBYQA,"));
    assert_non_null(strstr(err.msg, "GN_CRS2_LM"));
    assert_null(strstr(err.msg, "GD_STOGO")); /* not compiled: not offered */
    assert_int_equal(lf_lsq_nlopt(&pb, "", &opt, u, &s, &err), LF_EUSAGE);
    assert_int_equal(lf_lsq_nlopt(&pb, NULL, &opt, u, &s, &err), LF_EUSAGE);
    assert_int_equal(lf_lsq_nlopt(&pb, "NLOPT_", &opt, u, &s, &err), LF_EUSAGE);
    assert_int_equal(c.calls, 0);

    /* uncompiled */
    pb = make_problem(&c, lo, hi);
    assert_int_equal(lf_lsq_nlopt(&pb, "GD_STOGO", &opt, u, &s, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "not compiled"));

    /* global without finite bounds */
    pb = make_problem(&c, NULL, NULL);
    assert_int_equal(lf_lsq_nlopt(&pb, "gn_direct_l", &opt, u, &s, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "GN_DIRECT_L"));
    assert_non_null(strstr(err.msg, "finite bounds"));
    pb = make_problem(&c, half_lo, hi);
    assert_int_equal(lf_lsq_nlopt(&pb, "G_MLSL", &opt, u, &s, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "G_MLSL"));
    /* ... or without a budget */
    pb = make_problem(&c, lo, hi);
    opt.max_evaluations = 0;
    assert_int_equal(lf_lsq_nlopt(&pb, "GN_CRS2_LM", &opt, u, &s, &err), LF_EUSAGE);
    lf_lsq_default_options(&opt);

    /* start outside the bounds */
    u[0] = 50.0;
    assert_int_equal(lf_lsq_ceres(&pb, &opt, u, &s, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "start"));
    assert_int_equal(lf_lsq_nlopt(&pb, "LN_BOBYQA", &opt, u, &s, &err), LF_EUSAGE);
    assert_true(u[0] == 50.0);
    u[0] = 500.0;

    /* bad sizes and options */
    pb.nres = 0;
    assert_int_equal(lf_lsq_ceres(&pb, &opt, u, &s, &err), LF_EUSAGE);
    assert_int_equal(lf_lsq_nlopt(&pb, "LN_BOBYQA", &opt, u, &s, &err), LF_EUSAGE);
    pb.nres = 14;
    opt.function_tolerance = -1.0;
    assert_int_equal(lf_lsq_ceres(&pb, &opt, u, &s, &err), LF_EUSAGE);
    assert_int_equal(c.calls, 0);
    assert_int_equal(lf_lsq_ceres(NULL, &opt, u, &s, &err), LF_EUSAGE);
    assert_int_equal(lf_lsq_nlopt(NULL, "LN_BOBYQA", &opt, u, &s, NULL), LF_EUSAGE);
}

/* Budgets: max_iterations (Ceres) and max_evaluations (NLopt) stop a run
 * early with LF_OK, converged = 0 and the best point so far. */
static void test_budgets(void **state)
{
    tctx c;
    lf_lsq_problem pb;
    lf_lsq_options opt;
    lf_lsq_summary s;
    lf_error err;
    double u[7] = {1000, 1000, 400, 40, 0.7, 0.3, 0.03};
    (void)state;
    ctx_init(&c, 37, 7, THURBER_X, THURBER_Y, m_thurber);
    pb = make_problem(&c, NULL, NULL);
    lf_lsq_default_options(&opt);
    opt.max_iterations = 2;
    assert_int_equal(lf_lsq_ceres(&pb, &opt, u, &s, &err), LF_OK);
    assert_int_equal(s.converged, 0);
    assert_true(s.iterations <= 2);
    check_consistent(&c, &pb, u, &s);
    assert_non_null(strstr(s.message, "NO_CONVERGENCE"));

    lf_lsq_default_options(&opt);
    opt.max_evaluations = 50;
    assert_int_equal(lf_lsq_nlopt(&pb, "LN_BOBYQA", &opt, u, &s, &err), LF_OK);
    assert_int_equal(s.converged, 0);
    assert_non_null(strstr(s.message, "MAXEVAL_REACHED"));
    assert_true(s.evaluations <= 51);
    check_consistent(&c, &pb, u, &s);
}

/* Nothing on stdout or stderr, whatever path a solve takes. */
static void test_quiet(void **state)
{
    capture cap;
    char text[2048];
    long bytes;
    int statuses[20], ns = 0, i;
    const double lo[2] = {100.0, 1e-5}, hi[2] = {1000.0, 1e-2};
    const double atan_lo[1] = {-10.0}, atan_hi[1] = {10.0};
    const double pin_lo[2] = {100.0, 5e-4}, pin_hi[2] = {1000.0, 5e-4};
    (void)state;

    /* the capture itself works */
    capture_begin(&cap);
    fprintf(stderr, "probe\n");
    bytes = capture_end(&cap, text, sizeof text);
    assert_int_equal(bytes, 6);

    capture_begin(&cap);
    {
        tctx c;
        lf_lsq_problem pb;
        lf_lsq_options opt;
        lf_lsq_summary s;
        lf_error err;
        double u[3];
        double r0[2] = {-1.2, 1.0};
        double thur[7] = {1000, 1000, 400, 40, 0.7, 0.3, 0.03};
        lf_lsq_default_options(&opt);

        /* an ordinary solve (on 4 threads), a zero-residual one, a
         * rank-deficient one */
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        pb = make_problem(&c, NULL, NULL);
        u[0] = 500.0;
        u[1] = 1e-4;
        opt.threads = 4;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        opt.threads = 1;
        ctx_init(&c, 2, 2, NULL, NULL, m_rosenbrock);
        pb = make_problem(&c, NULL, NULL);
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, r0, &s, &err);
        ctx_init(&c, 14, 3, MISRA1A_X, MISRA1A_Y, m_exp1);
        pb = make_problem(&c, NULL, NULL);
        u[0] = 500.0;
        u[1] = 1e-4;
        u[2] = 1.0;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        /* rejected steps, NaN residuals, a rejected Jacobian */
        ctx_init(&c, 2, 1, NULL, NULL, m_atan);
        c.reject_var = 0;
        c.reject_lo = -INFINITY;
        c.reject_hi = -1.0;
        pb = make_problem(&c, NULL, NULL);
        u[0] = 1.5;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        c.reject_var = -1;
        c.nan_var = 0;
        c.nan_below = -1.0;
        u[0] = 1.5;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        c.reject_jacobian_after = 3;
        pb = make_problem(&c, NULL, NULL);
        u[0] = 500.0;
        u[1] = 1e-4;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        /* bounded (Ceres' projected line search): rejections, NaN */
        ctx_init(&c, 2, 1, NULL, NULL, m_atan);
        c.reject_var = 0;
        c.reject_lo = -INFINITY;
        c.reject_hi = -1.0;
        pb = make_problem(&c, atan_lo, atan_hi);
        u[0] = 1.5;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        c.reject_var = -1;
        c.nan_var = 0;
        c.nan_below = -1.0;
        u[0] = 1.5;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        c.bad_value = 1e150; /* a flat plateau of Σ r² = 1e300 */
        u[0] = 1.5;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        /* Misra1a, every point after the third on such a plateau */
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        c.plateau_after = 4;
        c.bad_value = 1e150;
        pb = make_problem(&c, lo, hi);
        u[0] = 500.0;
        u[1] = 1e-4;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        /* fatal errors: in a cost-only and in a Jacobian evaluation, bounded */
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        c.fatal_after = 5;
        pb = make_problem(&c, lo, hi);
        u[0] = 500.0;
        u[1] = 1e-4;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        c.calls = c.jacobian_calls = c.fatal_fired = 0;
        c.fatal_on_jacobian = 1;
        c.fatal_after = 3;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        /* a variable pinned by lo = hi */
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        pb = make_problem(&c, pin_lo, pin_hi);
        u[0] = 500.0;
        u[1] = 5e-4;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, u, &s, &err);
        /* a budget */
        ctx_init(&c, 37, 7, THURBER_X, THURBER_Y, m_thurber);
        pb = make_problem(&c, NULL, NULL);
        opt.max_iterations = 1;
        statuses[ns++] = lf_lsq_ceres(&pb, &opt, thur, &s, &err);
        lf_lsq_default_options(&opt);
        /* NLopt: local, global, fatal */
        ctx_init(&c, 14, 2, MISRA1A_X, MISRA1A_Y, m_exp1);
        pb = make_problem(&c, lo, hi);
        u[0] = 500.0;
        u[1] = 1e-4;
        statuses[ns++] = lf_lsq_nlopt(&pb, "LN_BOBYQA", &opt, u, &s, &err);
        statuses[ns++] = lf_lsq_nlopt(&pb, "GN_CRS2_LM", &opt, u, &s, &err);
        c.fatal_after = 3;
        statuses[ns++] = lf_lsq_nlopt(&pb, "G_MLSL_LDS", &opt, u, &s, &err);
    }
    bytes = capture_end(&cap, text, sizeof text);
    if (bytes != 0)
        fail_msg("%ld bytes on stdout/stderr during the solves:\n%s", bytes, text);
    {
        static const int want[17] = {LF_OK, LF_OK, LF_OK, LF_OK, LF_OK, LF_OK,
                                     LF_OK, LF_OK, LF_OK, LF_OK, LF_EINTERNAL, LF_EINTERNAL,
                                     LF_OK, LF_OK, LF_OK, LF_OK, LF_EINTERNAL};
        assert_int_equal(ns, 17);
        for (i = 0; i < ns; i++)
            if (statuses[i] != want[i])
                fail_msg("quiet solve %d: status %d, want %d", i, statuses[i], want[i]);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_options),
        cmocka_unit_test(test_ceres_misra1a),
        cmocka_unit_test(test_ceres_thurber),
        cmocka_unit_test(test_ceres_mgh09),
        cmocka_unit_test(test_ceres_boxbod),
        cmocka_unit_test(test_rosenbrock),
        cmocka_unit_test(test_stall),
        cmocka_unit_test(test_nlopt_local_certified),
        cmocka_unit_test(test_nlopt_harder),
        cmocka_unit_test(test_nlopt_global),
        cmocka_unit_test(test_bounds),
        cmocka_unit_test(test_reject_contract),
        cmocka_unit_test(test_nonfinite_is_rejected),
        cmocka_unit_test(test_fatal_contract),
        cmocka_unit_test(test_ceres_jacobian_rejected),
        cmocka_unit_test(test_usage_errors),
        cmocka_unit_test(test_budgets),
        cmocka_unit_test(test_quiet),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
