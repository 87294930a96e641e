/* lugrefit — the building simulation: exact ZOH stepping of the linear
 * structure coupled with the devices' trial/commit steps, the controllers,
 * peaks and energy bookkeeping (building.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "building/priv.h"
#include "lugrefit/building.h"

struct lf_building {
    lf_structure *s;
    size_t nd, cap;
    lf_bdevice **dev;
    size_t *storey; /* the upper floor (1..n) */
    size_t *lower;  /* the lower floor (0 = the ground) */
};

lf_building *lf_building_alloc(const lf_structure *s, lf_error *err)
{
    lf_building *b;
    size_t n;
    if (!s || !s->n) {
        lf_error_set(err, LF_EINTERNAL, "lf_building_alloc: NULL structure");
        return NULL;
    }
    if (lf_structure_check(s, err) != LF_OK)
        return NULL;
    n = s->n;
    b = calloc(1, sizeof *b);
    if (!b || !(b->s = lf_structure_alloc(n, err))) {
        free(b);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    memcpy(b->s->M, s->M, n * n * sizeof *s->M);
    memcpy(b->s->K, s->K, n * n * sizeof *s->K);
    memcpy(b->s->C, s->C, n * n * sizeof *s->C);
    memcpy(b->s->name, s->name, sizeof s->name);
    return b;
}

void lf_building_free(lf_building *b)
{
    size_t i;
    if (!b)
        return;
    for (i = 0; i < b->nd; i++)
        lf_bdevice_free(b->dev[i]);
    free(b->dev);
    free(b->storey);
    free(b->lower);
    lf_structure_free(b->s);
    free(b);
}

int lf_building_add_device_between(lf_building *b, size_t lower, size_t upper, lf_bdevice *dev,
                                   lf_error *err)
{
    if (!b || !dev) {
        lf_bdevice_free(dev);
        return lf_error_set(err, LF_EINTERNAL, "lf_building_add_device: NULL argument");
    }
    if (upper < 1 || upper > b->s->n || lower >= upper) {
        lf_bdevice_free(dev);
        return lf_error_set(err, LF_EUSAGE,
                            "a device between floor %zu and floor %zu: the "
                            "building has floors 1..%zu (0 = the ground), the lower below the "
                            "upper",
                            lower, upper, b->s->n);
    }
    if (b->nd == b->cap) {
        size_t ncap = b->cap ? 2 * b->cap : 4;
        lf_bdevice **nd = realloc(b->dev, ncap * sizeof *nd);
        size_t *ns, *nl;
        if (!nd) {
            lf_bdevice_free(dev);
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        }
        b->dev = nd;
        if (!(ns = realloc(b->storey, ncap * sizeof *ns))) {
            lf_bdevice_free(dev);
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        }
        b->storey = ns;
        if (!(nl = realloc(b->lower, ncap * sizeof *nl))) {
            lf_bdevice_free(dev);
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        }
        b->lower = nl;
        b->cap = ncap;
    }
    b->dev[b->nd] = dev;
    b->storey[b->nd] = upper;
    b->lower[b->nd] = lower;
    b->nd++;
    return LF_OK;
}

int lf_building_add_device(lf_building *b, size_t storey, lf_bdevice *dev, lf_error *err)
{
    if (b && dev && (storey < 1 || storey > b->s->n)) {
        lf_bdevice_free(dev);
        return lf_error_set(err, LF_EUSAGE,
                            "storey %zu does not exist: the building has %zu "
                            "(1 = between the ground and floor 1)",
                            storey, b->s->n);
    }
    return lf_building_add_device_between(b, storey ? storey - 1 : 0, storey, dev, err);
}

size_t lf_building_ndevices(const lf_building *b) { return b ? b->nd : 0; }

const lf_structure *lf_building_structure(const lf_building *b) { return b ? b->s : NULL; }

const lf_bdevice *lf_building_device(const lf_building *b, size_t i, size_t *lower, size_t *upper)
{
    if (!b || i >= b->nd) {
        if (lower)
            *lower = 0;
        if (upper)
            *upper = 0;
        return NULL;
    }
    if (lower)
        *lower = b->lower[i];
    if (upper)
        *upper = b->storey[i];
    return b->dev[i];
}

void lf_building_default_options(lf_building_options *opt)
{
    if (!opt)
        return;
    memset(opt, 0, sizeof *opt);
    opt->dt = 0.0;
    opt->duration = 40.0;
    opt->control = LF_CONTROL_PASSIVE;
    opt->voltage = -1.0;
    lf_lqr_default_options(&opt->lqr);
    opt->clipped_rule = LF_CLIPPED_THESIS;
    lf_sliding_default_options(&opt->sliding);
    opt->record = 0;
    opt->control_dt = 0.0; /* auto: the multiple of dt nearest to 5 ms */
    opt->max_iter = 8;
    opt->tol = 1e-3;
}

double lf_building_dt(const lf_building *b, const lf_building_options *opt)
{
    double h = 0.0025;
    size_t d;
    if (opt && opt->dt > 0)
        return opt->dt;
    /* the switching rules decide on a comparison (|F_req| > |F|) that can be
     * a near tie at a sample; the state's O(h²) error then flips the
     * decision and moves the peak that follows (the README's integration
     * section): they get the finer step */
    if (opt && (opt->control == LF_CONTROL_CLIPPED || opt->control == LF_CONTROL_SLIDING))
        h = 0.00125;
    if (b && opt && opt->control != LF_CONTROL_NONE && opt->control != LF_CONTROL_ACTIVE)
        for (d = 0; d < b->nd; d++)
            if (b->dev[d]->dt_hint > 0 && b->dev[d]->dt_hint < h)
                h = b->dev[d]->dt_hint;
    return h;
}

double lf_building_control_dt(const lf_building *b, const lf_building_options *opt)
{
    double h, m;
    if (!opt || (opt->control != LF_CONTROL_CLIPPED && opt->control != LF_CONTROL_SLIDING &&
                 opt->control != LF_CONTROL_ACTIVE))
        return 0.0;
    if (opt->control_dt > 0)
        return opt->control_dt;
    h = lf_building_dt(b, opt);
    if (!(h > 0))
        return 0.0;
    m = floor(LF_CONTROL_DT_PREFERRED / h + 0.5);
    return (m < 1 ? 1 : m) * h;
}

void lf_building_result_free(lf_building_result *r)
{
    if (!r)
        return;
    free(r->peak_drift);
    free(r->peak_accel);
    free(r->peak_disp);
    free(r->peak_force);
    free(r->peak_stroke);
    free(r->work);
    free(r->dissipated);
    free(r->mean_voltage);
    free(r->t);
    free(r->drift);
    free(r->accel);
    free(r->disp);
    free(r->vel);
    free(r->force);
    free(r->stroke);
    free(r->volt);
    free(r->freq);
    free(r->energy);
    free(r);
}

static lf_building_result *result_alloc(size_t n, size_t nd, size_t nsteps, int record)
{
    lf_building_result *r = calloc(1, sizeof *r);
    size_t rows = nsteps + 1, ndd = nd ? nd : 1;
    if (!r)
        return NULL;
    r->n = n, r->nd = nd, r->nsteps = nsteps;
    r->peak_drift = calloc(n, sizeof(double));
    r->peak_accel = calloc(n, sizeof(double));
    r->peak_disp = calloc(n, sizeof(double));
    r->peak_force = calloc(ndd, sizeof(double));
    r->peak_stroke = calloc(ndd, sizeof(double));
    r->work = calloc(ndd, sizeof(double));
    r->dissipated = calloc(ndd, sizeof(double));
    r->mean_voltage = calloc(ndd, sizeof(double));
    if (!r->peak_drift || !r->peak_accel || !r->peak_disp || !r->peak_force || !r->peak_stroke ||
        !r->work || !r->dissipated || !r->mean_voltage)
        goto fail;
    if (record) {
        r->t = malloc(rows * sizeof(double));
        r->drift = malloc(rows * n * sizeof(double));
        r->accel = malloc(rows * n * sizeof(double));
        r->disp = malloc(rows * n * sizeof(double));
        r->vel = malloc(rows * n * sizeof(double));
        r->force = malloc(rows * ndd * sizeof(double));
        r->stroke = malloc(rows * ndd * sizeof(double));
        r->volt = malloc(rows * ndd * sizeof(double));
        r->freq = malloc(rows * ndd * sizeof(double));
        r->energy = malloc(rows * 4 * sizeof(double));
        if (!r->t || !r->drift || !r->accel || !r->disp || !r->vel || !r->force || !r->stroke ||
            !r->volt || !r->freq || !r->energy)
            goto fail;
    }
    return r;
fail:
    lf_building_result_free(r);
    return NULL;
}

/* drift of storey s (1-based) from floor displacements x */
static double storey_drift(const double *x, size_t s) { return s > 1 ? x[s - 1] - x[s - 2] : x[0]; }

/* y += Aᵀ-stored product: y[i] += Σ_j At[j·m + i]·x[j] (At holds the m×n
 * matrix by columns), column by column: the inner loop is independent
 * across i and the arrays do not alias, so the compiler vectorises it.
 * Always inlined, so that a call with a constant m (FIXED_N below) is
 * compiled for that size: unrolled, no loop control, no scalar tail. */
static inline __attribute__((always_inline)) void axpy_cols(size_t m, size_t n,
                                                            const double *restrict At,
                                                            const double *restrict x,
                                                            double *restrict y)
{
    size_t i, j;
    for (j = 0; j < n; j++) {
        const double xj = x[j], *restrict col = At + j * m;
        for (i = 0; i < m; i++)
            y[i] += col[i] * xj;
    }
}

/* The restoring forces fr = K x + C ẋ of the n floors, the strain energy
 * ½ xᵀK x and the damping power ẋᵀC ẋ from their parts.  Inlined like
 * axpy_cols. */
static inline __attribute__((always_inline)) void restoring(size_t n, const double *restrict K,
                                                            const double *restrict C,
                                                            const double *restrict x,
                                                            const double *restrict xd,
                                                            double *restrict fr, double *e_str,
                                                            double *p_damp)
{
    size_t i, j;
    double es = 0.0, pd = 0.0;
    for (i = 0; i < n; i++) {
        double kx = 0.0, cx = 0.0;
        for (j = 0; j < n; j++) {
            kx += K[i * n + j] * x[j];
            cx += C[i * n + j] * xd[j];
        }
        es += 0.5 * x[i] * kx;
        pd += xd[i] * cx;
        fr[i] = kx + cx;
    }
    *e_str = es;
    *p_damp = pd;
}

/* The absolute accelerations −M⁻¹ fr and the kinetic energy ½ ẋᵀM ẋ for a
 * diagonal (lumped) mass matrix.  Inlined like axpy_cols. */
static inline __attribute__((always_inline)) void lumped_accelerations(
    size_t n, const double *restrict M, const double *restrict minv, const double *restrict fr,
    const double *restrict xd, double *restrict acc, double *e_kin)
{
    size_t i;
    double ek = 0.0;
    for (i = 0; i < n; i++) {
        acc[i] = 0.0 - fr[i] * minv[i * n + i]; /* +0 at rest */
        ek += 0.5 * M[i * n + i] * xd[i] * xd[i];
    }
    *e_kin = ek;
}

/* zp = Γ_g a_g: the ground's column of Γ times the held ground
 * acceleration, the predictor's start.  Inlined like axpy_cols. */
static inline __attribute__((always_inline)) void held_ground(size_t m, const double *restrict col,
                                                              double ag, double *restrict zp)
{
    size_t i;
    for (i = 0; i < m; i++)
        zp[i] = col[i] * ag;
}

/* The step's products for the storey count the thesis's building has (3
 * floors, a state of 6) compiled for that size, any other size by the same
 * code with run-time bounds: one definition, two instantiations, the same
 * arithmetic in the same order (so the same numbers). */
#define FIXED_N 3
#define SIZED(n, call3, calln) ((n) == FIXED_N ? (call3) : (calln))

/* D[s][i]: storey_drift of floor i (0-based) moved by 1, storey s (1-based) */
static double unit_drift(size_t i, size_t s)
{
    return s == i + 1 ? 1.0 : (s == i + 2 ? -1.0 : 0.0);
}

/* the stroke of device d: x_upper − x_lower (x_0 = 0, the ground) */
static double dev_stroke(const lf_building *b, const double *x, size_t d)
{
    size_t up = b->storey[d], lo = b->lower[d];
    return lo ? x[up - 1] - x[lo - 1] : x[up - 1];
}

int lf_building_run(lf_building *b, const lf_ground *g, const lf_building_options *opt_in,
                    lf_building_result **out, lf_error *err)
{
    lf_building_options opt;
    lf_building_result *r = NULL;
    const lf_structure *s;
    size_t n, N, nd, ni, nsteps, k, i, j, d, e;
    double *w = NULL, h, t0 = lfb_now();
    /* work arrays */
    double *A, *B, *Phi, *Gam, *MiK, *MiC, *MiL, *ag, *z, *zp, *Fk, *Fbar, *Fnew, *Fend, *Fmean;
    double *y, *yp, *S, *V, *Gk, *ureq, *zd, *acc, *m1, *Fb1, *Fb2, *Vold, *drop, *minv, *fr, *PhiT, *GamT, hc;
    int jumped = 0, mdiag = 1;
    double e_in = 0, e_damp = 0, max_in = 0, worst_bal = 0, p_damp_prev = 0;
    int rc = LF_OK, lqr, active;
    size_t every, countdown = 0;
    size_t passes = 0;
    if (!out)
        return lf_error_set(err, LF_EINTERNAL, "lf_building_run: NULL out");
    *out = NULL;
    if (!b || !g || g->n < 2)
        return lf_error_set(err, LF_EINTERNAL, "lf_building_run: NULL building or record");
    if (opt_in)
        opt = *opt_in;
    else
        lf_building_default_options(&opt);
    s = b->s;
    n = s->n;
    N = 2 * n;
    h = lf_building_dt(b, &opt);
    if (!(h > 0) || !isfinite(h))
        return lf_error_set(err, LF_EUSAGE, "--dt must be a positive time step (got %g s)", h);
    if (opt.duration <= 0)
        opt.duration = lf_ground_duration(g);
    if (!(opt.duration > 0) || opt.duration / h > 2e8)
        return lf_error_set(err, LF_EUSAGE, "duration %g s with dt %g s: out of range",
                            opt.duration, h);
    if (opt.max_iter < 1)
        opt.max_iter = 1;
    opt.sliding.clipped = opt.clipped_rule;
    nsteps = (size_t)floor(opt.duration / h + 0.5);
    /* the controller's sampling step: only clipped, sliding and active sample */
    hc = lf_building_control_dt(b, &opt);
    every = 1;
    if (hc > 0) {
        double ratio = hc / h;
        every = (size_t)floor(ratio + 0.5);
        if (every < 1 || fabs(ratio - (double)every) > 1e-6 * ratio)
            return lf_error_set(err, LF_EUSAGE,
                                "--control-dt %g s must be a whole multiple of the integration "
                                "step --dt %g s (or leave --control-dt out: the multiple of --dt "
                                "nearest to 5 ms)",
                                hc, h);
    }
    if (nsteps < 1)
        nsteps = 1;
    nd = opt.control == LF_CONTROL_NONE ? 0 : b->nd;
    if (opt.control != LF_CONTROL_NONE && b->nd == 0)
        return lf_error_set(err, LF_EUSAGE,
                            "control '%s' needs at least one device (give the "
                            "storeys)",
                            lf_control_name(opt.control));
    lqr = opt.control == LF_CONTROL_CLIPPED || opt.control == LF_CONTROL_SLIDING ||
          opt.control == LF_CONTROL_ACTIVE;
    active = opt.control == LF_CONTROL_ACTIVE;
    for (d = 0; d < nd; d++) {
        const lf_bdevice *dv = b->dev[d];
        if (opt.control == LF_CONTROL_PASSIVE && opt.voltage >= 0 && dv->vmax > 0 &&
            opt.voltage > dv->vmax * (1.0 + 1e-12))
            return lf_error_set(err, LF_EUSAGE,
                                "--voltage %g V is above the full voltage of device %zu (%s): "
                                "%g V",
                                opt.voltage, d + 1, dv->label, dv->vmax);
        if (opt.control == LF_CONTROL_SLIDING && !dv->has_law)
            return lf_error_set(err, LF_EUSAGE,
                                "the sliding controller (thesis 5.3.3) inverts "
                                "the MFD's force law; device %zu (%s) has none: use clipped",
                                d + 1, dv->label);
        if ((opt.control == LF_CONTROL_CLIPPED || opt.control == LF_CONTROL_SLIDING) &&
            !(dv->vmax > 0))
            return lf_error_set(err, LF_EUSAGE,
                                "control '%s' sets voltages, but device %zu (%s) "
                                "is not voltage-controlled",
                                lf_control_name(opt.control), d + 1, dv->label);
    }
    if (lqr && (!(opt.lqr.drift_ref > 0) || !(opt.lqr.force_ref > 0) || opt.lqr.vel_ref < 0))
        return lf_error_set(err, LF_EUSAGE,
                            "LQR weights: drift and force references must be "
                            "positive");
    ni = nd + 1;
    {
        /* one block for every work array, each size stated once */
        size_t m = nd ? nd : 1, nw = 0, q;
        struct {
            double **p;
            size_t len;
        } lay[] = {
            {&A, N * N},   {&B, N * ni},   {&Phi, N * N},  {&Gam, N * ni}, {&MiK, n * n},
            {&MiC, n * n}, {&MiL, n * m},  {&ag, nsteps},  {&z, N},        {&zp, N},
            {&Fk, m},      {&Fbar, m},     {&Fnew, m},     {&Fend, m},     {&Fmean, m},
            {&y, m},       {&yp, m},       {&S, m * m},    {&V, m},        {&Gk, m * N},
            {&ureq, m},    {&zd, N},       {&acc, n},      {&m1, n},       {&Fb1, m},
            {&Fb2, m},     {&Vold, m},     {&drop, m},     {&minv, n * n}, {&fr, n},
            {&PhiT, N * N}, {&GamT, N * ni},
        };
        for (q = 0; q < sizeof lay / sizeof *lay; q++)
            nw += lay[q].len;
        w = calloc(nw, sizeof *w);
        if (!w)
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        for (nw = 0, q = 0; q < sizeof lay / sizeof *lay; q++) {
            *lay[q].p = w + nw;
            nw += lay[q].len;
        }
    }
    /* M⁻¹K, M⁻¹C, M⁻¹Λ, M⁻¹ (one solve) */
    {
        size_t nc = 3 * n + nd;
        double *Mw = malloc(n * n * sizeof *Mw), *X = malloc(n * nc * sizeof *X);
        if (!Mw || !X) {
            free(Mw);
            free(X);
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
        memcpy(Mw, s->M, n * n * sizeof *Mw);
        for (i = 0; i < n; i++) {
            for (j = 0; j < n; j++) {
                X[i * nc + j] = s->K[i * n + j];
                X[i * nc + n + j] = s->C[i * n + j];
                X[i * nc + 2 * n + nd + j] = i == j;
                if (i != j && s->M[i * n + j] != 0.0)
                    mdiag = 0;
            }
            for (d = 0; d < nd; d++) {
                size_t st = b->storey[d], lo = b->lower[d];
                X[i * nc + 2 * n + d] = (i == st - 1) ? 1.0 : (lo && i == lo - 1 ? -1.0 : 0.0);
            }
        }
        rc = lfb_solve(n, nc, Mw, X, err);
        if (rc == LF_OK)
            for (i = 0; i < n; i++) {
                for (j = 0; j < n; j++) {
                    MiK[i * n + j] = X[i * nc + j];
                    MiC[i * n + j] = X[i * nc + n + j];
                    minv[i * n + j] = X[i * nc + 2 * n + nd + j];
                }
                for (d = 0; d < nd; d++)
                    MiL[i * nd + d] = X[i * nc + 2 * n + d];
            }
        free(Mw);
        free(X);
        if (rc != LF_OK) {
            rc = lf_error_set(err, LF_EDATA, "the mass matrix is singular");
            goto done;
        }
    }
    for (i = 0; i < n; i++) {
        A[i * N + n + i] = 1.0;
        for (j = 0; j < n; j++) {
            A[(n + i) * N + j] = -MiK[i * n + j];
            A[(n + i) * N + n + j] = -MiC[i * n + j];
        }
        for (d = 0; d < nd; d++)
            B[(n + i) * ni + d] = -MiL[i * nd + d];
        B[(n + i) * ni + nd] = -1.0;
    }
    if ((rc = lfb_c2d(N, ni, A, B, h, Phi, Gam, err)) != LF_OK)
        goto done;
    for (i = 0; i < N; i++) {
        for (j = 0; j < N; j++)
            PhiT[j * N + i] = Phi[i * N + j];
        for (e = 0; e < ni; e++)
            GamT[e * N + i] = Gam[i * ni + e];
    }
    /* S[d][e]: drift of device d at the step's end per unit held force e */
    for (d = 0; d < nd; d++)
        for (e = 0; e < nd; e++) {
            size_t st = b->storey[d], lo = b->lower[d];
            S[d * nd + e] = Gam[(st - 1) * ni + e] - (lo ? Gam[(lo - 1) * ni + e] : 0.0);
        }
    if (!(r = result_alloc(n, nd, nsteps, opt.record))) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    r->dt = h;
    r->control_dt = hc;
    r->clipped_rule = opt.clipped_rule;
    r->duration = (double)nsteps * h;
    r->control = opt.control;
    r->riccati_residual = NAN;
    if (lqr) {
        double *Q = calloc(N * N, sizeof *Q), *R = calloc(nd * nd, sizeof *R);
        double *Bf = malloc(N * nd * sizeof *Bf), *P = malloc(N * N * sizeof *P), res;
        double qd = 1.0 / (opt.lqr.drift_ref * opt.lqr.drift_ref);
        double qv = opt.lqr.vel_ref > 0 ? 1.0 / (opt.lqr.vel_ref * opt.lqr.vel_ref) : 0.0;
        if (!Q || !R || !Bf || !P) {
            free(Q), free(R), free(Bf), free(P);
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
        /* Q = Dᵀ D · qd on x, · qv on ẋ, D the drifts of the floor
         * displacements as the peaks measure them (storey_drift) */
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) {
                double v = 0.0;
                size_t q;
                for (q = 1; q <= n; q++)
                    v += unit_drift(i, q) * unit_drift(j, q);
                Q[i * N + j] = qd * v;
                Q[(n + i) * N + n + j] = qv * v;
            }
        for (d = 0; d < nd; d++)
            R[d * nd + d] = 1.0 / (opt.lqr.force_ref * opt.lqr.force_ref);
        for (i = 0; i < N; i++)
            for (d = 0; d < nd; d++)
                Bf[i * nd + d] = B[i * ni + d];
        rc = lf_care_solve(N, nd, A, Bf, Q, R, P, &res, err);
        if (rc == LF_OK) {
            /* Gk = R⁻¹ Bfᵀ P (R diagonal) */
            for (d = 0; d < nd; d++)
                for (j = 0; j < N; j++) {
                    double v = 0.0;
                    for (i = 0; i < N; i++)
                        v += Bf[i * nd + d] * P[i * N + j];
                    Gk[d * N + j] = v / R[d * nd + d];
                }
            r->riccati_residual = res;
        }
        free(Q), free(R), free(Bf), free(P);
        if (rc != LF_OK)
            goto done;
    }
    if ((rc = lf_ground_resample(g, h, nsteps, ag, err)) != LF_OK)
        goto done;
    for (d = 0; d < nd; d++)
        if (b->dev[d]->type->reset)
            b->dev[d]->type->reset(b->dev[d]->self);

    for (i = 0; i < n; i++) {
        m1[i] = 0.0;
        for (j = 0; j < n; j++)
            m1[i] += s->M[j * n + i];
    }
    /* ---- the time loop ---- */
    for (k = 0; k <= nsteps; k++) {
        const double *x = z, *xd = z + n;
        double tk = (double)k * h, e_kin = 0, e_str = 0, p_damp = 0, e_dev = 0, bal;
        int sample = countdown == 0;
        /* the restoring forces K x + C ẋ + Λ F (the strain energy and the
         * damping power from their parts), then the absolute
         * accelerations −M⁻¹(K x + C ẋ + Λ F) and the kinetic energy */
        SIZED(n, restoring(FIXED_N, s->K, s->C, x, xd, fr, &e_str, &p_damp),
              restoring(n, s->K, s->C, x, xd, fr, &e_str, &p_damp));
        for (d = 0; d < nd; d++) {
            fr[b->storey[d] - 1] += Fk[d];
            if (b->lower[d])
                fr[b->lower[d] - 1] -= Fk[d];
        }
        if (mdiag) {
            SIZED(n, lumped_accelerations(FIXED_N, s->M, minv, fr, xd, acc, &e_kin),
                  lumped_accelerations(n, s->M, minv, fr, xd, acc, &e_kin));
        } else {
            for (i = 0; i < n; i++) {
                double a = 0.0, mv = 0.0;
                for (j = 0; j < n; j++) {
                    a -= minv[i * n + j] * fr[j];
                    mv += s->M[i * n + j] * xd[j];
                }
                acc[i] = a;
                e_kin += 0.5 * xd[i] * mv;
            }
        }
        /* measurements and peaks */
        for (i = 0; i < n; i++) {
            double dr = storey_drift(x, i + 1);
            if (fabs(dr) > r->peak_drift[i])
                r->peak_drift[i] = fabs(dr);
            if (fabs(acc[i]) > r->peak_accel[i])
                r->peak_accel[i] = fabs(acc[i]);
            if (fabs(x[i]) > r->peak_disp[i])
                r->peak_disp[i] = fabs(x[i]);
            if (r->drift) {
                r->drift[k * n + i] = dr;
                r->accel[k * n + i] = acc[i];
                r->disp[k * n + i] = x[i];
                r->vel[k * n + i] = xd[i];
            }
        }
        if (k > 0)
            e_damp += 0.5 * h * (p_damp_prev + p_damp);
        p_damp_prev = p_damp;
        for (d = 0; d < nd; d++) {
            y[d] = dev_stroke(b, x, d);
            if (fabs(y[d]) > r->peak_stroke[d])
                r->peak_stroke[d] = fabs(y[d]);
            if (fabs(Fk[d]) > r->peak_force[d])
                r->peak_force[d] = fabs(Fk[d]);
            e_dev += r->work[d];
        }
        bal = e_in - (e_kin + e_str + e_damp + e_dev);
        if (fabs(e_in) > max_in)
            max_in = fabs(e_in);
        if (fabs(bal) > worst_bal)
            worst_bal = fabs(bal);
        if (r->energy) {
            r->t[k] = tk;
            r->energy[k * 4 + 0] = e_in;
            r->energy[k * 4 + 1] = e_kin + e_str;
            r->energy[k * 4 + 2] = e_damp;
            r->energy[k * 4 + 3] = e_dev;
        }
        if (k == nsteps) {
            r->e_kinetic = e_kin;
            r->e_strain = e_str;
            break;
        }
        /* ---- controller, every control step: voltages (or active forces)
         * held until the next sample ---- */
        countdown = sample ? every - 1 : countdown - 1;
        if (lqr && sample) {
            if (opt.control == LF_CONTROL_SLIDING) {
                /* the state's rate from the model: ẍ = absolute − a_g(t_k) */
                double agk = lf_ground_at(g, tk);
                for (i = 0; i < n; i++) {
                    zd[i] = xd[i];
                    zd[n + i] = acc[i] - agk;
                }
            }
            for (d = 0; d < nd; d++) {
                double u = 0.0;
                for (j = 0; j < N; j++)
                    u -= Gk[d * N + j] * z[j];
                ureq[d] = u;
                if (opt.control == LF_CONTROL_CLIPPED) {
                    V[d] = lf_clipped_rule_voltage(opt.clipped_rule, b->dev[d]->vmax,
                                                   dev_stroke(b, xd, d), Fk[d], u);
                } else if (opt.control == LF_CONTROL_SLIDING) {
                    const lf_bdevice *dv = b->dev[d];
                    double va = dv->type->voltage ? dv->type->voltage(dv->self) : V[d], ud = 0.0;
                    for (j = 0; j < N; j++)
                        ud -= Gk[d * N + j] * zd[j];
                    V[d] = lf_sliding_voltage(dv, &opt.sliding, y[d], dev_stroke(b, xd, d),
                                              dev_stroke(b, zd + n, d), Fk[d], va, u, ud, hc);
                } else {
                    V[d] = 0.0;
                }
            }
        } else if (!lqr && k == 0) {
            for (d = 0; d < nd; d++)
                V[d] = opt.voltage >= 0 ? opt.voltage : b->dev[d]->vmax;
        }
        /* A new command can make a force jump at t_k: an actuator's held
         * force, or a friction level dropped without a voltage lag (the
         * bristles let go within microseconds).  The peaks then include
         * the right limit t_k⁺ (the state at t_k with the force after the
         * jump: the new held force, or the device's force at the end of
         * the step), so that they converge in dt instead of lagging by a
         * step. */
        jumped = 0;
        if (sample && nd) {
            for (d = 0; d < nd; d++) {
                drop[d] = !active && k > 0 && V[d] < Vold[d] && b->dev[d]->has_law &&
                          !(b->dev[d]->tau_v > 0);
                jumped |= drop[d] || active;
                Vold[d] = V[d];
            }
        }
        for (d = 0; d < nd; d++) {
            r->mean_voltage[d] += V[d];
            if (r->volt) {
                r->volt[k * nd + d] = V[d];
                r->freq[k * nd + d] = lqr ? ureq[d] : NAN;
                r->force[k * nd + d] = Fk[d];
                r->stroke[k * nd + d] = y[d];
            }
        }
        /* ---- predictor: the structure without the devices' held forces ---- */
        SIZED(n, held_ground(2 * FIXED_N, GamT + nd * N, ag[k], zp),
              held_ground(N, GamT + nd * N, ag[k], zp));
        SIZED(n, axpy_cols(2 * FIXED_N, 2 * FIXED_N, PhiT, z, zp), axpy_cols(N, N, PhiT, z, zp));
        for (d = 0; d < nd; d++)
            yp[d] = dev_stroke(b, zp, d);
        /* ---- the held device forces ---- */
        if (active) {
            for (d = 0; d < nd; d++)
                Fbar[d] = Fend[d] = ureq[d];
        } else if (nd) {
            int it;
            /* first guess: the held forces extrapolated from the last two steps */
            for (d = 0; d < nd; d++)
                Fbar[d] = k >= 2 ? 2.0 * Fb1[d] - Fb2[d] : k == 1 ? Fb1[d] : Fk[d];
            for (it = 0; it < opt.max_iter; it++) {
                double worst = 0.0;
                for (d = 0; d < nd; d++) {
                    const lf_bdevice *dv = b->dev[d];
                    double dy = yp[d] - y[d], dd;
                    for (e = 0; e < nd; e++)
                        dy += S[d * nd + e] * Fbar[e];
                    if ((rc = dv->type->trial(dv->self, dy, h, V[d], &Fend[d], &Fmean[d], err)) !=
                        LF_OK)
                        goto done;
                    Fnew[d] = isnan(Fmean[d]) ? 0.5 * (Fk[d] + Fend[d]) : Fmean[d];
                    if (!isfinite(Fnew[d])) {
                        rc = lf_error_set(err, LF_EINTERNAL,
                                          "device %zu force is not finite at "
                                          "t = %g s",
                                          d + 1, tk);
                        goto done;
                    }
                    dd = fabs(Fnew[d] - Fbar[d]) / dv->fscale;
                    if (dd > worst)
                        worst = dd;
                }
                passes++;
                memcpy(Fbar, Fnew, nd * sizeof *Fbar);
                if (worst <= opt.tol || it + 1 == opt.max_iter) {
                    if (worst > r->coupling_worst)
                        r->coupling_worst = worst;
                    break;
                }
                for (d = 0; d < nd; d++)
                    b->dev[d]->type->revert(b->dev[d]->self);
            }
            for (d = 0; d < nd; d++) {
                b->dev[d]->type->commit(b->dev[d]->self);
                Fb2[d] = Fb1[d];
                Fb1[d] = Fbar[d];
            }
        }
        if (jumped) {
            for (i = 0; i < n; i++) {
                double a = acc[i];
                for (d = 0; d < nd; d++)
                    if (active || drop[d])
                        a += MiL[i * nd + d] * (Fk[d] - (active ? Fbar[d] : Fend[d]));
                if (fabs(a) > r->peak_accel[i])
                    r->peak_accel[i] = fabs(a);
            }
        }
        /* ---- the exact step with the held forces ---- */
        {
            double mdx = 0.0;
            SIZED(n, axpy_cols(2 * FIXED_N, nd, GamT, Fbar, zp), axpy_cols(N, nd, GamT, Fbar, zp));
            /* input energy −∫ ẋᵀ M 1 a_g dt with a_g held: −ā·1ᵀM·Δx (exact) */
            for (i = 0; i < n; i++)
                mdx += m1[i] * (zp[i] - z[i]);
            e_in -= ag[k] * mdx;
            for (d = 0; d < nd; d++)
                r->work[d] += Fbar[d] * (dev_stroke(b, zp, d) - y[d]);
            memcpy(z, zp, N * sizeof *z);
            for (d = 0; d < nd; d++)
                Fk[d] = Fend[d];
        }
    }
    if (r->force && nd) {
        for (d = 0; d < nd; d++) {
            r->force[nsteps * nd + d] = Fk[d];
            r->stroke[nsteps * nd + d] = y[d];
            r->volt[nsteps * nd + d] = r->volt[(nsteps - 1) * nd + d];
            r->freq[nsteps * nd + d] = r->freq[(nsteps - 1) * nd + d];
        }
    }
    for (d = 0; d < nd; d++) {
        const lf_bdevice *dv = b->dev[d];
        r->mean_voltage[d] /= (double)nsteps;
        r->dissipated[d] =
            r->work[d] - (!active && dv->type->stored ? dv->type->stored(dv->self) : 0.0);
        r->e_devices += r->work[d];
    }
    r->e_input = e_in;
    r->e_damping = e_damp;
    r->balance = max_in > 0 ? worst_bal / max_in : 0.0;
    r->coupling_passes = passes;
    r->seconds = lfb_now() - t0;
    for (i = 0; i < n; i++)
        if (!isfinite(r->peak_drift[i]) || !isfinite(r->peak_accel[i])) {
            rc = lf_error_set(err, LF_EINTERNAL, "the response is not finite");
            goto done;
        }
    *out = r;
    r = NULL;
done:
    lf_building_result_free(r);
    free(w);
    return rc;
}

void lf_convergence_free(lf_convergence *c)
{
    if (!c)
        return;
    lf_building_result_free(c->coarse);
    lf_building_result_free(c->fine);
    free(c);
}

static void conv_check(lf_convergence *c, const double *a, const double *f, size_t n,
                       const char *name)
{
    size_t i;
    double top = 0.0;
    for (i = 0; i < n; i++)
        if (fabs(f[i]) > top)
            top = fabs(f[i]);
    for (i = 0; i < n; i++) {
        double ch;
        if (!(fabs(f[i]) > 1e-9 * top) || top == 0.0)
            continue;
        ch = fabs(a[i] - f[i]) / fabs(f[i]);
        c->nchecked++;
        if (ch > c->worst) {
            c->worst = ch;
            snprintf(c->worst_what, sizeof c->worst_what, "%s[%zu]", name, i + 1);
        }
    }
}

int lf_building_convergence(lf_building *b, const lf_ground *g, const lf_building_options *opt,
                            lf_convergence **out, lf_error *err)
{
    lf_building_options o;
    lf_convergence *c;
    int rc;
    if (!out)
        return lf_error_set(err, LF_EINTERNAL, "lf_building_convergence: NULL out");
    *out = NULL;
    if (opt)
        o = *opt;
    else
        lf_building_default_options(&o);
    o.dt = lf_building_dt(b, &o);
    o.control_dt = lf_building_control_dt(b, &o); /* the controller's clock stays while dt halves */
    if (!(c = calloc(1, sizeof *c)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    c->dt = o.dt;
    if ((rc = lf_building_run(b, g, &o, &c->coarse, err)) != LF_OK)
        goto fail;
    o.dt *= 0.5;
    if ((rc = lf_building_run(b, g, &o, &c->fine, err)) != LF_OK)
        goto fail;
    conv_check(c, c->coarse->peak_drift, c->fine->peak_drift, c->fine->n, "peak_drift");
    conv_check(c, c->coarse->peak_accel, c->fine->peak_accel, c->fine->n, "peak_accel");
    conv_check(c, c->coarse->peak_disp, c->fine->peak_disp, c->fine->n, "peak_disp");
    conv_check(c, c->coarse->peak_force, c->fine->peak_force, c->fine->nd, "peak_device_force");
    conv_check(c, c->coarse->peak_stroke, c->fine->peak_stroke, c->fine->nd, "peak_device_stroke");
    *out = c;
    return LF_OK;
fail:
    lf_convergence_free(c);
    return rc;
}
