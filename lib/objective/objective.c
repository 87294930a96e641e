/* lugrefit — the objective: parameter map, residuals, sums of squares and
 * the Jacobian over one or several histories (see objective.h). */
#include "lugrefit/objective.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/replay.h"

#define MAXP LF_MODEL_MAX_PARAMS
/* the fraction of the Coulomb level that scales a force parameter */
#define LF_OBJ_FORCE_SCALE 0.01
/* the relative step of the central differences (in u, at least this much) */
#define LF_OBJ_FD_STEP 1e-6
/* a positive parameter whose lower bound is not positive: hi times this */
#define LF_OBJ_LOG_FLOOR 1e-12
/* the sliding line uses samples faster than this fraction of v_max */
#define LF_OBJ_SLIDING_FRACTION 0.3
/* ... and needs at least this many of them */
#define LF_OBJ_SLIDING_MIN 10

struct lf_objective {
    const lf_model *m;
    const lf_history **h; /* nh (the array is the objective's) */
    size_t nh, n, np, nfree, nmax;
    double *w;            /* nh weights */
    double *sw;           /* nh √weights */
    int between;          /* LF_OBJECTIVE_OWN, _OTHER or an lf_between */
    int idx[MAXP];        /* model index of free variable k */
    int logp[MAXP];       /* u = ln θ (1) or θ / scale (0) */
    double scale[MAXP];   /* θ per unit of u (linear coordinates) */
    double lo[MAXP], hi[MAXP]; /* bounds in u */
    double theta[MAXP];   /* the reference vector */
    double vmax;          /* [m/s] fastest |v| of the histories */
    double *F, *dF;       /* scratch: nmax, nmax × np */
    double *rp, *rm;      /* scratch for central differences: n each */
    int analytic;         /* 1: forward sensitivities; 0: central differences */
    char why[192];        /* why not analytic, "" */
    size_t evals, jevals;
};

/* ---- construction -------------------------------------------------------- */

lf_objective *lf_objective_alloc(const lf_model *m, const lf_history *const *h, size_t nh,
                                 const double *weights, lf_error *err)
{
    lf_objective *o;
    size_t f, i;
    if (!m || !h || nh == 0) {
        lf_error_set(err, LF_EINTERNAL, "lf_objective_alloc: NULL argument");
        return NULL;
    }
    for (f = 0; f < nh; f++) {
        if (!h[f] || !h[f]->f || h[f]->n < 2) {
            lf_error_set(err, LF_EDATA, "data set %zu has no force or too few samples", f + 1);
            return NULL;
        }
        if (weights && !(weights[f] > 0.0 && isfinite(weights[f]))) {
            lf_error_set(err, LF_EDATA, "data set %zu: the weight %g is not a positive number",
                         f + 1, weights[f]);
            return NULL;
        }
    }
    if (!(o = calloc(1, sizeof *o)) || !(o->w = malloc(2 * nh * sizeof *o->w)) ||
        !(o->h = malloc(nh * sizeof *o->h))) {
        if (o)
            free(o->w);
        free(o);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    o->sw = o->w + nh;
    o->m = m;
    memcpy(o->h, h, nh * sizeof *o->h);
    o->nh = nh;
    o->np = m->np;
    o->between = LF_OBJECTIVE_OWN;
    for (f = 0; f < nh; f++) {
        o->w[f] = weights ? weights[f] : 1.0;
        o->sw[f] = sqrt(o->w[f]);
        o->n += lf_history_count(h[f]);
        if (h[f]->n > o->nmax)
            o->nmax = h[f]->n;
        for (i = 0; i < h[f]->n; i++)
            if (fabs(h[f]->v[i]) > o->vmax)
                o->vmax = fabs(h[f]->v[i]);
    }
    o->analytic = lf_model_has_sensitivities(m, o->why, sizeof o->why);
    o->F = malloc(o->nmax * sizeof *o->F);
    o->dF = o->analytic ? malloc(o->nmax * o->np * sizeof *o->dF) : NULL;
    if (!o->analytic) {
        o->rp = malloc((o->n ? o->n : 1) * sizeof *o->rp);
        o->rm = malloc((o->n ? o->n : 1) * sizeof *o->rm);
    }
    if (!o->F || (o->analytic ? !o->dF : (!o->rp || !o->rm))) {
        lf_objective_free(o);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    lf_model_typical(m, o->theta);
    if (lf_objective_map(o, o->theta, NULL, NULL, NULL, err) != LF_OK) {
        lf_objective_free(o);
        return NULL;
    }
    return o;
}

void lf_objective_free(lf_objective *o)
{
    if (!o)
        return;
    free(o->w);
    free(o->h);
    free(o->F);
    free(o->dF);
    free(o->rp);
    free(o->rm);
    free(o);
}

/* the scale of a linear coordinate (the Fc-scale rule, objective.h) */
static double scale_of(const lf_objective *o, size_t j)
{
    const lf_param_info *pi = &o->m->param[j];
    const double fc = fabs(o->theta[LF_P_FC]);
    if (strcmp(pi->unit, "N.s/m") == 0 && fc > 0.0 && o->vmax > 0.0)
        return fc / o->vmax;
    if (strcmp(pi->unit, "N") == 0 && fc > 0.0)
        return LF_OBJ_FORCE_SCALE * fc;
    if (pi->typical != pi->null_value)
        return fabs(pi->typical - pi->null_value);
    if (pi->typical != 0.0)
        return fabs(pi->typical);
    return 1.0;
}

int lf_objective_map(lf_objective *o, const double *theta, const unsigned char *fixed,
                     const double *lo, const double *hi, lf_error *err)
{
    size_t j, k = 0;
    if (!o || !theta)
        return lf_error_set(err, LF_EINTERNAL, "lf_objective_map: NULL argument");
    if (theta != o->theta)
        memcpy(o->theta, theta, o->np * sizeof *theta);
    for (j = 0; j < o->np; j++) {
        const lf_param_info *pi = &o->m->param[j];
        double dlo = lo && !isnan(lo[j]) ? lo[j] : pi->lo;
        double dhi = hi && !isnan(hi[j]) ? hi[j] : pi->hi;
        if (fixed && fixed[j])
            continue;
        if (!(dlo < dhi))
            return lf_error_set(err, LF_EUSAGE,
                                "bounds for %s: the lower (%g) must be below the upper (%g)",
                                pi->name, dlo, dhi);
        o->idx[k] = (int)j;
        o->logp[k] = pi->positive;
        if (o->logp[k]) {
            o->scale[k] = 1.0;
            if (!(dlo > 0.0))
                dlo = dhi * LF_OBJ_LOG_FLOOR;
            o->lo[k] = log(dlo);
            o->hi[k] = isfinite(dhi) ? log(dhi) : INFINITY;
        } else {
            o->scale[k] = scale_of(o, j);
            o->lo[k] = isfinite(dlo) ? dlo / o->scale[k] : -INFINITY;
            o->hi[k] = isfinite(dhi) ? dhi / o->scale[k] : INFINITY;
        }
        k++;
    }
    o->nfree = k;
    return LF_OK;
}

int lf_objective_set_between(lf_objective *o, int between)
{
    int old = o->between;
    o->between = between;
    return old;
}

/* ---- the map ----------------------------------------------------------- */

size_t lf_objective_nres(const lf_objective *o) { return o->n; }
size_t lf_objective_nfree(const lf_objective *o) { return o->nfree; }
const lf_model *lf_objective_model(const lf_objective *o) { return o->m; }
const double *lf_objective_reference(const lf_objective *o) { return o->theta; }
size_t lf_objective_nhist(const lf_objective *o) { return o->nh; }
size_t lf_objective_evaluations(const lf_objective *o) { return o->evals; }
size_t lf_objective_jacobians(const lf_objective *o) { return o->jevals; }

double lf_objective_weight(const lf_objective *o, size_t f) { return f < o->nh ? o->w[f] : NAN; }

const lf_history *lf_objective_history(const lf_objective *o, size_t f)
{
    return f < o->nh ? o->h[f] : NULL;
}

int lf_objective_free_index(const lf_objective *o, size_t k)
{
    return k < o->nfree ? o->idx[k] : -1;
}

int lf_objective_is_log(const lf_objective *o, size_t k) { return k < o->nfree && o->logp[k]; }

double lf_objective_scale(const lf_objective *o, size_t k)
{
    return k < o->nfree ? o->scale[k] : NAN;
}

void lf_objective_u_to_theta(const lf_objective *o, const double *u, double *th)
{
    size_t k;
    memcpy(th, o->theta, o->np * sizeof *th);
    for (k = 0; k < o->nfree; k++)
        th[o->idx[k]] = o->logp[k] ? exp(u[k]) : u[k] * o->scale[k];
}

void lf_objective_theta_to_u(const lf_objective *o, const double *th, double *u)
{
    size_t k;
    for (k = 0; k < o->nfree; k++)
        u[k] = o->logp[k] ? log(th[o->idx[k]]) : th[o->idx[k]] / o->scale[k];
}

void lf_objective_bounds(const lf_objective *o, double *lo, double *hi)
{
    memcpy(lo, o->lo, o->nfree * sizeof *lo);
    memcpy(hi, o->hi, o->nfree * sizeof *hi);
}

void lf_objective_clamp(const lf_objective *o, double *u)
{
    size_t k;
    for (k = 0; k < o->nfree; k++)
        u[k] = u[k] < o->lo[k] ? o->lo[k] : (u[k] > o->hi[k] ? o->hi[k] : u[k]);
}

double lf_objective_dtheta_du(const lf_objective *o, size_t k, const double *th)
{
    return o->logp[k] ? th[o->idx[k]] : o->scale[k];
}

int lf_objective_jacobian_analytic(const lf_objective *o, const char **why)
{
    if (why)
        *why = o->analytic ? "" : o->why;
    return o->analytic;
}

/* ---- evaluation -------------------------------------------------------- */

/* the replay options of history f */
static void options_of(const lf_objective *o, size_t f, lf_replay_options *ro)
{
    lf_replay_default_options(ro);
    if (o->between == LF_OBJECTIVE_OTHER)
        ro->between =
            o->h[f]->between == LF_BETWEEN_SMOOTH ? LF_BETWEEN_LINEAR : LF_BETWEEN_SMOOTH;
    else if (o->between >= 0)
        ro->between = o->between;
}

int lf_objective_force(lf_objective *o, size_t f, const double *th, double *F, lf_error *err)
{
    lf_replay_options ro;
    if (f >= o->nh)
        return lf_error_set(err, LF_EINTERNAL, "lf_objective_force: no history %zu", f);
    options_of(o, f, &ro);
    return lf_replay_opt(o->m, th, o->h[f], &ro, F, NULL, err);
}

/* Residuals only, into r (all files).  0 ok, 1 unusable point. */
static int residuals_theta(lf_objective *o, const double *th, double *r)
{
    size_t f, i, row = 0;
    if (lf_model_check(o->m, th, NULL) != LF_OK)
        return 1;
    for (f = 0; f < o->nh; f++) {
        const lf_history *h = o->h[f];
        const double sw = o->sw[f];
        if (lf_objective_force(o, f, th, o->F, NULL) != LF_OK)
            return 1;
        for (i = 0; i < h->n; i++) {
            if (h->mask && !h->mask[i])
                continue;
            r[row] = sw * (h->f[i] - o->F[i]);
            if (!isfinite(r[row]))
                return 1;
            row++;
        }
    }
    return 0;
}

int lf_objective_residuals(lf_objective *o, const double *th, double *r, double *ssr)
{
    size_t i;
    double s = 0.0;
    if (residuals_theta(o, th, r) != 0)
        return 1;
    if (ssr) {
        for (i = 0; i < o->n; i++)
            s += r[i] * r[i];
        *ssr = s;
    }
    return 0;
}

static int residuals_u(lf_objective *o, const double *u, double *r)
{
    double th[MAXP];
    lf_objective_u_to_theta(o, u, th);
    return residuals_theta(o, th, r);
}

/* Central differences in u, one-sided at the edge of the model's domain. */
static int jacobian_fd(lf_objective *o, const double *u, double *J)
{
    double up[MAXP];
    size_t k, i;
    memcpy(up, u, o->nfree * sizeof *up);
    for (k = 0; k < o->nfree; k++) {
        double d = LF_OBJ_FD_STEP * fmax(1.0, fabs(u[k])), dp = d, dm = d;
        up[k] = u[k] + d;
        if (residuals_u(o, up, o->rp) != 0) {
            up[k] = u[k];
            if (residuals_u(o, up, o->rp) != 0)
                return 1;
            dp = 0.0;
        }
        up[k] = u[k] - d;
        if (residuals_u(o, up, o->rm) != 0) {
            up[k] = u[k];
            if (dp == 0.0 || residuals_u(o, up, o->rm) != 0)
                return 1;
            dm = 0.0;
        }
        up[k] = u[k];
        for (i = 0; i < o->n; i++)
            J[i * o->nfree + k] = (o->rp[i] - o->rm[i]) / (dp + dm);
    }
    return 0;
}

int lf_objective_eval(lf_objective *o, const double *u, double *r, double *J)
{
    double th[MAXP], d[MAXP];
    size_t f, i, k, row = 0;
    if (!J || !o->analytic) {
        if (r && residuals_u(o, u, r) != 0)
            return 1;
        if (J && jacobian_fd(o, u, J) != 0)
            return 1;
        o->evals++;
        if (J)
            o->jevals++;
        return 0;
    }
    lf_objective_u_to_theta(o, u, th);
    if (lf_model_check(o->m, th, NULL) != LF_OK)
        return 1;
    for (k = 0; k < o->nfree; k++)
        d[k] = lf_objective_dtheta_du(o, k, th);
    for (f = 0; f < o->nh; f++) {
        const lf_history *h = o->h[f];
        const double sw = o->sw[f];
        lf_replay_options ro;
        options_of(o, f, &ro);
        if (lf_replay_sensitivities(o->m, th, h, &ro, o->F, o->dF, NULL) != LF_OK)
            return 1;
        for (i = 0; i < h->n; i++) {
            const double *dFi = o->dF + i * o->np;
            double *Ji = J + row * o->nfree;
            if (h->mask && !h->mask[i])
                continue;
            if (r) {
                r[row] = sw * (h->f[i] - o->F[i]);
                if (!isfinite(r[row]))
                    return 1;
            }
            for (k = 0; k < o->nfree; k++) {
                Ji[k] = -sw * dFi[o->idx[k]] * d[k];
                if (!isfinite(Ji[k]))
                    return 1;
            }
            row++;
        }
    }
    o->evals++;
    o->jevals++;
    return 0;
}

double lf_objective_ssr(lf_objective *o, const double *th)
{
    double s = 0.0, x;
    size_t f, i;
    if (lf_model_check(o->m, th, NULL) != LF_OK)
        return NAN;
    for (f = 0; f < o->nh; f++) {
        const lf_history *h = o->h[f];
        if (o->between == LF_OBJECTIVE_OWN && !o->m->n_effects) {
            /* the base model's own kernel: no force array */
            if (lf_replay_ssr(o->m, th, h, &x, NULL, NULL) != LF_OK)
                return NAN;
            s += o->w[f] * x;
            continue;
        }
        if (lf_objective_force(o, f, th, o->F, NULL) != LF_OK)
            return NAN;
        x = 0.0;
        for (i = 0; i < h->n; i++)
            if (!h->mask || h->mask[i])
                x += (h->f[i] - o->F[i]) * (h->f[i] - o->F[i]);
        s += o->w[f] * x;
    }
    return isfinite(s) ? s : NAN;
}

/* ---- what the data say -------------------------------------------------- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int lf_objective_data_ranges(const lf_objective *o, lf_data_ranges *ds, lf_error *err)
{
    const lf_history *const *h = o->h;
    size_t f, i, cnt = 0, nv = 0, ntot = 0;
    double sx = 0, sy = 0, sxx = 0, sxy = 0, ff = 0, *va;
    memset(ds, 0, sizeof *ds);
    for (f = 0; f < o->nh; f++) {
        double mean = 0.0;
        for (i = 0; i < h[f]->n; i++) {
            ds->vmax = fmax(ds->vmax, fabs(h[f]->v[i]));
            mean += h[f]->x[i];
        }
        mean /= (double)h[f]->n;
        for (i = 0; i < h[f]->n; i++)
            ds->xamp = fmax(ds->xamp, fabs(h[f]->x[i] - mean));
        ntot += h[f]->n;
    }
    if (!(ds->vmax > 0.0) || !(ds->xamp > 0.0))
        return lf_error_set(err, LF_EDATA, "the stroke never moves: nothing to fit");
    va = malloc(ntot * sizeof *va);
    if (!va)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    /* the sliding line uses samples fast against the fastest of all the
     * files: a slow test's sliding may sit on the Stribeck curve */
    for (f = 0; f < o->nh; f++) {
        const double vm = ds->vmax;
        for (i = 0; i < h[f]->n; i++) {
            double v = h[f]->v[i];
            if (h[f]->mask && !h[f]->mask[i])
                continue;
            ff += h[f]->f[i] * h[f]->f[i];
            if (v != 0.0)
                va[nv++] = fabs(v);
            if (fabs(v) > LF_OBJ_SLIDING_FRACTION * vm) {
                double y = (v > 0 ? 1.0 : -1.0) * h[f]->f[i], x = fabs(v);
                sx += x;
                sy += y;
                sxx += x * x;
                sxy += x * y;
                cnt++;
            }
        }
    }
    if (nv) {
        qsort(va, nv, sizeof *va, cmp_double);
        ds->vmed = va[nv / 2];
    } else {
        ds->vmed = ds->vmax;
    }
    free(va);
    ds->frms = sqrt(ff / (double)(ntot ? ntot : 1));
    if (cnt >= LF_OBJ_SLIDING_MIN) {
        double den = (double)cnt * sxx - sx * sx;
        ds->s2_0 = den > 0 ? ((double)cnt * sxy - sx * sy) / den : 0.0;
        if (ds->s2_0 < 0)
            ds->s2_0 = 0.0;
        ds->fc0 = (sy - ds->s2_0 * sx) / (double)cnt;
    }
    if (!(ds->fc0 > 0.0)) {
        ds->fc0 = ds->frms;
        ds->s2_0 = 0.0;
    }
    if (!(ds->fc0 > 0.0))
        return lf_error_set(err, LF_EDATA, "the measured force is zero: nothing to fit");
    return LF_OK;
}
