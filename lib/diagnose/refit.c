/* lugrefit — the diagnosis' quick refits (see priv.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "diagnose/priv.h"
#include "lugrefit/replay.h"

int dg_counted(const lf_history *h, size_t i)
{
    return !h->mask || h->mask[i];
}

int dg_force(const lf_model *m, const lf_history *h, const double *theta, double *F, double *ssr)
{
    size_t i;
    double s = 0.0;
    if (lf_model_check(m, theta, NULL) != LF_OK)
        return 1;
    if (lf_replay(m, theta, h, F, NULL, NULL) != LF_OK)
        return 1;
    if (ssr) {
        for (i = 0; i < h->n; i++)
            if (dg_counted(h, i)) {
                double r = h->f[i] - F[i];
                s += r * r;
            }
        if (!isfinite(s))
            return 1;
        *ssr = s;
    }
    return 0;
}

void dg_fit_theta_to_u(const dg_fit *c, const double *theta, double *u)
{
    size_t k;
    for (k = 0; k < c->nfree; k++) {
        double th = theta[c->idx[k]];
        u[k] = c->logp[k] ? log(th) : th / c->scale[k];
    }
}

void dg_fit_u_to_theta(const dg_fit *c, const double *u, double *theta)
{
    size_t k;
    memcpy(theta, c->theta, c->m->np * sizeof *theta);
    for (k = 0; k < c->nfree; k++)
        theta[c->idx[k]] = c->logp[k] ? exp(u[k]) : u[k] * c->scale[k];
}

void dg_fit_clear(dg_fit *c)
{
    if (!c)
        return;
    free(c->F);
    free(c->dF);
    free(c->fd);
    c->F = c->dF = c->fd = NULL;
}

int dg_fit_init(dg_fit *c, const lf_model *m, const lf_history *h, const double *theta,
                const unsigned char *fixed, lf_error *err)
{
    size_t j, k = 0, i;
    memset(c, 0, sizeof *c);
    c->m = m;
    c->h = h;
    for (i = 0; i < h->n; i++)
        if (dg_counted(h, i))
            c->n++;
    memcpy(c->theta, theta, m->np * sizeof *theta);
#ifdef _OPENMP
    c->nthreads = omp_get_max_threads();
    if (c->nthreads < 1)
        c->nthreads = 1;
#else
    c->nthreads = 1;
#endif
    for (j = 0; j < m->np; j++) {
        const lf_param_info *pi = &m->param[j];
        double th = theta[j], lo = pi->lo, hi = pi->hi;
        if (fixed && fixed[j])
            continue;
        c->idx[k] = (int)j;
        c->logp[k] = pi->positive && th > 0.0;
        if (c->logp[k]) {
            if (j < LF_P_NBASE) {
                lo = fmax(lo, th * 1e-3);
                hi = fmin(hi, th * 1e3);
            }
            if (!(lo > 0.0))
                lo = th * 1e-12;
            c->lo[k] = log(lo);
            c->hi[k] = isfinite(hi) ? log(hi) : INFINITY;
            c->scale[k] = 1.0;
        } else {
            double sc = fabs(th);
            if (strcmp(pi->unit, "N") == 0 && j >= LF_P_NBASE)
                sc = fmax(sc, 0.01 * theta[LF_P_FC]);
            if (!(sc > 0.0))
                sc = fabs(pi->typical - pi->null_value);
            if (!(sc > 0.0))
                sc = fabs(pi->typical);
            if (!(sc > 0.0))
                sc = 1.0;
            c->scale[k] = sc;
            c->lo[k] = isfinite(lo) ? lo / sc : -INFINITY;
            c->hi[k] = isfinite(hi) ? hi / sc : INFINITY;
        }
        k++;
    }
    c->nfree = k;
    c->F = malloc(h->n * sizeof *c->F);
    c->fd = malloc((size_t)c->nthreads * 2 * h->n * sizeof *c->fd);
    if (!m->n_effects)
        c->dF = malloc(h->n * m->np * sizeof *c->dF);
    if (!c->F || !c->fd || (!m->n_effects && !c->dF)) {
        dg_fit_clear(c);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    return LF_OK;
}

/* One column by central differences (one-sided at a bound). */
static int fd_column(const dg_fit *c, const double *u0, size_t k, double *Fp, double *Fm,
                     double *col)
{
    double u[DG_MAXP], th[DG_MAXP], d = 1e-6 * fmax(1.0, fabs(u0[k])), dp = d, dm = d;
    size_t i, row = 0;
    const lf_history *h = c->h;
    memcpy(u, u0, c->nfree * sizeof *u);
    if (u0[k] + dp > c->hi[k])
        dp = 0.0;
    if (u0[k] - dm < c->lo[k])
        dm = 0.0;
    if (dp == 0.0 && dm == 0.0)
        dp = d; /* a degenerate interval: step out anyway */
    u[k] = u0[k] + dp;
    dg_fit_u_to_theta(c, u, th);
    if (dg_force(c->m, h, th, Fp, NULL) != 0) {
        if (dm == 0.0)
            return 1;
        dp = 0.0;
    }
    u[k] = u0[k] - dm;
    dg_fit_u_to_theta(c, u, th);
    if (dg_force(c->m, h, th, Fm, NULL) != 0) {
        if (dp == 0.0)
            return 1;
        dm = 0.0;
    }
    if (dp == 0.0 || dm == 0.0) {
        /* one-sided: the missing side is the centre */
        u[k] = u0[k];
        dg_fit_u_to_theta(c, u, th);
        if (dg_force(c->m, h, th, dp == 0.0 ? Fp : Fm, NULL) != 0)
            return 1;
    }
    for (i = 0; i < h->n; i++)
        if (dg_counted(h, i))
            col[row++] = (Fp[i] - Fm[i]) / (dp + dm);
    return 0;
}

int dg_fit_jacobian(dg_fit *c, const double *theta, size_t first, double *cols)
{
    double u[DG_MAXP];
    long k;
    int bad = 0;
    const lf_history *h = c->h;
    dg_fit_theta_to_u(c, theta, u);
    if (!c->m->n_effects) {
        size_t i, row = 0, np = c->m->np, kk;
        if (lf_replay_jacobian(c->m, theta, h, c->F, c->dF, NULL) != LF_OK)
            return 1;
        for (i = 0; i < h->n; i++) {
            if (!dg_counted(h, i))
                continue;
            for (kk = first; kk < c->nfree; kk++) {
                double dth = c->logp[kk] ? theta[c->idx[kk]] : c->scale[kk];
                cols[kk * c->n + row] = c->dF[i * np + (size_t)c->idx[kk]] * dth;
            }
            row++;
        }
        return 0;
    }
#pragma omp parallel for schedule(dynamic, 1) num_threads(c->nthreads)
    for (k = (long)first; k < (long)c->nfree; k++) {
        int t = 0;
#ifdef _OPENMP
        t = omp_get_thread_num();
#endif
        double *Fp = c->fd + (size_t)t * 2 * h->n, *Fm = Fp + h->n;
        if (fd_column(c, u, (size_t)k, Fp, Fm, cols + (size_t)k * c->n) != 0) {
#pragma omp atomic write
            bad = 1;
        }
    }
    return bad;
}

/* ---- Levenberg–Marquardt ------------------------------------------------
 *
 * A small dense LM for the refits (a few to a few tens of variables):
 * one Jacobian per accepted step, forward differences from the force at
 * the current point (p replays, in parallel), Marquardt's diagonal
 * scaling, Nielsen's damping update, and bounds by an active set
 * (a variable on a bound that the gradient pushes outwards is held there
 * for the step; the step is clamped into the box). */

/* Forward-difference Jacobian at u (F: the force there, all h->n). */
static int fwd_jacobian(dg_fit *c, const double *u, const double *F, double *cols)
{
    const lf_history *h = c->h;
    long k;
    int bad = 0;
    if (!c->m->n_effects) {
        double th[DG_MAXP];
        dg_fit_u_to_theta(c, u, th);
        return dg_fit_jacobian(c, th, 0, cols);
    }
#pragma omp parallel for schedule(dynamic, 1) num_threads(c->nthreads)
    for (k = 0; k < (long)c->nfree; k++) {
        int t = 0;
        double up[DG_MAXP], th[DG_MAXP], dd;
        double *Fp;
        size_t i, row = 0;
#ifdef _OPENMP
        t = omp_get_thread_num();
#endif
        Fp = c->fd + (size_t)t * 2 * h->n;
        memcpy(up, u, c->nfree * sizeof *up);
        dd = 1e-7 * fmax(1.0, fabs(u[k]));
        if (u[k] + dd > c->hi[k])
            dd = -dd;
        up[k] = u[k] + dd;
        dg_fit_u_to_theta(c, up, th);
        if (dg_force(c->m, h, th, Fp, NULL) != 0) {
            up[k] = u[k] - dd;
            dd = -dd;
            dg_fit_u_to_theta(c, up, th);
            if (dg_force(c->m, h, th, Fp, NULL) != 0) {
#pragma omp atomic write
                bad = 1;
                continue;
            }
        }
        for (i = 0; i < h->n; i++)
            if (dg_counted(h, i))
                cols[(size_t)k * c->n + row++] = (Fp[i] - F[i]) / dd;
    }
    return bad;
}

int dg_fit_run(dg_fit *c, double *theta, int max_iter, double *ssr, lf_error *err)
{
    const lf_history *h = c->h;
    const size_t p = c->nfree, n = c->n;
    double u[DG_MAXP], un[DG_MAXP], th[DG_MAXP], nrm[DG_MAXP];
    double R[DG_MAXP * DG_MAXP], V[DG_MAXP * DG_MAXP], sig[DG_MAXP], hq[DG_MAXP];
    double gq[DG_MAXP], delta[DG_MAXP];
    double s0 = INFINITY, s, mu = 1e-3, nu = 2.0, *cols = NULL, *Q = NULL, *Fn = NULL, *r = NULL;
    double *Jd = NULL;
    unsigned char keep[DG_MAXP];
    size_t k, j, i, row, act[DG_MAXP], na = 0;
    int it, rc = LF_OK, need_jac = 1;
    if (dg_force(c->m, h, theta, c->F, &s0) != 0)
        return lf_error_set(err, LF_EDATA, "the start of the refit cannot be replayed");
    *ssr = s0;
    if (p == 0 || max_iter <= 0)
        return LF_OK;
    cols = malloc(n * p * sizeof *cols);
    Q = malloc(n * p * sizeof *Q);
    Fn = malloc(h->n * sizeof *Fn);
    r = malloc(n * sizeof *r);
    Jd = malloc(n * sizeof *Jd);
    if (!cols || !Q || !Fn || !r || !Jd) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    dg_fit_theta_to_u(c, theta, u);
    for (k = 0; k < p; k++)
        u[k] = fmin(fmax(u[k], c->lo[k]), c->hi[k]);
    dg_fit_u_to_theta(c, u, th);
    if (dg_force(c->m, h, th, c->F, &s) != 0)
        goto done; /* the clamped start cannot be replayed: keep theta */
    for (it = 0; it < max_iter; it++) {
        if (need_jac) {
            /* Jacobian, gradient, the free set, and the SVD of the scaled
             * free columns (QR by Gram–Schmidt, then the small R) */
            if (fwd_jacobian(c, u, c->F, cols) != 0)
                break;
            row = 0;
            for (i = 0; i < h->n; i++)
                if (dg_counted(h, i))
                    r[row++] = h->f[i] - c->F[i];
            na = 0;
            for (k = 0; k < p; k++) {
                const double *ck = cols + k * n;
                double t = 0.0, q2 = 0.0;
                for (i = 0; i < n; i++) {
                    t += ck[i] * r[i];
                    q2 += ck[i] * ck[i];
                }
                nrm[k] = sqrt(q2);
                if ((u[k] <= c->lo[k] && t < 0) || (u[k] >= c->hi[k] && t > 0) ||
                    !(nrm[k] > 0) || !isfinite(nrm[k]))
                    continue;
                act[na++] = k;
            }
            if (na == 0)
                break;
            for (j = 0; j < na; j++)
                for (i = 0; i < n; i++)
                    Q[j * n + i] = cols[act[j] * n + i] / nrm[act[j]];
            dg_gs_orth(NULL, 0, Q, n, na, 1e-13, R, keep);
            dg_gs_project(Q, n, na, keep, r, gq);
            /* keep[] only marks columns Q holds; R's columns carry the rest */
            for (j = 0; j < na; j++)
                if (!keep[j])
                    gq[j] = 0.0;
            dg_svd_small(R, na, sig, V);
            for (j = 0; j < na; j++) {
                double t = 0.0;
                for (i = 0; i < na; i++)
                    t += R[i * na + j] * gq[i];
                hq[j] = sig[j] > 0 ? t / sig[j] : 0.0;
            }
            c->evals++;
            need_jac = 0;
        }
        /* the damped step in the scaled variables, clamped into the box */
        memcpy(un, u, p * sizeof *un);
        for (k = 0; k < na; k++) {
            double ds = 0.0;
            for (j = 0; j < na; j++)
                if (sig[j] > 0)
                    ds += V[k * na + j] * sig[j] / (sig[j] * sig[j] + mu) * hq[j];
            un[act[k]] = fmin(fmax(u[act[k]] + ds / nrm[act[k]], c->lo[act[k]]),
                              c->hi[act[k]]);
        }
        {
            double pred = 0.0, sn, step = 0.0, size = 0.0;
            for (k = 0; k < p; k++) {
                delta[k] = un[k] - u[k];
                step += delta[k] * delta[k];
                size += u[k] * u[k];
            }
            /* predicted reduction 2·rᵀJδ − ‖Jδ‖² of the clamped step */
            for (i = 0; i < n; i++) {
                double t = 0.0;
                for (k = 0; k < p; k++)
                    if (delta[k] != 0.0)
                        t += cols[k * n + i] * delta[k];
                Jd[i] = t;
                pred += t * (2.0 * r[i] - t);
            }
            if (!(step > 0))
                break;
            dg_fit_u_to_theta(c, un, th);
            if (dg_force(c->m, h, th, Fn, &sn) == 0 && sn < s) {
                double rho = pred > 0 ? (s - sn) / pred : 1.0, f = 2.0 * rho - 1.0;
                double rel = (s - sn) / s;
                memcpy(u, un, p * sizeof *u);
                memcpy(c->F, Fn, h->n * sizeof *Fn);
                s = sn;
                mu *= fmax(1.0 / 3.0, 1.0 - f * f * f);
                nu = 2.0;
                need_jac = 1;
                if (rel < 1e-9 || sqrt(step) < 1e-10 * (sqrt(size) + 1e-10))
                    break;
            } else {
                mu *= nu;
                nu *= 2.0;
                if (mu > 1e16 || sqrt(step) < 1e-12 * (sqrt(size) + 1e-12))
                    break;
            }
        }
    }
    if (s < s0) {
        dg_fit_u_to_theta(c, u, theta);
        *ssr = s;
    }
done:
    free(cols);
    free(Q);
    free(Fn);
    free(r);
    free(Jd);
    return rc;
}
