/* lugrefit — the similarity law: every parameter scaled by the factor of its
 * SI dimension (see device.h, and the README's `lugrefit scale`). */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/device.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* exponents of N, m, s */
typedef struct dim {
    double N, m, s;
} dim;

static int symbol_dim(const char *sym, size_t len, dim *d)
{
    static const struct {
        const char *name;
        double N, m, s;
    } tab[] = {{"N", 1, 0, 0}, {"m", 0, 1, 0},  {"s", 0, 0, 1}, {"J", 1, 1, 0},
               {"W", 1, 1, -1}, {"kg", 1, -1, 2}, {"V", 0, 0, 0}, {"1", 0, 0, 0}};
    size_t i;
    for (i = 0; i < sizeof tab / sizeof *tab; i++)
        if (strlen(tab[i].name) == len && strncmp(tab[i].name, sym, len) == 0) {
            d->N = tab[i].N;
            d->m = tab[i].m;
            d->s = tab[i].s;
            return 0;
        }
    return -1;
}

/* a product "a.b^2*c" (optionally in parentheses) from *p; sign ±1 */
static int product(const char **pp, double sign, dim *acc)
{
    const char *p = *pp;
    int paren = 0;
    if (*p == '(') {
        paren = 1;
        p++;
    }
    for (;;) {
        const char *q = p;
        dim d;
        double e = 1.0;
        while (*q && (isalnum((unsigned char)*q)))
            q++;
        if (q == p || symbol_dim(p, (size_t)(q - p), &d) != 0)
            return -1;
        p = q;
        if (*p == '^') {
            char *end;
            e = strtod(p + 1, &end);
            if (end == p + 1)
                return -1;
            p = end;
        }
        acc->N += sign * e * d.N;
        acc->m += sign * e * d.m;
        acc->s += sign * e * d.s;
        if (*p == '.' || *p == '*') {
            p++;
            continue;
        }
        break;
    }
    if (paren) {
        if (*p != ')')
            return -1;
        p++;
    }
    *pp = p;
    return 0;
}

static int parse_unit(const char *unit, dim *d)
{
    char buf[96];
    const char *p;
    size_t j = 0;
    /* drop spaces, read '·' as '.' */
    for (p = unit; *p && j + 1 < sizeof buf; p++) {
        if (*p == ' ')
            continue;
        if ((unsigned char)p[0] == 0xc2 && (unsigned char)p[1] == 0xb7) {
            buf[j++] = '.';
            p++;
            continue;
        }
        buf[j++] = *p;
    }
    buf[j] = '\0';
    d->N = d->m = d->s = 0.0;
    p = buf;
    if (product(&p, 1.0, d) != 0)
        return -1;
    while (*p == '/') {
        p++;
        if (product(&p, -1.0, d) != 0)
            return -1;
    }
    return *p ? -1 : 0;
}

int lf_scale_unit_factor(const char *unit, const lf_scale_factors *f, double *factor,
                         lf_error *err)
{
    dim d;
    double lt;
    if (!unit || !f || !factor)
        return lf_error_set(err, LF_EINTERNAL, "lf_scale_unit_factor: NULL argument");
    if (parse_unit(unit, &d) != 0)
        return lf_error_set(err, LF_EUSAGE,
                            "cannot scale a parameter in \"%s\": the similarity law reads "
                            "products and quotients of N, m, s, J, W, kg, V",
                            unit);
    lt = f->length / f->velocity;
    *factor = pow(f->force, d.N) * pow(f->length, d.m) * pow(lt, d.s);
    return LF_OK;
}

lf_paramset *lf_scale_params(const lf_paramset *ps, const lf_scale_factors *f, lf_error *err)
{
    lf_paramset *out;
    size_t i;
    if (!ps || !f) {
        lf_error_set(err, LF_EINTERNAL, "lf_scale_params: NULL argument");
        return NULL;
    }
    if (!(f->force > 0.0) || !(f->length > 0.0) || !(f->velocity > 0.0) ||
        !isfinite(f->force * f->length * f->velocity)) {
        lf_error_set(err, LF_EUSAGE, "scale factors must be positive and finite");
        return NULL;
    }
    if (!(out = lf_paramset_convert(ps, ps->model, NULL, err)))
        return NULL;
    for (i = 0; i < out->model->np; i++) {
        const lf_param_info *pi = &out->model->param[i];
        double k;
        if (lf_scale_unit_factor(pi->unit, f, &k, err) != LF_OK) {
            lf_paramset_free(out);
            return NULL;
        }
        if (k != 1.0)
            out->value[i] = ps->value[i] * k;
    }
    if (lf_model_check(out->model, out->value, err) != LF_OK) {
        lf_error_prefix(err, "the scaled parameter set");
        lf_paramset_free(out);
        return NULL;
    }
    return out;
}

double lf_scale_kc_peak(double k, double c, double amplitude, double frequency)
{
    double w = 2.0 * M_PI * frequency;
    return hypot(k * amplitude, c * amplitude * w);
}

/* ---- designing an MFD to a rating (lugrefit scale --force, --zero-volt-force) ---- */

/* the peak |F| of the device's loop at volt in the test */
static int test_peak(const lf_device *d, double volt, const lf_loops_options *o, double *peak,
                     lf_error *err)
{
    lf_loop l;
    int rc = lf_device_loop(d, volt, o, &l, err);
    if (rc != LF_OK)
        return rc;
    *peak = l.peak;
    lf_loop_free(&l);
    return LF_OK;
}

int lf_device_rating(const lf_device *d, const lf_loops_options *o, double *peak_full,
                     double *peak_zero, lf_error *err)
{
    int rc;
    if (!d || !peak_full || !peak_zero)
        return lf_error_set(err, LF_EINTERNAL, "lf_device_rating: NULL argument");
    if ((rc = test_peak(d, lf_device_vmax(d), o, peak_full, err)) != LF_OK)
        return rc;
    return test_peak(d, 0.0, o, peak_zero, err);
}

void lf_mfd_design_init(lf_mfd_design *ds, const lf_paramset *element)
{
    memset(ds, 0, sizeof *ds);
    ds->element = element;
    ds->f.force = ds->f.length = ds->f.velocity = 1.0;
    ds->parts.k = ds->parts.c = ds->parts.vmax = ds->parts.tau_v = ds->parts.drag0 = NAN;
    ds->rating = ds->zero_volt_force = NAN;
    ds->kc_ratio = 2.0;
    lf_loops_default_options(&ds->test);
    ds->peak_full = ds->peak_zero = NAN;
}

/* the friction element at force factor lf: the law, then the base overrides */
static lf_paramset *design_element(const lf_mfd_design *ds, double lf, lf_error *err)
{
    lf_scale_factors f = ds->f;
    lf_paramset *el;
    size_t j;
    f.force = lf;
    if (!(el = lf_scale_params(ds->element, &f, err)))
        return NULL;
    if (ds->base)
        for (j = 0; j < LF_P_NBASE; j++)
            if (!isnan(ds->base[j]))
                el->value[j] = ds->base[j];
    return el;
}

/* the parts at force factor lf before k, c are solved: given, or the input
 * device's scaled by the law, or the defaults (0; vmax 12 V) */
static lf_mfd_params design_parts(const lf_mfd_design *ds, double lf)
{
    lf_mfd_params p = ds->parts;
    double lt = ds->f.length / ds->f.velocity;
    const lf_mfd_params *in = ds->from;
    if (isnan(p.k))
        p.k = in ? in->k * lf / ds->f.length : 0.0;
    if (isnan(p.c))
        p.c = in ? in->c * lf / ds->f.velocity : 0.0;
    if (isnan(p.tau_v))
        p.tau_v = in ? in->tau_v * lt : 0.0;
    if (isnan(p.drag0))
        p.drag0 = in ? in->drag0 * lf : 0.0;
    if (isnan(p.vmax))
        p.vmax = in ? in->vmax : 12.0;
    return p;
}

/* k and c on the line the design leaves free, at parameter s >= 0 */
static void kc_at(const lf_mfd_design *ds, double s, lf_mfd_params *p)
{
    if (!isnan(ds->parts.k) && isnan(ds->parts.c))
        p->c = s;
    else if (isnan(ds->parts.k) && !isnan(ds->parts.c))
        p->k = s;
    else {
        p->c = s;
        p->k = ds->kc_ratio * s;
    }
}

/* root of g on [lo, hi] with g(lo) < 0 < g(hi) (Illinois regula falsi); g
 * increasing there.  Returns the root, or NAN with err set. */
typedef int (*design_fn)(const lf_mfd_design *ds, double s, void *ctx, double *g, lf_error *err);

static double solve_increasing(const lf_mfd_design *ds, design_fn fn, void *ctx, double lo,
                               double glo, double hi, double ghi, double tol, lf_error *err)
{
    int it, side = 0;
    for (it = 0; it < 100; it++) {
        double s = (lo * ghi - hi * glo) / (ghi - glo), g = NAN;
        if (!(s > lo && s < hi))
            s = 0.5 * (lo + hi);
        if (fn(ds, s, ctx, &g, err) != LF_OK)
            return NAN;
        if (fabs(g) <= tol || (hi - lo) <= 1e-15 * hi)
            return s;
        if (g < 0) {
            lo = s;
            glo = g;
            if (side == -1)
                ghi *= 0.5;
            side = -1;
        } else {
            hi = s;
            ghi = g;
            if (side == 1)
                glo *= 0.5;
            side = 1;
        }
    }
    lf_error_set(err, LF_EINTERNAL, "scale: the design did not converge in 100 steps");
    return NAN;
}

/* g = the device's peak at 0 V minus the target, for k, c at s */
typedef struct kc_ctx {
    const lf_paramset *el;
    lf_mfd_params parts;
} kc_ctx;

static int kc_residual(const lf_mfd_design *ds, double s, void *vctx, double *g, lf_error *err)
{
    kc_ctx *c = (kc_ctx *)vctx;
    lf_mfd_params p = c->parts;
    lf_device *d;
    double pk = NAN;
    int rc;
    kc_at(ds, s, &p);
    if (!(d = lf_device_mfd_new(c->el, &p, err)))
        return err ? err->status : LF_EINTERNAL;
    rc = test_peak(d, 0.0, &ds->test, &pk, err);
    lf_device_free(d);
    *g = pk - ds->zero_volt_force;
    return rc;
}

/* solves the free k, c so that the device peaks at zero_volt_force at 0 V */
static int solve_kc(const lf_mfd_design *ds, const lf_paramset *el, lf_mfd_params *p,
                    lf_error *err)
{
    kc_ctx c;
    double g0 = NAN, s1, g1 = NAN, s;
    double w = 2.0 * M_PI * ds->test.frequency, A = ds->test.amplitude, F0 = ds->zero_volt_force;
    double s2 = el->value[LF_P_SIGMA2];
    int rc;
    c.el = el;
    c.parts = *p;
    if ((rc = kc_residual(ds, 0.0, &c, &g0, err)) != LF_OK)
        return rc;
    if (g0 >= 0.0)
        return lf_error_set(err, LF_EUSAGE,
                            "--zero-volt-force %g N cannot be met: the friction element's "
                            "sigma2*v alone (with what is given) gives %.4g N at 0 V",
                            F0, g0 + F0);
    /* a first guess from the linear part k x + (c + sigma2) v, then doubled
     * until the peak is above the target */
    if (!isnan(ds->parts.k) && isnan(ds->parts.c))
        s1 = F0 > ds->parts.k * A ? sqrt(F0 * F0 - ds->parts.k * A * ds->parts.k * A) / (A * w) - s2
                                  : 0.0;
    else if (isnan(ds->parts.k) && !isnan(ds->parts.c))
        s1 = F0 > (ds->parts.c + s2) * A * w
                 ? sqrt(F0 * F0 - (ds->parts.c + s2) * A * w * (ds->parts.c + s2) * A * w) / A
                 : 0.0;
    else
        s1 = F0 / (A * hypot(ds->kc_ratio, w));
    if (!(s1 > 0.0))
        s1 = F0 / (A * (1.0 + w));
    for (;;) {
        if ((rc = kc_residual(ds, s1, &c, &g1, err)) != LF_OK)
            return rc;
        if (g1 >= 0.0)
            break;
        if (s1 > 1e15)
            return lf_error_set(err, LF_EUSAGE, "--zero-volt-force %g N cannot be met", F0);
        s1 *= 2.0;
    }
    s = g1 == 0.0 ? s1 : solve_increasing(ds, kc_residual, &c, 0.0, g0, s1, g1, 1e-10 * F0, err);
    if (isnan(s))
        return err ? err->status : LF_EINTERNAL;
    kc_at(ds, s, p);
    return LF_OK;
}

/* the device at force factor lf (k, c solved when asked) */
static lf_device *design_device(const lf_mfd_design *ds, double lf, lf_mfd_params *parts_out,
                                lf_error *err)
{
    lf_paramset *el = design_element(ds, lf, err);
    lf_mfd_params p;
    lf_device *d = NULL;
    if (!el)
        return NULL;
    p = design_parts(ds, lf);
    if (isnan(ds->zero_volt_force) || solve_kc(ds, el, &p, err) == LF_OK) {
        d = lf_device_mfd_new(el, &p, err);
        if (parts_out)
            *parts_out = p;
    }
    lf_paramset_free(el);
    return d;
}

/* g = the device's peak at vmax minus the rating, at force factor lf */
static int rating_residual(const lf_mfd_design *ds, double lf, void *ctx, double *g,
                           lf_error *err)
{
    lf_device *d = design_device(ds, lf, NULL, err);
    double pk = NAN;
    int rc;
    (void)ctx;
    if (!d)
        return err ? err->status : LF_EINTERNAL;
    rc = test_peak(d, lf_device_vmax(d), &ds->test, &pk, err);
    lf_device_free(d);
    *g = pk - ds->rating;
    return rc;
}

lf_device *lf_mfd_design_solve(lf_mfd_design *ds, lf_error *err)
{
    lf_device *d;
    if (!ds || !ds->element) {
        lf_error_set(err, LF_EINTERNAL, "lf_mfd_design_solve: NULL argument");
        return NULL;
    }
    if (!isnan(ds->rating)) {
        double fs = ds->element->value[LF_P_FS], lo, hi, glo = NAN, ghi = NAN, lf;
        if (!(ds->rating > 0.0) || !(fs > 0.0)) {
            lf_error_set(err, LF_EUSAGE, "the rating must be a force > 0");
            return NULL;
        }
        /* bracket: the friction element scaled to a millionth of the rating,
         * and to as much as its stiction level takes */
        lo = 1e-6 * ds->rating / fs;
        if (rating_residual(ds, lo, NULL, &glo, err) != LF_OK)
            return NULL;
        if (glo >= 0.0) {
            lf_error_set(err, LF_EUSAGE,
                         "the rating %g N leaves nothing for the friction element: the "
                         "spring, the dashpot and the element's viscous sigma2*v alone give "
                         "%.4g N at full voltage in the rating test",
                         ds->rating, glo + ds->rating);
            return NULL;
        }
        hi = ds->rating / fs;
        for (;;) {
            int r = rating_residual(ds, hi, NULL, &ghi, err);
            if (r == LF_EUSAGE && !isnan(ds->zero_volt_force)) {
                /* k, c cannot meet the 0 V target at this factor (sigma2*v
                 * grows with it): the largest factor that still can, by
                 * bisection, must reach the rating */
                double ok = lo, bad = hi, gok = glo;
                int it;
                for (it = 0; it < 60; it++) {
                    double mid = 0.5 * (ok + bad), g = NAN;
                    r = rating_residual(ds, mid, NULL, &g, err);
                    if (r == LF_OK) {
                        ok = mid;
                        gok = g;
                        if (g >= 0.0)
                            break;
                    } else if (r == LF_EUSAGE) {
                        bad = mid;
                    } else {
                        return NULL;
                    }
                }
                if (!(gok >= 0.0)) {
                    lf_error_set(err, LF_EUSAGE,
                                 "the rating %g N and --zero-volt-force %g N cannot both be "
                                 "met: the element's viscous sigma2*v grows with the force "
                                 "factor, and at the largest factor that leaves room for %g N "
                                 "at 0 V the device peaks at %.4g N at full voltage",
                                 ds->rating, ds->zero_volt_force, ds->zero_volt_force,
                                 gok + ds->rating);
                    return NULL;
                }
                hi = ok;
                ghi = gok;
                break;
            }
            if (r != LF_OK)
                return NULL;
            if (ghi >= 0.0)
                break;
            lo = hi;
            glo = ghi;
            hi *= 2.0;
            if (hi > 1e12 * ds->rating / fs) {
                lf_error_set(err, LF_EUSAGE, "the rating %g N cannot be reached", ds->rating);
                return NULL;
            }
        }
        lf = solve_increasing(ds, rating_residual, NULL, lo, glo, hi, ghi, 1e-9 * ds->rating,
                              err);
        if (isnan(lf))
            return NULL;
        ds->f.force = lf;
    }
    if (!(d = design_device(ds, ds->f.force, &ds->parts_made, err)))
        return NULL;
    if (lf_device_rating(d, &ds->test, &ds->peak_full, &ds->peak_zero, err) != LF_OK) {
        lf_device_free(d);
        return NULL;
    }
    return d;
}
