/* lugrefit — stages 4 and 5 of the fit (fit.h): the uncertainty at the
 * optimum, identifiability in words, and what the estimates owe to the
 * between-sample model. */
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit/priv.h"

#define MAXP LF_MODEL_MAX_PARAMS
/* the chord iteration of step 5: steps, and halvings of a step */
#define LF_FIT_BETWEEN_STEPS 8
#define LF_FIT_BETWEEN_HALVINGS 5
/* the profile correction of an interval half-width stays within */
#define LF_FIT_CI_CORR_MIN 0.5
#define LF_FIT_CI_CORR_MAX 3.0
/* a singular value below this fraction of the largest counts as zero */
#define LF_FIT_SV_RTOL 1e-13

char *lf_fit_dupfmt(const char *fmt, ...)
{
    va_list ap;
    char buf[1024], *s;
    size_t n;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    n = strlen(buf) + 1;
    s = malloc(n);
    if (s)
        memcpy(s, buf, n);
    return s;
}

void lf_fit_warn(lf_fit_result *res, const char *fmt, ...)
{
    va_list ap;
    size_t len = strlen(res->warnings);
    if (len + 2 >= sizeof res->warnings)
        return;
    if (len)
        res->warnings[len++] = ' ';
    va_start(ap, fmt);
    vsnprintf(res->warnings + len, sizeof res->warnings - len, fmt, ap);
    va_end(ap);
}

static const char *pin_advice(int j, const double *th, char *buf, size_t size)
{
    double d = th[LF_P_FC] / th[LF_P_SIGMA0];
    switch (j) {
    case LF_P_SIGMA0:
        snprintf(buf, size,
                 "The stiffness shows only in the first ~2·Fc/sigma0 = %.3g m of stroke after each "
                 "reversal: more reversals, sampled faster, would pin it.",
                 2 * d);
        break;
    case LF_P_SIGMA1:
        snprintf(buf, size,
                 "A test with small-amplitude, high-frequency motion inside the presliding range "
                 "(stroke amplitude below Fc/sigma0 = %.3g m, e.g. a 20-50 Hz dither about a held "
                 "position) would pin it: there F = sigma0*x + (sigma1+sigma2)*v and the damping "
                 "shows in the force's phase.",
                 d);
        break;
    case LF_P_SIGMA2:
        snprintf(buf, size, "It is the slope of the sliding force against velocity: a test "
                            "sliding at several higher constant velocities would pin it.");
        break;
    case LF_P_FC:
    case LF_P_FS:
        snprintf(buf, size,
                 "Fs shows just after breakaway and Fc well above vs = %.3g m/s: a test with "
                 "holds (sticking) and with fast sliding would separate them.",
                 th[LF_P_VS]);
        break;
    case LF_P_VS:
        snprintf(buf, size,
                 "A test that slides at constant velocities between 0.3*vs and 3*vs (%.3g to "
                 "%.3g m/s, e.g. the ramps of a 'steps' program) would pin it.",
                 0.3 * th[LF_P_VS], 3 * th[LF_P_VS]);
        break;
    default:
        snprintf(buf, size, "A test that exercises it more strongly would pin it.");
    }
    return buf;
}


/* The residuals r and their sum of squares *ss at θ in each history's
 * other between-sample model.  0 when the model cannot be replayed there. */
static int alt_residuals(lf_objective *o, const double *th, double *r, double *ss)
{
    int old = lf_objective_set_between(o, LF_OBJECTIVE_OTHER), bad;
    bad = lf_objective_residuals(o, th, r, ss);
    lf_objective_set_between(o, old);
    return !bad && isfinite(*ss);
}

/* Step 5 (fit.h): the fit under the other between-sample assumption,
 * linearised.  U (n × p, the left singular vectors of the relative
 * sensitivities), S, V and colscale come from the SVD of uncertainty();
 * thlo/thhi: the free parameters' bounds in θ.  The chord iteration
 *     w ← w + V·S⁻¹·Uᵀ·(f − F_alt(θ(w))),   θ_k(w) = θ̂_k·e^{w_k} (log)
 *                                          or θ̂_k + w_k·colscale_k,
 * held inside the bounds, from w = 0, eight times at most, a step that
 * raises the sum of squares halved (one replay of every file per try).
 * A rejection of the other model is claimed only when it survives what a
 * further step could still gain, ‖Uᵀr‖². */
static void between_dependence(lf_objective *o, const double *th, const gsl_matrix *U,
                               const gsl_vector *S, const gsl_matrix *V,
                               const double *colscale, const double *thlo,
                               const double *thhi, lf_fit_result *res)
{
    const lf_model *m = lf_objective_model(o);
    const lf_history *h0 = lf_objective_history(o, 0);
    const size_t n = lf_objective_nres(o), p = lf_objective_nfree(o), np = m->np;
    lf_paramset *ps = res->params;
    double ta[MAXP], w[MAXP], g[MAXP], *r = malloc(n * sizeof *r), *r2 = malloc(n * sizeof *r2);
    double smax, rms = NAN, dchi, ss = 0.0, pred;
    double worst = 0.0;
    int kworst = -1, settled;
    size_t i, k;
    int it, alt;
    if (!r || !r2 || p == 0)
        goto done;
    alt = h0->between == LF_BETWEEN_SMOOTH ? LF_BETWEEN_LINEAR : LF_BETWEEN_SMOOTH;
    res->between = (int)h0->between;
    snprintf(ps->fit.between, sizeof ps->fit.between, "%s", lf_between_name(h0->between));
    snprintf(ps->fit.between_alt, sizeof ps->fit.between_alt, "%s",
             lf_between_name((lf_between)alt));
    smax = gsl_vector_get(S, 0);
    memcpy(ta, th, np * sizeof *ta);
    memset(w, 0, sizeof w);
    if (!alt_residuals(o, ta, r, &ss))
        goto done;
    for (it = 0; it < LF_FIT_BETWEEN_STEPS; it++) {
        double dw[MAXP], lam = 1.0, wmax = 0.0;
        int bt, accepted = 0;
        /* g = S⁻¹·Uᵀ·r, then dw = V·g */
        for (k = 0; k < p; k++) {
            double sk = gsl_vector_get(S, k), d = 0.0;
            for (i = 0; i < n; i++)
                d += gsl_matrix_get(U, i, k) * r[i];
            g[k] = sk > LF_FIT_SV_RTOL * smax ? d / sk : 0.0;
        }
        for (k = 0; k < p; k++) {
            dw[k] = 0.0;
            for (i = 0; i < p; i++)
                dw[k] += gsl_matrix_get(V, k, i) * g[i];
        }
        /* a step that raises the sum of squares is halved (the other
         * model's SSR can be rough, e.g. with a clearance), at most 4 times */
        for (bt = 0; bt < LF_FIT_BETWEEN_HALVINGS && !accepted; bt++, lam *= 0.5) {
            double tt[MAXP], st;
            memcpy(tt, ta, np * sizeof *tt);
            for (k = 0; k < p; k++) {
                const int a = lf_objective_free_index(o, k);
                double wk = w[k] + lam * dw[k];
                double v = lf_objective_is_log(o, k) ? th[a] * exp(fmax(fmin(wk, 50.0), -50.0))
                                      : th[a] + wk * colscale[k];
                tt[a] = fmin(fmax(v, thlo[k]), thhi[k]);
            }
            if (!alt_residuals(o, tt, r2, &st) || !(st <= ss))
                continue;
            accepted = 1;
            for (k = 0; k < p; k++) {
                w[k] += lam * dw[k];
                wmax = fmax(wmax, fabs(lam * dw[k]));
            }
            memcpy(ta, tt, np * sizeof *ta);
            memcpy(r, r2, n * sizeof *r);
            ss = st;
        }
        if (!accepted || wmax < 1e-6)
            break;
    }
    /* what a further Gauss-Newton step could still gain, ‖Uᵀr‖² (first
     * order): a rejection of the other model must survive it */
    pred = 0.0;
    for (k = 0; k < p; k++) {
        double sk = gsl_vector_get(S, k), d = 0.0;
        if (!(sk > LF_FIT_SV_RTOL * smax))
            continue;
        for (i = 0; i < n; i++)
            d += gsl_matrix_get(U, i, k) * r[i];
        pred += d * d;
    }
    rms = sqrt(ss / (double)n);
    res->between_rms = rms;
    ps->fit.between_alt_rms = rms;
    /* which assumption the data prefer: ΔSSR in units of σ²; beyond
     * χ²₁(0.999) = 10.83 the data reject the other.  The linearised refit
     * can only overstate the other's SSR: a preference for the other is
     * safe, a rejection of it only once the refit has settled. */
    dchi = (rms * rms - res->rms * res->rms) * (double)n / (res->sigma * res->sigma);
    res->between_dchi = dchi;
    settled = dchi - pred / (res->sigma * res->sigma) >= LF_FIT_BETWEEN_DECISIVE ||
              pred < res->sigma * res->sigma;
    for (k = 0; k < p; k++) {
        const int a = lf_objective_free_index(o, k);
        double shift = ta[a] - th[a], se = ps->stderr_[a];
        res->between_value[a] = ta[a];
        ps->between_shift[a] = shift;
        ps->between_sensitive[a] = (signed char)(isfinite(se) && fabs(shift) > se &&
                                                 fabs(dchi) < LF_FIT_BETWEEN_DECISIVE);
        if (isfinite(se) && fabs(shift) / se > fabs(worst))
            worst = fabs(shift) / se, kworst = (int)k;
    }
    if (dchi <= -LF_FIT_BETWEEN_DECISIVE)
        lf_fit_warn(res,
             "The data fit a %s stroke between samples better than the %s one fitted (a sum "
             "of squares lower by %.3g times the noise variance): refit with --between %s.",
             lf_between_name((lf_between)alt), lf_between_name(h0->between), -dchi,
             lf_between_name((lf_between)alt));
    if (dchi >= LF_FIT_BETWEEN_DECISIVE && !settled) {
        snprintf(res->between_summary, sizeof res->between_summary,
                 "The refit under a %s stroke between samples, linearised, did not settle far "
                 "enough to compare the two: refit with --between %s to see how far the "
                 "estimates depend on what the stroke does between samples.",
                 alt == LF_BETWEEN_LINEAR ? "straight-line" : "smooth",
                 lf_between_name((lf_between)alt));
    } else if (dchi >= LF_FIT_BETWEEN_DECISIVE && kworst >= 0 && worst > 1.0) {
        const int a = lf_objective_free_index(o, kworst);
        snprintf(res->between_summary, sizeof res->between_summary,
                 "Under a %s stroke between samples the estimates would move by up to %.2g "
                 "standard errors (%s: %.4g instead of %.4g %s), but the data reject that "
                 "assumption: it leaves a sum of squares higher by %.3g times the noise "
                 "variance.",
                 alt == LF_BETWEEN_LINEAR ? "straight-line" : "smooth", worst,
                 m->param[a].name, ta[a], th[a], m->param[a].unit, dchi);
    }
    for (k = 0; k < p; k++) {
        const int a = lf_objective_free_index(o, k);
        const lf_param_info *pi = &m->param[a];
        double shift = ta[a] - th[a], se = ps->stderr_[a], ratio = fabs(shift) / se;
        if (ps->between_sensitive[a] > 0 && !ps->between_note[a]) {
            /* the interval between samples; the shift, a discretisation's,
             * falls with it while the standard error falls with its square
             * root (at a fixed test length): ratio ∝ √h */
            double dt = h0->n > 1 ? (h0->t[h0->n - 1] - h0->t[0]) /
                                             (double)(h0->n - 1)
                                       : NAN;
            double rate = 1.0 / dt, pin = rate * ratio * ratio;
            ps->between_note[a] = lf_fit_dupfmt(
                "%s depends on what the stroke does between samples, and these data cannot "
                "tell: refitted with a %s stroke between samples (instead of %s) it moves from "
                "%.4g to %.4g %s, %.1f standard errors, while the fit is as good (the sums of "
                "squares differ by %.2g times the noise variance). It is set by what happens "
                "inside one %.3g ms sample interval (the presliding range Fc/sigma0 = %.3g m "
                "takes a few ms to cross): sample faster — about %.3g Hz instead of %.3g Hz "
                "would bring the difference below one standard error, if it falls in "
                "proportion to the sample interval — or use a test designed for it.",
                pi->name, alt == LF_BETWEEN_LINEAR ? "straight-line" : "smooth",
                alt == LF_BETWEEN_LINEAR ? "a smooth one" : "a straight line", th[a], ta[a],
                pi->unit, ratio, fabs(dchi), 1e3 * dt, th[LF_P_FC] / th[LF_P_SIGMA0], pin, rate);
        }
    }
done:
    free(r);
    free(r2);
}

/* The 95 % interval of free parameter j, corrected along its profile: the
 * linearised interval moves θ_j by ±tq·se with the other parameters on
 * their conditional optimum (the covariance column: the profile's path to
 * first order), which should raise the SSR by tq²·s².  The SSR actually
 * reached there, a·s², says how far the quadratic picture is off on each
 * side; the half-widths are scaled by √(tq²/a) (in [0.5, 3]: the
 * correction of a mildly curved SSR, not a search).  *cl, *ch: the
 * factors below and above (1 when the step leaves the bounds or the model
 * cannot be evaluated).  2 replays of every file. */
static void profile_corrections(lf_objective *o, const double *th, const lf_fit_result *res,
                                size_t j, double tq, const double *colscale, const double *ulo,
                                const double *uhi, double *cl, double *ch)
{
    const lf_model *m = lf_objective_model(o);
    const size_t p = lf_objective_nfree(o), np = m->np;
    const int a = lf_objective_free_index(o, j);
    const double se = sqrt(res->cov[(size_t)a * np + (size_t)a]), s2 = res->sigma * res->sigma;
    int side;
    *cl = *ch = 1.0;
    if (!(se > 0.0) || !isfinite(se) || !(s2 > 0.0))
        return;
    for (side = -1; side <= 1; side += 2) {
        double t2[MAXP], ssr, f;
        size_t k;
        int ok = 1;
        memcpy(t2, th, np * sizeof *t2);
        for (k = 0; k < p; k++) {
            const int b = lf_objective_free_index(o, k);
            /* Δθ_b = side·tq·cov_bj/se_j; in the fitted variable u */
            double d = side * tq * res->cov[(size_t)b * np + (size_t)a] / se, du;
            if (!isfinite(d)) {
                ok = 0;
                break;
            }
            du = lf_objective_is_log(o, k) ? d / colscale[k] : d / lf_objective_scale(o, k);
            if (lf_objective_is_log(o, k)) {
                double uu = log(th[b]) + du;
                if (uu < ulo[k] || uu > uhi[k])
                    ok = 0;
                t2[b] = exp(uu);
            } else {
                double uu = th[b] / lf_objective_scale(o, k) + du;
                if (uu < ulo[k] || uu > uhi[k])
                    ok = 0;
                t2[b] = uu * lf_objective_scale(o, k);
            }
        }
        if (!ok)
            continue;
        ssr = lf_objective_ssr(o, t2);
        if (!isfinite(ssr) || !(ssr > res->ssr))
            continue;
        f = sqrt(tq * tq * s2 / (ssr - res->ssr));
        f = f < LF_FIT_CI_CORR_MIN ? LF_FIT_CI_CORR_MIN : (f > LF_FIT_CI_CORR_MAX ? LF_FIT_CI_CORR_MAX : f);
        if (side < 0)
            *cl = f;
        else
            *ch = f;
    }
}

int lf_fit_uncertainty(lf_objective *o, const double *u, lf_fit_result *res, lf_error *err)
{
    double ulo[MAXP], uhi[MAXP];
    const lf_model *m = lf_objective_model(o);
    const size_t n = lf_objective_nres(o), p = lf_objective_nfree(o), np = m->np;
    double th[MAXP], *J = NULL, *r = NULL, colscale[MAXP], tq;
    gsl_matrix *A = NULL, *V = NULL, *U = NULL;
    gsl_vector *S = NULL, *work = NULL;
    size_t i, j, k;
    int rc = LF_OK;
    lf_paramset *ps = res->params;

    lf_objective_bounds(o, ulo, uhi);
    lf_objective_u_to_theta(o, u, th);
    J = malloc(n * p * sizeof *J);
    r = malloc(n * sizeof *r);
    res->cov = malloc(np * np * sizeof(double));
    res->corr = malloc(np * np * sizeof(double));
    res->null_vector = calloc(p ? p : 1, sizeof(double));
    if (!J || !r || !res->cov || !res->corr || !res->null_vector) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    for (i = 0; i < np * np; i++)
        res->cov[i] = res->corr[i] = NAN;
    if (lf_objective_eval(o, u, r, J) != 0) {
        rc = lf_error_set(err, LF_EINTERNAL, "the model cannot be evaluated at the optimum");
        goto done;
    }
    res->sigma = n > p ? sqrt(res->ssr / (double)(n - p)) : NAN;
    if (p == 0)
        goto done;
    A = gsl_matrix_alloc(n, p);
    V = gsl_matrix_alloc(p, p);
    S = gsl_vector_alloc(p);
    work = gsl_vector_alloc(p);
    if (!A || !V || !S || !work) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    /* relative sensitivities: ∂F/∂ln θ (∂F/∂θ · θ), or · scale at θ = 0 */
    for (k = 0; k < p; k++) {
        double d = lf_objective_dtheta_du(o, k, th), t = th[lf_objective_free_index(o, k)];
        colscale[k] = t != 0.0 ? fabs(t) : lf_objective_scale(o, k);
        for (i = 0; i < n; i++)
            gsl_matrix_set(A, i, k, -J[i * p + k] / d * colscale[k]);
    }
    for (k = 0; k < p; k++) {
        double s = 0.0;
        for (i = 0; i < n; i++)
            s += gsl_matrix_get(A, i, k) * gsl_matrix_get(A, i, k);
        res->rel_effect[lf_objective_free_index(o, k)] = sqrt(s / (double)n);
    }
    if (gsl_linalg_SV_decomp(A, V, S, work) != GSL_SUCCESS) {
        rc = lf_error_set(err, LF_EINTERNAL, "SVD of the Jacobian failed");
        goto done;
    }
    {
        double smax = gsl_vector_get(S, 0);
        for (k = 0; k < p; k++)
            res->singular[k] = gsl_vector_get(S, k) / res->sigma;
        for (k = 0; k < p; k++)
            res->null_vector[k] = gsl_matrix_get(V, k, p - 1);
        /* covariance of the relative parameters: s²·V·Σ⁻²·Vᵀ */
        for (j = 0; j < p; j++)
            for (k = 0; k < p; k++) {
                double cjk = 0.0;
                for (i = 0; i < p; i++) {
                    double si = gsl_vector_get(S, i);
                    if (si > LF_FIT_SV_RTOL * smax)
                        cjk += gsl_matrix_get(V, j, i) * gsl_matrix_get(V, k, i) / (si * si);
                    else if (j == k && fabs(gsl_matrix_get(V, j, i)) > 1e-6)
                        cjk = INFINITY;
                }
                res->cov[(size_t)lf_objective_free_index(o, j) * np + (size_t)lf_objective_free_index(o, k)] =
                    res->sigma * res->sigma * cjk * colscale[j] * colscale[k];
            }
    }
    /* A now holds U */
    U = A;
    tq = n > p + 1 ? gsl_cdf_tdist_Pinv(0.975, (double)(n - p)) : 1.96;
    for (j = 0; j < p; j++) {
        const int a = lf_objective_free_index(o, j);
        double var = res->cov[(size_t)a * np + (size_t)a], se = sqrt(var), rel;
        for (k = 0; k < p; k++) {
            const int b = lf_objective_free_index(o, k);
            double vb = res->cov[(size_t)b * np + (size_t)b];
            res->corr[(size_t)a * np + (size_t)b] =
                res->cov[(size_t)a * np + (size_t)b] / sqrt(var * vb);
        }
        ps->stderr_[a] = se;
        /* relative precision; a value of exactly 0 (on its bound) cannot be
         * told from zero at all */
        rel = th[a] != 0.0 ? se / fabs(th[a]) : INFINITY;
        {
            double cl, ch;
            profile_corrections(o, th, res, j, tq, colscale, ulo, uhi, &cl, &ch);
            if (lf_objective_is_log(o, j)) {
                ps->ci_lo[a] = th[a] * exp(-cl * tq * se / colscale[j]);
                ps->ci_hi[a] = th[a] * exp(ch * tq * se / colscale[j]);
            } else {
                ps->ci_lo[a] = th[a] - cl * tq * se;
                ps->ci_hi[a] = th[a] + ch * tq * se;
            }
        }
        /* identifiable: the 95 % interval is narrower than the value itself */
        ps->identifiable[a] = (signed char)(isfinite(rel) && tq * rel < 1.0);
        if (!ps->identifiable[a]) {
            char adv[512], conf[160] = "";
            double best = 0.0;
            int bk = -1;
            for (k = 0; k < p; k++) {
                double cc = res->corr[(size_t)a * np + (size_t)lf_objective_free_index(o, k)];
                if (k != j && isfinite(cc) && fabs(cc) > fabs(best)) {
                    best = cc;
                    bk = lf_objective_free_index(o, k);
                }
            }
            if (bk >= 0 && fabs(best) > 0.9)
                snprintf(conf, sizeof conf, " It trades off against %s (correlation %+.2f).",
                         m->param[bk].name, best);
            if (th[a] == 0.0) {
                /* the linearised effect of a value as large as the interval allows */
                double reach = tq * se, eff = res->rel_effect[a] * reach / colscale[j];
                res->explain[a] = lf_fit_dupfmt(
                    "%s cannot be told from zero in this test: the fit puts it at 0 (its lower "
                    "bound) and the data only bound it below %.3g %s; even that much would move "
                    "the force by %.3g N rms, against a residual of %.3g N.%s %s",
                    m->param[a].name, reach, m->param[a].unit, eff, res->sigma, conf,
                    pin_advice(a, th, adv, sizeof adv));
            } else {
                res->explain[a] = lf_fit_dupfmt(
                    "%s cannot be determined from this test: changing it by 100%% moves the "
                    "force by only %.3g N rms, against a residual of %.3g N, so its 95%% "
                    "interval (%.3g to %.3g %s) is wider than the value itself.%s %s",
                    m->param[a].name, res->rel_effect[a], res->sigma, ps->ci_lo[a],
                    ps->ci_hi[a], m->param[a].unit, conf, pin_advice(a, th, adv, sizeof adv));
            }
        }
    }
    {
        double thlo[MAXP], thhi[MAXP];
        for (k = 0; k < p; k++) {
            thlo[k] = lf_objective_is_log(o, k) ? exp(ulo[k]) : ulo[k] * lf_objective_scale(o, k);
            thhi[k] = lf_objective_is_log(o, k) ? exp(uhi[k]) : uhi[k] * lf_objective_scale(o, k);
        }
        between_dependence(o, th, U, S, V, colscale, thlo, thhi, res);
    }
done:
    free(J);
    free(r);
    gsl_matrix_free(A);
    gsl_matrix_free(V);
    gsl_vector_free(S);
    gsl_vector_free(work);
    return rc;
}

