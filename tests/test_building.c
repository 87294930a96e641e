/* Building simulation checks, each against something independent:
 *  - the matrix exponential against closed forms and GSL's, the ZOH
 *    discretisation against a Simpson quadrature of exp(A s)·B;
 *  - the uncontrolled response against a modal superposition (GSL's
 *    generalised eigensolver, closed-form SDOF steps), to 1e-6;
 *  - a linear viscoelastic device against the same building with the
 *    device folded into K and C (second-order convergence of the coupling);
 *  - the energy balance recomputed from the recorded histories (passive,
 *    clipped, sliding, active, MR);
 *  - the Riccati solution against closed forms, its residual, stability;
 *  - the sliding law tracking a commanded force on a prescribed stroke;
 *  - the structure file, the thesis's matrices, the ground readers. */
#include "testutil.h"

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "building/priv.h"
#include "lugrefit/building.h"
#include "lugrefit/device.h"
#include "lugrefit/ground.h"
#include "lugrefit/units.h"
#include "lugrefit/params.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static char *fit_path(const char *file)
{
    static char buf[4096];
    snprintf(buf, sizeof buf, "%s/fits/%s", tu_srcdir(), file);
    return buf;
}

/* El Centro from ../shared when present, else the synthetic record */
static lf_ground *record(int *real)
{
    lf_error err;
    const char *p = tu_shared_dataset("ground-motions/elCentro.AT2");
    lf_ground *g = p ? lf_ground_read(p, &err) : lf_ground_synthetic(NULL, &err);
    assert_non_null(g);
    if (real)
        *real = p != NULL;
    return g;
}

static lf_device *read_device(const char *file)
{
    lf_error err;
    lf_device *d = lf_device_read(fit_path(file), NULL, &err);
    if (!d)
        fail_msg("%s", err.msg);
    return d;
}

/* ------------------------------------------------------------ linalg */

static void test_expm(void **state)
{
    lf_error err;
    double A[4], E[4];
    size_t i, j, n;
    (void)state;
    /* rotation: exp([[0, w], [-w, 0]]) = [[cos w, sin w], [-sin w, cos w]], large w */
    A[0] = 0, A[1] = 37.3, A[2] = -37.3, A[3] = 0;
    assert_int_equal(lfb_expm(2, A, E, &err), LF_OK);
    assert_true(fabs(E[0] - cos(37.3)) < 1e-12 && fabs(E[1] - sin(37.3)) < 1e-12);
    assert_true(fabs(E[2] + sin(37.3)) < 1e-12 && fabs(E[3] - cos(37.3)) < 1e-12);
    /* Jordan block: exp([[a, 1], [0, a]]) = e^a [[1, 1], [0, 1]] */
    A[0] = -3.7, A[1] = 1, A[2] = 0, A[3] = -3.7;
    assert_int_equal(lfb_expm(2, A, E, &err), LF_OK);
    assert_true(tu_close_rel(E[0], exp(-3.7), 1e-14) && tu_close_rel(E[1], exp(-3.7), 1e-14));
    assert_true(fabs(E[2]) < 1e-300 && tu_close_rel(E[3], exp(-3.7), 1e-14));
    /* random 6×6 against GSL's (a different algorithm) */
    for (n = 3; n <= 8; n += 5) {
        gsl_matrix *GA = gsl_matrix_alloc(n, n), *GE = gsl_matrix_alloc(n, n);
        double *X = malloc(n * n * sizeof *X), *Y = malloc(n * n * sizeof *Y), top = 0, worst = 0;
        unsigned s = 12345u;
        for (i = 0; i < n * n; i++) {
            s = s * 1103515245u + 12345u;
            X[i] = 4.0 * ((double)(s >> 8) / 16777216.0 - 0.5);
            gsl_matrix_set(GA, i / n, i % n, X[i]);
        }
        assert_int_equal(gsl_linalg_exponential_ss(GA, GE, GSL_PREC_DOUBLE), 0);
        assert_int_equal(lfb_expm(n, X, Y, &err), LF_OK);
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) {
                top = fmax(top, fabs(gsl_matrix_get(GE, i, j)));
                worst = fmax(worst, fabs(gsl_matrix_get(GE, i, j) - Y[i * n + j]));
            }
        assert_true(worst < 1e-12 * top);
        gsl_matrix_free(GA), gsl_matrix_free(GE), free(X), free(Y);
    }
}

/* Γ = ∫0^h exp(A s) ds B against composite Simpson with exp(A s) from
 * GSL, and Φ against GSL's exp(A h), on the thesis building */
static void test_c2d(void **state)
{
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err);
    double A[36] = {0}, B[6] = {0}, Phi[36], Gam[6], G[6] = {0}, h = 0.01;
    gsl_matrix *GA = gsl_matrix_alloc(6, 6), *GE = gsl_matrix_alloc(6, 6);
    size_t i, j, k, m = 2000;
    (void)state;
    for (i = 0; i < 3; i++) {
        A[i * 6 + 3 + i] = 1.0;
        for (j = 0; j < 3; j++) {
            A[(3 + i) * 6 + j] = -s->K[i * 3 + j] / s->M[i * 3 + i];
            A[(3 + i) * 6 + 3 + j] = -s->C[i * 3 + j] / s->M[i * 3 + i];
        }
        B[3 + i] = -1.0;
    }
    assert_int_equal(lfb_c2d(6, 1, A, B, h, Phi, Gam, &err), LF_OK);
    for (k = 0; k <= m; k++) {
        double t = h * (double)k / (double)m, w = (k == 0 || k == m) ? 1 : (k % 2 ? 4 : 2);
        for (i = 0; i < 36; i++)
            gsl_matrix_set(GA, i / 6, i % 6, A[i] * t);
        gsl_linalg_exponential_ss(GA, GE, GSL_PREC_DOUBLE);
        for (i = 0; i < 6; i++)
            for (j = 0; j < 6; j++)
                G[i] += w * h / (3.0 * (double)m) * gsl_matrix_get(GE, i, j) * B[j];
        if (k == m)
            for (i = 0; i < 36; i++)
                assert_true(fabs(gsl_matrix_get(GE, i / 6, i % 6) - Phi[i]) < 1e-11);
    }
    for (i = 0; i < 6; i++)
        assert_true(fabs(G[i] - Gam[i]) < 1e-9 * fabs(Gam[5]) + 1e-15);
    gsl_matrix_free(GA), gsl_matrix_free(GE);
    lf_structure_free(s);
}

/* ------------------------------------------------------------ structure */

static void test_structure(void **state)
{
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err), *f;
    lf_modes *md = NULL;
    const char *dir = tu_tmpdir();
    char *p;
    size_t i;
    (void)state;
    assert_non_null(s);
    assert_int_equal(s->n, 3);
    assert_true(s->M[0] == 162240 && s->M[4] == 305830 && s->M[8] == 222760);
    assert_true(s->K[0] == 3.1005e8 && s->K[8] == 3.8247e8 && s->C[4] == 4.5168e6);
    /* C = 0.02·K to the printed digits */
    for (i = 0; i < 9; i++)
        if (s->K[i] != 0)
            assert_true(fabs(s->C[i] / s->K[i] - 0.02) < 2e-4 * 0.02 * 10);
    assert_int_equal(lf_structure_modes(s, &md, &err), LF_OK);
    /* the first mode near 3.27 Hz; the modes are M-orthonormal */
    assert_true(fabs(md->omega[0] / (2 * M_PI) - 3.2652) < 1e-3);
    {
        double orth = 0;
        size_t a, b, q;
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++) {
                double v = 0;
                for (q = 0; q < 3; q++)
                    v += md->phi[q * 3 + a] * s->M[q * 3 + q] * md->phi[q * 3 + b];
                orth = fmax(orth, fabs(v - (a == b)));
            }
        assert_true(orth < 1e-12);
    }
    lf_modes_free(md);
    /* a shear-building file equals lf_structure_shear */
    p = tu_write_file(dir, "s.json",
                      "{\"format\": \"lugrefit-structure/1\", \"name\": \"two\",\n"
                      " \"storeys\": [{\"mass\": 1e5, \"stiffness\": {\"value\": 2e8, \"unit\": "
                      "\"N/m\"}, \"damping\": 1e6},\n"
                      "             {\"mass\": 8e4, \"stiffness\": 1.5e8, \"damping\": 7e5}]}\n",
                      0);
    f = lf_structure_read(p, &err);
    assert_non_null(f);
    assert_string_equal(f->name, "two");
    assert_true(f->K[0] == 3.5e8 && f->K[1] == -1.5e8 && f->K[3] == 1.5e8 && f->C[0] == 1.7e6);
    assert_true(f->M[0] == 1e5 && f->M[3] == 8e4 && f->M[1] == 0);
    lf_structure_free(f);
    free(p);
    /* Rayleigh damping: 3 % on modes 1 and 3 */
    p = tu_write_file(dir, "r.json",
                      "{\"format\": \"lugrefit-structure/1\",\n"
                      " \"M\": [162240, 305830, 222760],\n"
                      " \"K\": [[3.1005e8, -1.1420e8, 0], [-1.1420e8, 2.2584e8, -1.1164e8],"
                      " [0, -1.1164e8, 3.8247e8]],\n"
                      " \"damping\": {\"ratio\": 0.03, \"modes\": [1, 3]}}\n",
                      0);
    f = lf_structure_read(p, &err);
    assert_non_null(f);
    assert_int_equal(lf_structure_modes(f, &md, &err), LF_OK);
    assert_true(md->classical);
    assert_true(fabs(md->zeta[0] - 0.03) < 1e-12 && fabs(md->zeta[2] - 0.03) < 1e-12);
    assert_true(md->zeta[1] < 0.03);
    lf_modes_free(md);
    lf_structure_free(f);
    free(p);
    /* errors */
    p = tu_write_file(dir, "bad.json", "{\"format\": \"lugrefit-structure/1\",\n \"storeys\": [\n",
                      0);
    assert_null(lf_structure_read(p, &err));
    assert_int_equal(err.status, LF_EDATA);
    assert_non_null(strstr(err.msg, "bad.json:3:1:")); /* columns 1-based, also at the end */
    free(p);
    p = tu_write_file(dir, "unit.json",
                      "{\"format\": \"lugrefit-structure/1\", \"storeys\": [{\"mass\": {\"value\": "
                      "1, \"unit\": \"t\"}, \"stiffness\": 1e8}]}",
                      0);
    assert_null(lf_structure_read(p, &err));
    assert_non_null(strstr(err.msg, "storeys[0].mass"));
    free(p);
    p = tu_write_file(dir, "neg.json",
                      "{\"format\": \"lugrefit-structure/1\", \"M\": [1, 1], \"K\": [[1, 2], [2, "
                      "1]]}",
                      0);
    assert_null(lf_structure_read(p, &err));
    assert_non_null(strstr(err.msg, "not positive definite"));
    free(p);
    assert_null(lf_structure_read("/nonexistent/s.json", &err));
    assert_int_equal(err.status, LF_ENOINPUT);
    lf_structure_free(s);
}

/* ------------------------------------------------------------ ground */

static void test_ground(void **state)
{
    lf_error err;
    const char *dir = tu_tmpdir(), *ec = tu_shared_dataset("ground-motions/elCentro.AT2");
    lf_ground *g, *g2;
    char *p;
    double out[8];
    size_t k;
    (void)state;
    if (ec) {
        g = lf_ground_read(ec, &err);
        assert_non_null(g);
        assert_int_equal(g->n, 1559);
        assert_true(g->dt == 0.02);
        assert_true(fabs(g->pga - 0.31882 * LF_G_MS2) < 1e-12);
        assert_true(fabs(g->a[101] + 0.31882 * LF_G_MS2) < 1e-12);
        lf_ground_free(g);
    }
    /* the old PEER header, and values across lines */
    p = tu_write_file(dir, "old.at2",
                      "PEER STRONG MOTION DATABASE RECORD\nTEST\nACCELERATION TIME HISTORY IN "
                      "UNITS OF G\n   5    0.0100    NPTS, DT\n  0.1 -0.2\n 0.3\n 0.0 0.05\n",
                      0);
    g = lf_ground_read(p, &err);
    assert_non_null(g);
    assert_int_equal(g->n, 5);
    assert_true(fabs(g->t[4] - 0.04) < 1e-15 && fabs(g->a[2] - 0.3 * LF_G_MS2) < 1e-12);
    lf_ground_free(g);
    free(p);
    p = tu_write_file(dir, "short.at2", "a\nb\nUNITS OF G\nNPTS=  4, DT= .01 SEC\n0.1 0.2 0.3\n",
                      0);
    assert_null(lf_ground_read(p, &err));
    assert_int_equal(err.status, LF_EDATA);
    assert_non_null(strstr(err.msg, "NPTS = 4"));
    free(p);
    p = tu_write_file(dir, "badnum.at2", "a\nb\n(g)\nNPTS=  3, DT= .01 SEC\n0.1  0.2x 0.3\n", 0);
    assert_null(lf_ground_read(p, &err));
    assert_non_null(strstr(err.msg, "badnum.at2:5:6: cannot read '0.2x'"));
    free(p);
    /* CSV in g, with a comment; and cm/s2 */
    p = tu_write_file(dir, "g.csv", "# a record\ntime [s],accel [g]\n0,0\n0.01,0.5\n0.02,-0.25\n",
                      0);
    g = lf_ground_read(p, &err);
    assert_non_null(g);
    assert_true(g->n == 3 && fabs(g->a[1] - 0.5 * LF_G_MS2) < 1e-12 && g->dt > 0);
    free(p);
    p = tu_write_file(dir, "gal.csv", "t (s);ag (gal)\n1.0;0\n1.01;490.3325\n1.02;-245.16625\n", 0);
    g2 = lf_ground_read(p, &err);
    assert_non_null(g2);
    for (k = 0; k < 3; k++)
        assert_true(fabs(g2->a[k] - g->a[k]) < 1e-12 && fabs(g2->t[k] - g->t[k]) < 1e-12);
    lf_ground_free(g);
    lf_ground_free(g2);
    free(p);
    p = tu_write_file(dir, "nounit.csv", "time [s],accel\n0,0\n0.01,1\n", 0);
    assert_null(lf_ground_read(p, &err));
    assert_non_null(strstr(err.msg, "nounit.csv:1:"));
    free(p);
    p = tu_write_file(dir, "back.csv", "time [s],accel [m/s2]\n0,0\n0.02,1\n0.01,2\n", 0);
    assert_null(lf_ground_read(p, &err));
    assert_non_null(strstr(err.msg, "back.csv:4:1: time"));
    free(p);
    /* resampling holds the step mean of the piecewise-linear record: for
     * a(t) = t on [0, 1] (then 0) the mean over [k h, (k+1) h] is (k+1/2) h */
    p = tu_write_file(dir, "ramp.csv", "time [s],accel [m/s2]\n0,0\n0.3,0.3\n1,1\n", 0);
    g = lf_ground_read(p, &err);
    assert_int_equal(lf_ground_resample(g, 0.125, 8, out, &err), LF_OK);
    for (k = 0; k < 8; k++)
        assert_true(fabs(out[k] - ((double)k + 0.5) * 0.125) < 1e-14);
    assert_int_equal(lf_ground_resample(g, 0.75, 2, out, &err), LF_OK);
    assert_true(fabs(out[1] - (0.5 * (0.75 + 1.0) * 0.25) / 0.75) < 1e-14); /* past the end: 0 */
    lf_ground_free(g);
    free(p);
    /* the synthetic record: deterministic, scaled, seed-dependent */
    g = lf_ground_synthetic(NULL, &err);
    g2 = lf_ground_synthetic(NULL, &err);
    assert_true(g->n == 3001 && fabs(g->pga - 0.32 * LF_G_MS2) < 1e-12);
    assert_memory_equal(g->a, g2->a, g->n * sizeof *g->a);
    lf_ground_free(g2);
    {
        lf_ground_synthetic_options o;
        lf_ground_synthetic_default_options(&o);
        o.seed = 7;
        g2 = lf_ground_synthetic(&o, &err);
        assert_true(fabs(g2->a[500] - g->a[500]) > 1e-6);
        lf_ground_free(g2);
    }
    lf_ground_free(g);
}

/* ------------------------------------------------ modal superposition */

static void test_uncontrolled_vs_modal(void **state)
{
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err);
    lf_building *b;
    lf_building_options o;
    lf_building_result *r = NULL;
    lf_ground *g = record(NULL);
    gsl_matrix *K = gsl_matrix_alloc(3, 3), *M = gsl_matrix_alloc(3, 3),
               *V = gsl_matrix_alloc(3, 3);
    gsl_vector *w2 = gsl_vector_alloc(3);
    gsl_eigen_gensymmv_workspace *ws = gsl_eigen_gensymmv_alloc(3);
    double *ag, h = 0.005, worst = 0, top = 0, beta = 0.02;
    size_t i, j, k, nsteps;
    (void)state;
    /* classical damping: C = 0.02·K exactly (the printed C is that to 5 digits) */
    for (i = 0; i < 9; i++)
        s->C[i] = beta * s->K[i];
    b = lf_building_alloc(s, &err);
    lf_building_default_options(&o);
    o.control = LF_CONTROL_NONE;
    o.dt = h;
    o.duration = 40;
    o.record = 1;
    assert_int_equal(lf_building_run(b, g, &o, &r, &err), LF_OK);
    nsteps = r->nsteps;
    ag = malloc(nsteps * sizeof *ag);
    assert_int_equal(lf_ground_resample(g, h, nsteps, ag, &err), LF_OK);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            gsl_matrix_set(K, i, j, s->K[i * 3 + j]);
            gsl_matrix_set(M, i, j, s->M[i * 3 + j]);
        }
    gsl_eigen_gensymmv(K, M, w2, V, ws);
    {
        double q[3][2] = {{0}}, x[3];
        for (k = 0; k <= nsteps; k++) {
            size_t m;
            for (i = 0; i < 3; i++) {
                x[i] = 0;
                for (m = 0; m < 3; m++)
                    x[i] += gsl_matrix_get(V, i, m) * q[m][0];
                top = fmax(top, fabs(x[i]));
                worst = fmax(worst, fabs(x[i] - r->disp[k * 3 + i]));
            }
            if (k == nsteps)
                break;
            /* each mode over the step, the load held (closed form):
             * q'' + 2ζω q' + ω² q = −Γ ā, ζ = β ω / 2 */
            for (m = 0; m < 3; m++) {
                double om2 = gsl_vector_get(w2, m), om = sqrt(om2), zeta = 0.5 * beta * om;
                double wd = om * sqrt(1 - zeta * zeta), gam = 0, mm = 0, p, qp, u0, v0, e, c, sn;
                /* GSL's eigenvectors have unit length: the modal mass φᵀMφ */
                for (i = 0; i < 3; i++) {
                    gam += gsl_matrix_get(V, i, m) * s->M[i * 3 + i];
                    mm += gsl_matrix_get(V, i, m) * gsl_matrix_get(V, i, m) * s->M[i * 3 + i];
                }
                gam /= mm;
                p = -gam * ag[k];
                qp = p / om2;
                u0 = q[m][0] - qp;
                v0 = q[m][1];
                e = exp(-zeta * om * h), c = cos(wd * h), sn = sin(wd * h);
                q[m][0] = qp + e * (u0 * c + (v0 + zeta * om * u0) / wd * sn);
                q[m][1] = e * (v0 * c - (om * u0 + zeta * v0) * om / wd * sn);
            }
        }
    }
    print_message("uncontrolled vs modal superposition: max |dx| / max |x| = %.2e\n", worst / top);
    assert_true(worst < 1e-6 * top);
    free(ag);
    gsl_eigen_gensymmv_free(ws);
    gsl_matrix_free(K), gsl_matrix_free(M), gsl_matrix_free(V);
    gsl_vector_free(w2);
    lf_building_result_free(r);
    lf_building_free(b);
    lf_structure_free(s);
    lf_ground_free(g);
}

/* ---------------------------------- a linear device against the exact */

static double max_rel(const double *a, const double *b, size_t n)
{
    double top = 0, worst = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        top = fmax(top, fabs(b[i]));
        worst = fmax(worst, fabs(a[i] - b[i]));
    }
    return worst / top;
}

static void test_linear_device(void **state)
{
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err), *s2 = lf_structure_thesis(&err);
    lf_ground *g = record(NULL);
    double c = 2e6, kd = 5e7, e[2];
    int q;
    (void)state;
    /* the device at storey 2 folded into the matrices: the exact reference */
    s2->K[0 * 3 + 0] += kd, s2->K[1 * 3 + 1] += kd, s2->K[0 * 3 + 1] -= kd, s2->K[1 * 3 + 0] -= kd;
    s2->C[0 * 3 + 0] += c, s2->C[1 * 3 + 1] += c, s2->C[0 * 3 + 1] -= c, s2->C[1 * 3 + 0] -= c;
    for (q = 0; q < 2; q++) {
        double h = q ? 0.00125 : 0.0025;
        lf_building *b = lf_building_alloc(s, &err), *ref = lf_building_alloc(s2, &err);
        lf_building_options o;
        lf_building_result *r = NULL, *x = NULL;
        lf_building_default_options(&o);
        o.dt = h;
        o.record = 1;
        o.tol = 1e-12;
        o.max_iter = 50;
        assert_int_equal(lf_building_add_device(b, 2, lf_bdevice_linear(c, kd, &err), &err), LF_OK);
        assert_int_equal(lf_building_run(b, g, &o, &r, &err), LF_OK);
        o.control = LF_CONTROL_NONE;
        o.dt = h / 16; /* the reference: exact for its held record, converged in h */
        assert_int_equal(lf_building_run(ref, g, &o, &x, &err), LF_OK);
        {
            /* compare at the coarse step points */
            size_t k, i, n = r->nsteps + 1;
            double *xs = malloc(n * 3 * sizeof *xs);
            for (k = 0; k < n; k++)
                for (i = 0; i < 3; i++)
                    xs[k * 3 + i] = x->disp[k * 16 * 3 + i];
            e[q] = max_rel(r->disp, xs, n * 3);
            free(xs);
        }
        lf_building_result_free(r), lf_building_result_free(x);
        lf_building_free(b), lf_building_free(ref);
    }
    print_message("linear device vs folded into K, C: error %.2e at 2.5 ms, %.2e at 1.25 ms "
                  "(ratio %.2f)\n",
                  e[0], e[1], e[0] / e[1]);
    assert_true(e[1] < 2e-4);
    assert_true(e[0] / e[1] > 3.0); /* second order */
    lf_structure_free(s), lf_structure_free(s2);
    lf_ground_free(g);
}

/* ------------------------------------------------------ energy balance */

/* the balance recomputed from the recorded histories: input −Σ ā 1ᵀM Δx
 * (the record held over each step), kinetic and strain energy, the
 * trapezoid of ẋᵀCẋ, each device's trapezoid ½(F_k + F_k+1)·Δy */
static double balance_from_histories(const lf_structure *s, const lf_ground *g,
                                     const lf_building_result *r)
{
    size_t n = r->n, nd = r->nd, k, i, j, d;
    double *ag = malloc(r->nsteps * sizeof *ag), ein = 0, edamp = 0, edev = 0, pprev = 0;
    double worst = 0, top = 0;
    lf_error err;
    lf_ground_resample(g, r->dt, r->nsteps, ag, &err);
    for (k = 0; k <= r->nsteps; k++) {
        const double *x = r->disp + k * n, *v = r->vel + k * n;
        double kin = 0, str = 0, pd = 0;
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) {
                kin += 0.5 * v[i] * s->M[i * n + j] * v[j];
                str += 0.5 * x[i] * s->K[i * n + j] * x[j];
                pd += v[i] * s->C[i * n + j] * v[j];
            }
        if (k > 0) {
            const double *x0 = r->disp + (k - 1) * n;
            double mdx = 0;
            for (i = 0; i < n; i++)
                mdx += s->M[i * n + i] * (x[i] - x0[i]);
            ein -= ag[k - 1] * mdx;
            edamp += 0.5 * r->dt * (pprev + pd);
            for (d = 0; d < nd; d++)
                edev += 0.5 * (r->force[(k - 1) * nd + d] + r->force[k * nd + d]) *
                        (r->stroke[k * nd + d] - r->stroke[(k - 1) * nd + d]);
        }
        pprev = pd;
        top = fmax(top, fabs(ein));
        worst = fmax(worst, fabs(ein - kin - str - edamp - edev));
    }
    free(ag);
    return worst / top;
}

static void energy_case(const char *file, const size_t *storeys, lf_control c, double duration,
                        const char *what)
{
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err);
    lf_ground *g = record(NULL);
    lf_device *dev = read_device(file);
    lf_building *b = lf_building_alloc(s, &err);
    lf_building_options o;
    lf_building_result *r = NULL;
    double bal;
    size_t k;
    for (k = 0; storeys[k]; k++)
        assert_int_equal(
            lf_building_add_device(b, storeys[k], lf_bdevice_from_device(dev, NULL, &err), &err),
            LF_OK);
    lf_building_default_options(&o);
    o.control = c;
    o.duration = duration;
    o.record = 1;
    if (lf_building_run(b, g, &o, &r, &err) != LF_OK)
        fail_msg("%s", err.msg);
    bal = balance_from_histories(s, g, r);
    print_message("energy balance, %s: %.2e from the histories, %.2e in the run; device work "
                  "%.3g kJ of %.3g kJ input\n",
                  what, bal, r->balance, r->e_devices * 1e-3, r->e_input * 1e-3);
    assert_true(bal < 0.01);
    assert_true(r->balance < 0.01);
    assert_true(r->e_devices > 0.01 * r->e_input); /* the devices took part */
    lf_building_result_free(r);
    lf_building_free(b);
    lf_device_free(dev);
    lf_structure_free(s);
    lf_ground_free(g);
}

static void test_energy_balance(void **state)
{
    static const size_t one[] = {1, 0}, two[] = {1, 3, 0};
    (void)state;
    energy_case("thesis-table2-mfd200.json", one, LF_CONTROL_PASSIVE, 40, "passive MFD");
    energy_case("thesis-table2-mfd200.json", two, LF_CONTROL_CLIPPED, 40, "clipped, 2 MFDs");
    energy_case("thesis-table2-mfd200.json", one, LF_CONTROL_SLIDING, 40, "sliding MFD");
    energy_case("thesis-table2-mfd200.json", two, LF_CONTROL_ACTIVE, 40, "active");
    energy_case("mr-bouc-wen-200kN.json", one, LF_CONTROL_CLIPPED, 12, "clipped MR damper");
}

/* ------------------------------------------------------------ Riccati */

static void test_riccati(void **state)
{
    lf_error err;
    double A[4] = {0, 1, 0, 0}, B[2] = {0, 1}, Q[4] = {1, 0, 0, 1}, R[1] = {1}, P[4], res;
    (void)state;
    /* the double integrator: P = [[√3, 1], [1, √3]] */
    assert_int_equal(lf_care_solve(2, 1, A, B, Q, R, P, &res, &err), LF_OK);
    assert_true(fabs(P[0] - sqrt(3.0)) < 1e-13 && fabs(P[1] - 1) < 1e-13 &&
                fabs(P[3] - sqrt(3.0)) < 1e-13);
    /* scalar: 2 a p − p² b²/r + q = 0 → p = r (a + √(a² + q b²/r)) / b² */
    {
        double a = 0.7, b = 2.5, q = 3.0, r = 0.4, p;
        assert_int_equal(lf_care_solve(1, 1, &a, &b, &q, &r, &p, &res, &err), LF_OK);
        assert_true(tu_close_rel(p, r * (a + sqrt(a * a + q * b * b / r)) / (b * b), 1e-13));
    }
    /* the thesis building with the study's weights and far stronger ones:
     * the residual, and the closed loop A − B G stable */
    {
        lf_structure *s = lf_structure_thesis(&err);
        lf_ground *g = record(NULL);
        double refs[3] = {0.005, 0.002, 0.0002};
        int q;
        for (q = 0; q < 3; q++) {
            lf_building *bb = lf_building_alloc(s, &err);
            lf_building_options o;
            lf_building_result *r = NULL;
            lf_building_add_device(bb, 1, lf_bdevice_linear(0, 0, &err), &err);
            lf_building_add_device(bb, 2, lf_bdevice_linear(0, 0, &err), &err);
            lf_building_default_options(&o);
            o.control = LF_CONTROL_ACTIVE;
            o.lqr.drift_ref = refs[q];
            o.lqr.vel_ref = q == 2 ? 0.01 : 0.0;
            o.duration = 5;
            assert_int_equal(lf_building_run(bb, g, &o, &r, &err), LF_OK);
            print_message("Riccati, drift weight 1/(%g m)^2: relative residual %.1e\n", refs[q],
                          r->riccati_residual);
            assert_true(r->riccati_residual < 1e-9);
            lf_building_result_free(r);
            lf_building_free(bb);
        }
        lf_structure_free(s);
        lf_ground_free(g);
    }
    /* a Hamiltonian with no stabilising solution: A = 1, B = 0 (not stabilisable) */
    {
        double a = 1.0, b = 0.0, q = 1.0, r = 1.0, p;
        assert_int_not_equal(lf_care_solve(1, 1, &a, &b, &q, &r, &p, &res, &err), LF_OK);
    }
}

/* The LQR gain against an independent solution for the documented
 * weights: Q = Dᵀ D / d_ref² on the floor displacements (and / v_ref² on
 * the velocities), D the inter-storey drifts as the thesis defines them
 * (§6: storey 1 between the ground and floor 1, storey s between floors
 * s−1 and s: D x = [x1, x2 − x1, x3 − x2]), R = I / F_ref².  The
 * reference P comes from Newton–Kleinman iterations (each Lyapunov
 * equation solved through its Kronecker form by GSL's LU), A and B built
 * here from M, K, C and the devices' floors; the tool's required force is
 * read from the recorded histories (freq = −G z at every sample). */
static void lqr_reference_gain(const lf_structure *s, const size_t *lower, const size_t *upper,
                               size_t m, double dref, double vref, double fref, double *G)
{
    size_t n = s->n, N = 2 * n, NN = N * N, i, j, q, d, it;
    double *A = calloc(NN, sizeof *A), *B = calloc(N * m, sizeof *B), *Q = calloc(NN, sizeof *Q);
    double *D = calloc(n * n, sizeof *D), *P = calloc(NN, sizeof *P), *Ak = malloc(NN * sizeof *Ak);
    double r = 1.0 / (fref * fref);
    gsl_matrix *Mi = gsl_matrix_alloc(n, n), *Lk = gsl_matrix_alloc(NN, NN);
    gsl_vector *rhs = gsl_vector_alloc(NN), *sol = gsl_vector_alloc(NN);
    gsl_permutation *perm = gsl_permutation_alloc(n > NN ? n : NN);
    gsl_matrix *Mg = gsl_matrix_alloc(n, n);
    gsl_permutation *pn = gsl_permutation_alloc(n);
    int sg;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            gsl_matrix_set(Mg, i, j, s->M[i * n + j]);
    gsl_linalg_LU_decomp(Mg, pn, &sg);
    gsl_linalg_LU_invert(Mg, pn, Mi);
    for (i = 0; i < n; i++) {
        A[i * N + n + i] = 1.0;
        for (j = 0; j < n; j++)
            for (q = 0; q < n; q++) {
                A[(n + i) * N + j] -= gsl_matrix_get(Mi, i, q) * s->K[q * n + j];
                A[(n + i) * N + n + j] -= gsl_matrix_get(Mi, i, q) * s->C[q * n + j];
            }
        /* a device's force F pushes its upper floor back, its lower forward */
        for (d = 0; d < m; d++)
            B[(n + i) * m + d] = -gsl_matrix_get(Mi, i, upper[d] - 1) +
                                 (lower[d] ? gsl_matrix_get(Mi, i, lower[d] - 1) : 0.0);
    }
    /* the drift operator: row s is storey s+1 */
    for (q = 0; q < n; q++) {
        D[q * n + q] = 1.0;
        if (q > 0)
            D[q * n + q - 1] = -1.0;
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double v = 0;
            for (q = 0; q < n; q++)
                v += D[q * n + i] * D[q * n + j];
            Q[i * N + j] = v / (dref * dref);
            Q[(n + i) * N + n + j] = vref > 0 ? v / (vref * vref) : 0.0;
        }
    /* Newton–Kleinman from G0 = 0 (the damped structure is stable):
     * (A − B G)ᵀ P + P (A − B G) = −(Q + Gᵀ R G), G = R⁻¹ Bᵀ P */
    memset(G, 0, m * N * sizeof *G);
    for (it = 0; it < 40; it++) {
        double change = 0, top = 0;
        for (i = 0; i < N; i++)
            for (j = 0; j < N; j++) {
                double v = A[i * N + j];
                for (d = 0; d < m; d++)
                    v -= B[i * m + d] * G[d * N + j];
                Ak[i * N + j] = v;
            }
        /* vec(P) row-major: (Akᵀ ⊗ I + I ⊗ Akᵀ) acting on P[a][b] */
        gsl_matrix_set_zero(Lk);
        for (i = 0; i < N; i++)
            for (j = 0; j < N; j++) {
                double v = Q[i * N + j];
                for (q = 0; q < N; q++) {
                    /* (Akᵀ P)[i][j] = Σ_q Ak[q][i] P[q][j]; (P Ak)[i][j] = Σ_q P[i][q] Ak[q][j] */
                    *gsl_matrix_ptr(Lk, i * N + j, q * N + j) += Ak[q * N + i];
                    *gsl_matrix_ptr(Lk, i * N + j, i * N + q) += Ak[q * N + j];
                }
                for (d = 0; d < m; d++)
                    v += G[d * N + i] * G[d * N + j] * r;
                gsl_vector_set(rhs, i * N + j, -v);
            }
        gsl_linalg_LU_decomp(Lk, perm, &sg);
        gsl_linalg_LU_solve(Lk, perm, rhs, sol);
        for (i = 0; i < NN; i++)
            P[i] = gsl_vector_get(sol, i);
        for (d = 0; d < m; d++)
            for (j = 0; j < N; j++) {
                double v = 0;
                for (i = 0; i < N; i++)
                    v += B[i * m + d] * 0.5 * (P[i * N + j] + P[j * N + i]);
                v /= r;
                change = fmax(change, fabs(v - G[d * N + j]));
                top = fmax(top, fabs(v));
                G[d * N + j] = v;
            }
        if (change <= 1e-15 * top)
            break;
    }
    free(A), free(B), free(Q), free(D), free(P), free(Ak);
    gsl_matrix_free(Mi), gsl_matrix_free(Lk), gsl_matrix_free(Mg);
    gsl_vector_free(rhs), gsl_vector_free(sol);
    gsl_permutation_free(perm), gsl_permutation_free(pn);
}

static void test_lqr_gain_independent(void **state)
{
    static const struct {
        size_t storeys[3];
        int anchor_ground;
        double vref;
    } cases[] = {{{1, 0, 0}, 0, 0.0}, {{1, 3, 0}, 0, 0.0}, {{1, 2, 0}, 0, 0.05},
                 {{2, 3, 0}, 1, 0.0}};
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err);
    lf_ground *g = record(NULL);
    size_t c;
    (void)state;
    for (c = 0; c < sizeof cases / sizeof *cases; c++) {
        lf_building *b = lf_building_alloc(s, &err);
        lf_building_options o;
        lf_building_result *r = NULL;
        size_t lo[3], up[3], m = 0, k, d, i;
        double G[2 * 6], worst = 0, top = 0;
        for (m = 0; cases[c].storeys[m]; m++) {
            up[m] = cases[c].storeys[m];
            lo[m] = cases[c].anchor_ground ? 0 : up[m] - 1;
            assert_int_equal(lf_building_add_device_between(b, lo[m], up[m],
                                                            lf_bdevice_linear(0, 0, &err), &err),
                             LF_OK);
        }
        lf_building_default_options(&o);
        o.control = LF_CONTROL_ACTIVE;
        o.lqr.vel_ref = cases[c].vref;
        o.dt = 0.005;
        o.control_dt = 0.005; /* a sample every step: freq_k = −G z_k */
        o.duration = 8;
        o.record = 1;
        assert_int_equal(lf_building_run(b, g, &o, &r, &err), LF_OK);
        lqr_reference_gain(s, lo, up, m, o.lqr.drift_ref, o.lqr.vel_ref, o.lqr.force_ref, G);
        for (k = 0; k < r->nsteps; k++)
            for (d = 0; d < m; d++) {
                double u = 0;
                for (i = 0; i < 3; i++)
                    u -= G[d * 6 + i] * r->disp[k * 3 + i] + G[d * 6 + 3 + i] * r->vel[k * 3 + i];
                top = fmax(top, fabs(u));
                worst = fmax(worst, fabs(u - r->freq[k * m + d]));
            }
        print_message("LQR required force vs Newton-Kleinman for the documented Q, devices at "
                      "%zu%s%s: max |dF| %.2e of the peak %.0f N\n",
                      cases[c].storeys[0], m > 1 ? (cases[c].storeys[1] == 2 ? ",2" : ",3") : "",
                      cases[c].anchor_ground ? " (ground-anchored)" : "", worst / top, top);
        assert_true(top > 1e3);
        assert_true(worst < 1e-8 * top);
        lf_building_result_free(r);
        lf_building_free(b);
    }
    lf_structure_free(s);
    lf_ground_free(g);
}

/* ------------------------------------------------------------ control */

static void test_clipped_rule(void **state)
{
    (void)state;
    assert_true(lf_clipped_voltage(12, 0.1, 50, 100) == 12); /* more wanted, dissipative */
    assert_true(lf_clipped_voltage(12, -0.1, -50, -100) == 12);
    assert_true(lf_clipped_voltage(12, 0.1, 150, 100) == 0); /* less wanted */
    assert_true(lf_clipped_voltage(12, -0.1, 50, 100) == 0); /* would push */
    assert_true(lf_clipped_voltage(12, 0.0, 0, 100) == 0);
}

/* Both clipped rules as the run applies them: at every control sample of
 * a clipped run (two MFDs, storeys 1 and 3, El Centro or the synthetic
 * record) the recorded voltage is the rule's verdict on the recorded
 * stroke velocity, device force and required force — the thesis's on the
 * stroke velocity's sign, Dyke et al.'s on the force's. */
static void test_clipped_rules_in_run(void **state)
{
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err);
    lf_ground *g = record(NULL);
    lf_device *mfd = read_device("thesis-table2-mfd200.json");
    lf_building *b = lf_building_alloc(s, &err);
    lf_building_result *r[2] = {NULL, NULL};
    size_t q, k, d, every = 0, differ = 0, samples = 0;
    (void)state;
    assert_int_equal(lf_building_add_device(b, 1, lf_bdevice_from_device(mfd, NULL, &err), &err),
                     LF_OK);
    assert_int_equal(lf_building_add_device(b, 3, lf_bdevice_from_device(mfd, NULL, &err), &err),
                     LF_OK);
    for (q = 0; q < 2; q++) {
        lf_building_options o;
        size_t miss = 0, on = 0;
        lf_building_default_options(&o);
        o.control = LF_CONTROL_CLIPPED;
        o.clipped_rule = q ? LF_CLIPPED_DYKE : LF_CLIPPED_THESIS;
        o.duration = 20;
        o.record = 1;
        assert_int_equal(lf_building_run(b, g, &o, &r[q], &err), LF_OK);
        every = (size_t)floor(r[q]->control_dt / r[q]->dt + 0.5);
        assert_true(every >= 2 && fabs(r[q]->control_dt - every * r[q]->dt) < 1e-12);
        assert_int_equal(r[q]->clipped_rule, o.clipped_rule);
        for (k = 0; k < r[q]->nsteps; k += every)
            for (d = 0; d < 2; d++) {
                size_t up = d ? 3 : 1;
                double yd = r[q]->vel[k * 3 + up - 1] - (up > 1 ? r[q]->vel[k * 3 + up - 2] : 0);
                double f = r[q]->force[k * 2 + d], fq = r[q]->freq[k * 2 + d];
                double want = q ? ((fq - f) * f > 0 ? 12.0 : 0.0)
                                : (fabs(fq) > fabs(f) && yd * fq > 0 ? 12.0 : 0.0);
                miss += r[q]->volt[k * 2 + d] != want;
                on += want > 0;
            }
        print_message("clipped rule %s: %zu mismatches in %zu samples, on in %zu\n",
                      lf_clipped_rule_name(o.clipped_rule), miss, 2 * (r[q]->nsteps / every + 1),
                      on);
        assert_int_equal(miss, 0);
        assert_true(on > 100);
    }
    for (k = 0; k < r[0]->nsteps; k += every)
        for (d = 0; d < 2; d++, samples++)
            differ += r[0]->volt[k * 2 + d] != r[1]->volt[k * 2 + d];
    print_message("the two rules command different voltages in %.1f %% of the samples\n",
                  100.0 * (double)differ / (double)samples);
    assert_true(differ > 0);
    /* the truth table of Dyke's rule */
    assert_true(lf_clipped_voltage_dyke(12, 50, 100) == 12);
    assert_true(lf_clipped_voltage_dyke(12, -50, -100) == 12);
    assert_true(lf_clipped_voltage_dyke(12, 150, 100) == 0);
    assert_true(lf_clipped_voltage_dyke(12, -50, 100) == 0); /* the force's sign, not ẏ's */
    assert_true(lf_clipped_voltage_dyke(12, 0, 100) == 0);
    lf_building_result_free(r[0]), lf_building_result_free(r[1]);
    lf_building_free(b);
    lf_device_free(mfd);
    lf_structure_free(s);
    lf_ground_free(g);
}

/* The sliding law on a prescribed stroke, ±20 mm at 0.5 Hz, commanding
 * k y + (c + σ2) ẏ plus a friction part of 30–70 % of Fc (1.7 Hz
 * modulation).  The stated bound (building.h): after 5/ε in a sliding
 * segment, |F − F_req| ≤ h_c·sup|Ḟ_friction,req| + h_c·sup|g′(ẏ)·ÿ| (the
 * voltage held between control samples) + D/ε, and for devices whose
 * bristles settle within the control step (σ0 = 5e9 and 5e10 N/m) the
 * model part D/ε is at most 0.5 % of Fc — with and without a 20 ms
 * voltage lag, at 1 and 5 ms control steps.  With Table 2's σ0 = 5e7 N/m
 * the bristles need g/(σ0|ẏ|) ≈ 60 ms to settle and the law (which
 * assumes them settled) misses by more than 10 % of Fc: said in the
 * README. */
static double sliding_error(double sigma0, double tau_v, double hc, double *bound)
{
    lf_error err;
    lf_device *base = read_device("thesis-table2-mfd200.json"), *dev;
    lf_paramset *fr =
        lf_paramset_convert(lf_device_friction(base), lf_device_friction(base)->model, NULL, &err);
    lf_mfd_params mp = *lf_device_mfd(base);
    lf_bdevice *bd;
    lf_sliding_options so;
    double h = 1e-3, A = 0.02, w = 2 * M_PI * 0.5, V = 0, F = 0, worst = 0, tin = -1;
    double rate_req = 0, rate_strib = 0;
    int k, every = (int)(hc / h + 0.5), N = 8000;
    lf_paramset_set(fr, "sigma0", sigma0, &err);
    mp.tau_v = tau_v;
    dev = lf_device_mfd_new(fr, &mp, &err);
    bd = lf_bdevice_from_device(dev, NULL, &err);
    assert_non_null(bd);
    lf_sliding_default_options(&so);
#define FREQ(t, y, yd)                                                                             \
    (bd->k * (y) + (bd->c + bd->sigma2) * (yd) +                                                   \
     ((yd) > 0 ? 1 : -1) * bd->Fc * 0.5 * (1 + 0.4 * sin(2 * M_PI * 1.7 * (t))))
    for (k = 0; k < N; k++) {
        double t = k * h, y = A * sin(w * t), yd = A * w * cos(w * t),
               ydd = -A * w * w * sin(w * t), sg = yd > 0 ? 1 : -1;
        double fq = FREQ(t, y, yd);
        double frate = sg * bd->Fc * 0.5 * 0.4 * 2 * M_PI * 1.7 * cos(2 * M_PI * 1.7 * t);
        double fqd = bd->k * yd + (bd->c + bd->sigma2) * ydd + frate;
        double y1 = A * sin(w * (t + h)), yd1 = A * w * cos(w * (t + h)), fe, fm;
        double u = yd / bd->vs, gp = -2.0 * u / bd->vs * (bd->Fs - bd->Fc) * exp(-u * u);
        if (k % every == 0)
            V = lf_sliding_voltage(bd, &so, y, yd, ydd, F, bd->type->voltage(bd->self), fq, fqd,
                                   hc);
        assert_int_equal(bd->type->trial(bd->self, y1 - y, h, V, &fe, &fm, &err), LF_OK);
        bd->type->commit(bd->self);
        F = fe;
        if (fabs(yd) > bd->vs) {
            rate_req = fmax(rate_req, fabs(frate));
            rate_strib = fmax(rate_strib, fabs(gp * ydd));
        }
        if (fabs(yd1) > bd->vs) {
            if (tin < 0)
                tin = t + h;
            if (t + h - tin > 5.0 / so.eps && t > 2.0)
                worst = fmax(worst, fabs(F - FREQ(t + h, y1, yd1)));
        } else {
            tin = -1;
        }
    }
#undef FREQ
    *bound = (hc * (rate_req + rate_strib) + 0.005 * bd->Fc) / bd->Fc;
    worst /= bd->Fc;
    lf_bdevice_free(bd);
    lf_device_free(dev);
    lf_device_free(base);
    lf_paramset_free(fr);
    return worst;
}

static void test_sliding_tracking(void **state)
{
    double s0[2] = {5e9, 5e10}, tau[2] = {0, 0.02}, hc[2] = {0.001, 0.005}, e, bound;
    int a, b, c;
    (void)state;
    for (a = 0; a < 2; a++)
        for (b = 0; b < 2; b++)
            for (c = 0; c < 2; c++) {
                e = sliding_error(s0[a], tau[b], hc[c], &bound);
                print_message("sliding law, sigma0 %g, tau_v %g s, control step %g s: "
                              "|F - F_req| <= %.2f %% of Fc (bound %.2f %%)\n",
                              s0[a], tau[b], hc[c], 100 * e, 100 * bound);
                assert_true(e <= bound);
            }
    e = sliding_error(5e7, 0, 0.005, &bound);
    print_message("sliding law with Table 2's sigma0 = 5e7 N/m: %.1f %% of Fc (bristles "
                  "unsettled; the bound for settled ones is %.2f %%)\n",
                  100 * e, 100 * bound);
    assert_true(e > 0.10);
}

/* More devices than floors² / 2 (the work arrays once had no room for
 * two per-device vectors: one storey with one device, or six devices in
 * three storeys, wrote past the end; the sanitizer build catches any
 * overrun).  Each run must close its energy balance, the two devices of
 * a storey must carry the same force, and one MFD must reduce the one
 * storey's drift. */
static void test_few_floors_many_devices(void **state)
{
    static const double m1 = 2e5, k1 = 3e8, c1 = 1e6;
    lf_error err;
    lf_structure *one = lf_structure_shear(1, &m1, &k1, &c1, &err), *s = lf_structure_thesis(&err);
    lf_ground *g = record(NULL);
    lf_device *mfd = read_device("thesis-table2-mfd200.json");
    lf_control ctl[4] = {LF_CONTROL_PASSIVE, LF_CONTROL_CLIPPED, LF_CONTROL_SLIDING,
                         LF_CONTROL_ACTIVE};
    size_t c, d;
    (void)state;
    assert_non_null(one);
    for (c = 0; c < 4; c++) {
        lf_building *b1 = lf_building_alloc(one, &err), *b6 = lf_building_alloc(s, &err);
        lf_building_options o;
        lf_building_result *r1 = NULL, *r6 = NULL, *u1 = NULL;
        lf_building_default_options(&o);
        o.control = ctl[c];
        o.duration = 10;
        o.record = 1;
        assert_int_equal(
            lf_building_add_device(b1, 1, lf_bdevice_from_device(mfd, NULL, &err), &err), LF_OK);
        for (d = 0; d < 6; d++)
            assert_int_equal(lf_building_add_device(b6, 1 + d / 2,
                                                    lf_bdevice_from_device(mfd, NULL, &err), &err),
                             LF_OK);
        assert_int_equal(lf_building_run(b1, g, &o, &r1, &err), LF_OK);
        assert_int_equal(lf_building_run(b6, g, &o, &r6, &err), LF_OK);
        assert_int_equal(r1->nd, 1);
        assert_int_equal(r6->nd, 6);
        /* two identical devices in a storey carry the same force */
        for (d = 0; d < 6; d += 2)
            assert_true(fabs(r6->peak_force[d] - r6->peak_force[d + 1]) <=
                        1e-9 * r6->peak_force[d]);
        assert_true(r1->balance < 0.01 && r6->balance < 0.01);
        o.control = LF_CONTROL_NONE;
        assert_int_equal(lf_building_run(b1, g, &o, &u1, &err), LF_OK);
        print_message("one storey, one MFD (%s): drift %.3f mm against %.3f mm bare; six MFDs "
                      "in three storeys: storey-1 drift %.3f mm, balance %.1e\n",
                      lf_control_name(ctl[c]), r1->peak_drift[0] * 1e3, u1->peak_drift[0] * 1e3,
                      r6->peak_drift[0] * 1e3, r6->balance);
        assert_true(r1->peak_drift[0] < u1->peak_drift[0]);
        lf_building_result_free(r1), lf_building_result_free(r6), lf_building_result_free(u1);
        lf_building_free(b1), lf_building_free(b6);
    }
    lf_device_free(mfd);
    lf_structure_free(one);
    lf_structure_free(s);
    lf_ground_free(g);
}

/* The passive voltage: above the device's full voltage it is refused (it
 * was once clamped by the device and reported as applied); below it the
 * run applies and reports it, and the friction level falls with it. */
static void test_passive_voltage(void **state)
{
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err);
    lf_ground *g = record(NULL);
    lf_device *mfd = read_device("thesis-table2-mfd200.json");
    lf_building *b = lf_building_alloc(s, &err);
    lf_building_options o;
    lf_building_result *r = NULL, *full = NULL;
    (void)state;
    assert_int_equal(lf_building_add_device(b, 1, lf_bdevice_from_device(mfd, NULL, &err), &err),
                     LF_OK);
    lf_building_default_options(&o);
    o.duration = 10;
    o.voltage = 20;
    assert_int_equal(lf_building_run(b, g, &o, &r, &err), LF_EUSAGE);
    assert_null(r);
    assert_non_null(strstr(err.msg, "above the full voltage"));
    assert_non_null(strstr(err.msg, "12 V"));
    o.voltage = 12; /* exactly the full voltage is fine */
    assert_int_equal(lf_building_run(b, g, &o, &full, &err), LF_OK);
    o.voltage = 6;
    assert_int_equal(lf_building_run(b, g, &o, &r, &err), LF_OK);
    assert_true(fabs(r->mean_voltage[0] - 6.0) < 1e-12);
    assert_true(fabs(full->mean_voltage[0] - 12.0) < 1e-12);
    assert_true(r->peak_force[0] < 0.9 * full->peak_force[0]);
    lf_building_result_free(r), lf_building_result_free(full);
    lf_building_free(b);
    lf_device_free(mfd);
    lf_structure_free(s);
    lf_ground_free(g);
}

/* The control step: only controllers that sample need it to divide dt
 * (none and passive once refused --dt 0.003 for the 5 ms nobody set); left
 * out it follows dt (the multiple nearest to 5 ms); given and not a
 * multiple, the message names --control-dt. */
static void test_control_step(void **state)
{
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err);
    lf_ground *g = record(NULL);
    lf_device *mfd = read_device("thesis-table2-mfd200.json");
    lf_building *b = lf_building_alloc(s, &err);
    lf_building_options o;
    lf_building_result *r = NULL;
    static const struct {
        lf_control c;
        double dt, cdt, expect; /* expect < 0: refused */
    } cases[] = {
        {LF_CONTROL_NONE, 0.003, 0, 0},        {LF_CONTROL_PASSIVE, 0.01, 0, 0},
        {LF_CONTROL_PASSIVE, 0.003, 0, 0},     {LF_CONTROL_CLIPPED, 0.003, 0, 0.006},
        {LF_CONTROL_CLIPPED, 0.01, 0, 0.01},   {LF_CONTROL_SLIDING, 0.0025, 0, 0.005},
        {LF_CONTROL_ACTIVE, 0.001, 0, 0.005},  {LF_CONTROL_CLIPPED, 0.001, 0.002, 0.002},
        {LF_CONTROL_CLIPPED, 0.003, 0.005, -1},
    };
    size_t c;
    (void)state;
    assert_int_equal(lf_building_add_device(b, 1, lf_bdevice_from_device(mfd, NULL, &err), &err),
                     LF_OK);
    for (c = 0; c < sizeof cases / sizeof *cases; c++) {
        lf_building_default_options(&o);
        o.control = cases[c].c;
        o.dt = cases[c].dt;
        o.control_dt = cases[c].cdt;
        o.duration = 1;
        if (cases[c].expect < 0) {
            assert_int_equal(lf_building_run(b, g, &o, &r, &err), LF_EUSAGE);
            assert_non_null(strstr(err.msg, "--control-dt"));
            continue;
        }
        if (lf_building_run(b, g, &o, &r, &err) != LF_OK)
            fail_msg("%s dt %g: %s", lf_control_name(o.control), o.dt, err.msg);
        assert_true(fabs(r->control_dt - cases[c].expect) < 1e-12);
        assert_true(fabs(lf_building_control_dt(b, &o) - cases[c].expect) < 1e-12);
        lf_building_result_free(r);
        r = NULL;
    }
    lf_building_free(b);
    lf_device_free(mfd);
    lf_structure_free(s);
    lf_ground_free(g);
}

/* ------------------------------------------------ the thesis's case */

static void test_passive_mfd_reduces_drift(void **state)
{
    lf_error err;
    lf_structure *s = lf_structure_thesis(&err);
    int real;
    lf_ground *g = record(&real);
    lf_device *mfd = read_device("thesis-table2-mfd200.json");
    lf_building *b = lf_building_alloc(s, &err);
    lf_building_options o;
    lf_building_result *r = NULL, *u = NULL;
    lf_convergence *cv = NULL;
    (void)state;
    assert_int_equal(lf_building_add_device(b, 1, lf_bdevice_from_device(mfd, NULL, &err), &err),
                     LF_OK);
    lf_building_default_options(&o);
    assert_int_equal(lf_building_run(b, g, &o, &r, &err), LF_OK);
    o.control = LF_CONTROL_NONE;
    assert_int_equal(lf_building_run(b, g, &o, &u, &err), LF_OK);
    print_message("%s: storey-1 peak drift %.3f mm uncontrolled, %.3f mm with the passive MFD "
                  "(%.1f %%)\n",
                  real ? "El Centro" : "synthetic record", u->peak_drift[0] * 1e3,
                  r->peak_drift[0] * 1e3,
                  lf_building_reduction(r->peak_drift[0], u->peak_drift[0]));
    assert_true(r->peak_drift[0] < 0.95 * u->peak_drift[0]);
    /* the --dt convergence report at the default step */
    o.control = LF_CONTROL_PASSIVE;
    assert_int_equal(lf_building_convergence(b, g, &o, &cv, &err), LF_OK);
    print_message("--dt convergence at dt %g s: largest change %.3f %% (%s)\n", cv->dt,
                  100 * cv->worst, cv->worst_what);
    assert_true(cv->worst < 0.005 && cv->nchecked == 11);
    lf_convergence_free(cv);
    lf_building_result_free(r), lf_building_result_free(u);
    lf_building_free(b);
    lf_device_free(mfd);
    lf_structure_free(s);
    lf_ground_free(g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_expm),
        cmocka_unit_test(test_c2d),
        cmocka_unit_test(test_structure),
        cmocka_unit_test(test_ground),
        cmocka_unit_test(test_uncontrolled_vs_modal),
        cmocka_unit_test(test_linear_device),
        cmocka_unit_test(test_energy_balance),
        cmocka_unit_test(test_riccati),
        cmocka_unit_test(test_lqr_gain_independent),
        cmocka_unit_test(test_clipped_rule),
        cmocka_unit_test(test_clipped_rules_in_run),
        cmocka_unit_test(test_sliding_tracking),
        cmocka_unit_test(test_few_floors_many_devices),
        cmocka_unit_test(test_passive_voltage),
        cmocka_unit_test(test_control_step),
        cmocka_unit_test(test_passive_mfd_reduces_drift),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
