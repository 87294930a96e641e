/* lugrefit — synthetic test histories (synth.h).
 *
 * The true stroke comes from a program (a closed form in time, program.c)
 * or a user's history (a cubic spline through it); the true force, by
 * default, from integrating the model on that continuous stroke
 * (truth.c); the recording adds noise and quantisation to both channels.
 * All random draws come from explicitly seeded gsl_rng_mt19937
 * generators, one per stream.
 */
#include "lugrefit/synth.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_spline.h>

#include "lugrefit/replay.h"
#include "synth/priv.h"

#define SYNTH_MAX_SAMPLES ((size_t)100000000)

/* ------------------------------------------------------------------ */
/* The program table                                                   */

#define PROG_THESIS LF_PROG_THESIS
#define PROG_SINE LF_PROG_SINE
#define PROG_CHIRP LF_PROG_CHIRP
#define PROG_STEPS LF_PROG_STEPS
#define PROG_RANDOM LF_PROG_RANDOM
#define PROG_COUNT LF_PROG_COUNT

static const lf_synth_program_info programs[PROG_COUNT] = {
    {"thesis",
     "multi-amplitude non-harmonic history like the thesis's Taylor Devices test (Fig. 25): "
     "four incommensurate sines (0.41 Hz dominant; 0.17, 0.67, 0.93 Hz) under a slowly varying envelope, "
     "2 s tapers, peak |stroke| = amplitude",
     "amplitude, duration"},
    {"sine", "amplitude * sin(2 pi frequency t): a harmonic test", "amplitude, frequency"},
    {"chirp", "sine whose frequency sweeps linearly from f0 (t = 0) to f1 (t = duration)",
     "amplitude, f0, f1"},
    {"steps",
     "ramp-and-hold staircase 0, A/4, A/2, 3A/4, A, 3A/4 ... -A ... 0 (A = amplitude), repeated; each move "
     "lasts 1/frequency s: half a constant-velocity ramp, half a hold (stick, then breakaway)",
     "amplitude, frequency"},
    {"random",
     "band-limited Gaussian random stroke (flat spectrum f0..f1 Hz, seeded), 2 s tapers, "
     "peak |stroke| = amplitude",
     "amplitude, f0, f1, seed"},
};

static const char *const truth_names[] = {"continuous", "zoh", "replay"};

const char *lf_synth_truth_name(int truth_model)
{
    return truth_model >= 0 && truth_model < 3 ? truth_names[truth_model] : NULL;
}

int lf_synth_truth_parse(const char *name, int *truth_model, lf_error *err)
{
    int k;
    for (k = 0; name && truth_model && k < 3; k++)
        if (strcmp(name, truth_names[k]) == 0) {
            *truth_model = k;
            return LF_OK;
        }
    return lf_error_set(err, LF_EUSAGE,
                        "--truth-model '%s': expected 'continuous' (the model integrated on "
                        "the continuous stroke, the default), 'zoh' (the replay with a "
                        "straight line between samples) or 'replay' (the replay with "
                        "--between)",
                        name ? name : "(null)");
}

size_t lf_synth_program_count(void) { return PROG_COUNT; }

const lf_synth_program_info *lf_synth_program_get(size_t i)
{
    return i < PROG_COUNT ? &programs[i] : NULL;
}

int lf_synth_program_index(const char *name)
{
    int i;
    if (!name)
        return -1;
    for (i = 0; i < PROG_COUNT; i++)
        if (strcmp(name, programs[i].name) == 0)
            return i;
    return -1;
}

const lf_synth_program_info *lf_synth_program_find(const char *name)
{
    int k = lf_synth_program_index(name);
    return k >= 0 ? &programs[k] : NULL;
}

/* ------------------------------------------------------------------ */
/* Options                                                             */

void lf_synth_default_options(lf_synth_options *opt)
{
    if (!opt)
        return;
    opt->program = "thesis";
    opt->duration = 50.0;
    opt->rate = 200.0;
    opt->amplitude = 0.2 * 0.0254;
    opt->frequency = 0.5;
    opt->f0 = 0.1;
    opt->f1 = 1.0;
    opt->force_noise = 0.0;
    opt->stroke_noise = 0.0;
    opt->stroke_quantum = 0.0;
    opt->dither_amplitude = 0.0;
    opt->dither_frequency = 20.0;
    opt->force_quantum = 0.0;
    opt->seed = 1;
    opt->truth_model = LF_SYNTH_TRUTH_CONTINUOUS;
    opt->between = LF_BETWEEN_SMOOTH;
    opt->truth_tol = 1e-10;
}

size_t lf_synth_sample_count(const lf_synth_options *opt)
{
    double nd;
    if (!opt || !isfinite(opt->duration) || !isfinite(opt->rate) || !(opt->duration > 0.0) ||
        !(opt->rate > 0.0))
        return 0;
    nd = floor(opt->duration * opt->rate + 0.5) + 1.0;
    if (!(nd >= 2.0) || nd > (double)SYNTH_MAX_SAMPLES)
        return 0;
    return (size_t)nd;
}

static const char *prog_name(const lf_synth_options *opt)
{
    return opt->program ? opt->program : "thesis";
}

static int check_nonneg(double v, const char *what, const char *unit, lf_error *err)
{
    if (!isfinite(v) || v < 0.0)
        return lf_error_set(err, LF_EUSAGE, "%s must be a finite value >= 0 %s (got %g)", what,
                            unit, v);
    return LF_OK;
}

static int check_freq(double f, double rate, const char *what, lf_error *err)
{
    if (!isfinite(f) || !(f > 0.0))
        return lf_error_set(err, LF_EUSAGE, "%s must be a positive frequency in Hz (got %g)",
                            what, f);
    if (!(f < 0.5 * rate))
        return lf_error_set(err, LF_EUSAGE,
                            "%s = %g Hz is not below the Nyquist frequency %g Hz of the "
                            "%g Hz sampling; raise --rate",
                            what, f, 0.5 * rate, rate);
    return LF_OK;
}

int lf_synth_options_check(const lf_synth_options *opt, int check_program, lf_error *err)
{
    int rc, k;
    if (!opt)
        return lf_error_set(err, LF_EINTERNAL, "lf_synth_options_check: NULL options");
    if ((rc = check_nonneg(opt->force_noise, "the force noise", "N", err)) ||
        (rc = check_nonneg(opt->stroke_noise, "the stroke noise", "m", err)) ||
        (rc = check_nonneg(opt->stroke_quantum, "the stroke quantum", "m", err)) ||
        (rc = check_nonneg(opt->dither_amplitude, "the dither amplitude", "m", err)) ||
        (rc = check_nonneg(opt->force_quantum, "the force quantum", "N", err)))
        return rc;
    if (opt->truth_model < 0 || opt->truth_model > 2)
        return lf_error_set(err, LF_EUSAGE, "unknown truth model %d", opt->truth_model);
    if (opt->truth_model == LF_SYNTH_TRUTH_CONTINUOUS &&
        (!isfinite(opt->truth_tol) || !(opt->truth_tol > 0.0) || opt->truth_tol > 1e-3))
        return lf_error_set(err, LF_EUSAGE,
                            "the truth tolerance must lie in (0, 1e-3] (got %g)", opt->truth_tol);
    if (!check_program)
        return LF_OK;
    if (opt->dither_amplitude > 0.0 &&
        (rc = check_freq(opt->dither_frequency, opt->rate, "the dither frequency", err)))
        return rc;
    k = lf_synth_program_index(prog_name(opt));
    if (k < 0) {
        char list[256] = "";
        size_t i, len = 0;
        for (i = 0; i < PROG_COUNT && len < sizeof list; i++) {
            int w = snprintf(list + len, sizeof list - len, "%s%s", i ? ", " : "",
                             programs[i].name);
            if (w > 0)
                len += (size_t)w;
        }
        return lf_error_set(err, LF_EUSAGE, "unknown stroke program '%s' (known: %s)",
                            prog_name(opt), list);
    }
    if (!isfinite(opt->duration) || !(opt->duration > 0.0))
        return lf_error_set(err, LF_EUSAGE, "the duration must be a positive time in s (got %g)",
                            opt->duration);
    if (!isfinite(opt->rate) || !(opt->rate > 0.0))
        return lf_error_set(err, LF_EUSAGE, "the rate must be a positive frequency in Hz (got %g)",
                            opt->rate);
    if (lf_synth_sample_count(opt) == 0)
        return lf_error_set(err, LF_EUSAGE,
                            "%g s at %g Hz gives %.3g samples; between 2 and %zu are possible",
                            opt->duration, opt->rate, opt->duration * opt->rate + 1.0,
                            SYNTH_MAX_SAMPLES);
    if (!isfinite(opt->amplitude) || !(opt->amplitude > 0.0))
        return lf_error_set(err, LF_EUSAGE, "the amplitude must be a positive length in m (got %g)",
                            opt->amplitude);
    switch (k) {
    case PROG_SINE:
    case PROG_STEPS:
        return check_freq(opt->frequency, opt->rate, "the frequency", err);
    case PROG_CHIRP:
        if ((rc = check_freq(opt->f0, opt->rate, "f0", err)) != LF_OK)
            return rc;
        return check_freq(opt->f1, opt->rate, "f1", err);
    case PROG_RANDOM:
        if ((rc = check_freq(opt->f0, opt->rate, "f0", err)) != LF_OK ||
            (rc = check_freq(opt->f1, opt->rate, "f1", err)) != LF_OK)
            return rc;
        if (!(opt->f0 < opt->f1))
            return lf_error_set(err, LF_EUSAGE,
                                "the random program's band needs f0 < f1 (got %g..%g Hz)", opt->f0,
                                opt->f1);
        return LF_OK;
    default:
        return LF_OK;
    }
}

int lf_synth_stroke(const lf_synth_options *opt, double *t, double *x, size_t n, lf_error *err)
{
    lf_program pg;
    int rc;
    size_t i, want;
    if (!opt || !t || !x)
        return lf_error_set(err, LF_EINTERNAL, "lf_synth_stroke: NULL argument");
    if ((rc = lf_synth_options_check(opt, 1, err)) != LF_OK)
        return rc;
    want = lf_synth_sample_count(opt);
    if (n != want)
        return lf_error_set(err, LF_EINTERNAL,
                            "lf_synth_stroke: %zu samples given, the options make %zu", n, want);
    if ((rc = lf_program_init(&pg, opt, n, err)) != LF_OK)
        return rc;
    for (i = 0; i < n; i++) {
        double v, a;
        t[i] = (double)i / opt->rate;
        lf_program_eval(&pg, t[i], &x[i], &v, &a);
    }
    lf_program_clear(&pg);
    return LF_OK;
}

/* ------------------------------------------------------------------ */
/* Making the test                                                     */

static char *dupstr(const char *s)
{
    size_t len;
    char *d;
    if (!s)
        return NULL;
    len = strlen(s) + 1;
    d = malloc(len);
    if (d)
        memcpy(d, s, len);
    return d;
}

static double quantise(double v, double q)
{
    return q > 0.0 ? q * round(v / q) : v;
}

/* Given truth (t, x = x_raw, v, f filled), builds the recorded history. */
static lf_history *record(const lf_history *truth, const lf_synth_options *opt, lf_error *err)
{
    lf_history *h = NULL;
    gsl_rng *rf = NULL, *rx = NULL;
    size_t i, n = truth->n;

    h = lf_history_alloc(n, 1, err);
    if (!h)
        return NULL;
    rf = lf_synth_stream_alloc(opt->seed, LF_STREAM_FORCE);
    rx = lf_synth_stream_alloc(opt->seed, LF_STREAM_STROKE);
    if (!rf || !rx) {
        lf_error_set(err, LF_EINTERNAL, "out of memory allocating random generators");
        goto fail;
    }
    for (i = 0; i < n; i++) {
        double f = truth->f[i], x = truth->x[i];
        if (opt->force_noise > 0.0)
            f += gsl_ran_gaussian(rf, opt->force_noise);
        if (opt->stroke_noise > 0.0)
            x += gsl_ran_gaussian(rx, opt->stroke_noise);
        h->t[i] = truth->t[i];
        h->f[i] = quantise(f, opt->force_quantum);
        h->x[i] = h->x_raw[i] = quantise(x, opt->stroke_quantum);
    }
    if (lf_history_difference(h, err) != LF_OK)
        goto fail;
    gsl_rng_free(rf);
    gsl_rng_free(rx);
    return h;
fail:
    gsl_rng_free(rf);
    gsl_rng_free(rx);
    lf_history_free(h);
    return NULL;
}

static int set_source(lf_history *h, const char *text, lf_error *err)
{
    free(h->source);
    h->source = NULL;
    if (!text)
        return LF_OK;
    h->source = dupstr(text);
    if (!h->source)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    return LF_OK;
}

/* A user's stroke as a function of time: the natural cubic spline through
 * its samples (GSL), linear for two samples. */
typedef struct spline_fn {
    gsl_interp *ip;
    gsl_interp_accel *acc;
    const double *t, *x;
    size_t n;
} spline_fn;

static void spline_eval(const void *ctx, double t, double *x, double *v, double *a)
{
    const spline_fn *sp = ctx;
    if (t < sp->t[0])
        t = sp->t[0];
    if (t > sp->t[sp->n - 1])
        t = sp->t[sp->n - 1];
    *x = gsl_interp_eval(sp->ip, sp->t, sp->x, t, sp->acc);
    *v = gsl_interp_eval_deriv(sp->ip, sp->t, sp->x, t, sp->acc);
    *a = gsl_interp_eval_deriv2(sp->ip, sp->t, sp->x, t, sp->acc);
}

/* Fills truth->f (the noise-free force) by the truth model of opt on the
 * continuous stroke fn (NULL: only the replay models are possible). */
static int true_force(const lf_model *m, const double *p, lf_history *tr,
                      const lf_synth_options *opt, const lf_stroke_fn *fn,
                      lf_synth_truth_report *rep, lf_error *err)
{
    lf_synth_truth_report r;
    int rc;
    memset(&r, 0, sizeof r);
    r.model = opt->truth_model;
    if (opt->truth_model == LF_SYNTH_TRUTH_CONTINUOUS) {
        lf_truth_result tres;
        rc = lf_truth_continuous(m, p, fn, tr->t, tr->n, opt->truth_tol, tr->f, NULL, &tres,
                                 err);
        if (rc != LF_OK)
            return rc;
        r.rtol = tres.rtol;
        r.hmax = tres.hmax;
        r.check_diff = tres.check_diff;
        r.steps = tres.steps;
        r.events = tres.events;
    } else {
        lf_replay_options ro;
        lf_replay_default_options(&ro);
        ro.between = opt->truth_model == LF_SYNTH_TRUTH_ZOH ? LF_BETWEEN_LINEAR : opt->between;
        r.between = ro.between;
        if ((rc = lf_replay_opt(m, p, tr, &ro, tr->f, NULL, err)) != LF_OK)
            return rc;
    }
    if (rep)
        *rep = r;
    return LF_OK;
}

/* Fills truth->f, then records; shared by both entry points. */
static lf_history *finish(const lf_model *m, const double *p, lf_history *tr,
                          const lf_synth_options *opt, const lf_stroke_fn *fn,
                          const char *source, lf_history **truth, lf_synth_truth_report *rep,
                          lf_error *err)
{
    lf_history *h = NULL;
    if (lf_history_difference(tr, err) != LF_OK)
        goto fail;
    if (true_force(m, p, tr, opt, fn, rep, err) != LF_OK)
        goto fail;
    h = record(tr, opt, err);
    if (!h)
        goto fail;
    if (set_source(h, source, err) != LF_OK || set_source(tr, source, err) != LF_OK)
        goto fail;
    snprintf(h->columns, sizeof h->columns,
             "synthetic: recorded stroke (noise %g m, step %g m), recorded force (noise %g N, "
             "step %g N)",
             opt->stroke_noise, opt->stroke_quantum, opt->force_noise, opt->force_quantum);
    snprintf(tr->columns, sizeof tr->columns, "synthetic: true stroke, noise-free model force");
    if (truth)
        *truth = tr;
    else
        lf_history_free(tr);
    return h;
fail:
    lf_history_free(h);
    lf_history_free(tr);
    return NULL;
}

static int check_model(const lf_model *m, const double *p, lf_error *err)
{
    if (!m || !p)
        return lf_error_set(err, LF_EINTERNAL, "synth: NULL model or parameters");
    return lf_model_check(m, p, err);
}

lf_history *lf_synth_make_ex(const lf_model *m, const double *p, const lf_synth_options *opt,
                             lf_history **truth, lf_synth_truth_report *rep, lf_error *err)
{
    lf_synth_options def;
    lf_history *tr = NULL, *h;
    lf_program pg;
    lf_stroke_fn fn;
    size_t n, i;
    char source[128];

    if (truth)
        *truth = NULL;
    if (!opt) {
        lf_synth_default_options(&def);
        opt = &def;
    }
    if (check_model(m, p, err) != LF_OK || lf_synth_options_check(opt, 1, err) != LF_OK)
        return NULL;
    n = lf_synth_sample_count(opt);
    tr = lf_history_alloc(n, 1, err);
    if (!tr)
        return NULL;
    if (lf_program_init(&pg, opt, n, err) != LF_OK) {
        lf_history_free(tr);
        return NULL;
    }
    for (i = 0; i < n; i++) {
        double v, a;
        tr->t[i] = (double)i / opt->rate;
        lf_program_eval(&pg, tr->t[i], &tr->x[i], &v, &a);
    }
    memcpy(tr->x_raw, tr->x, n * sizeof *tr->x);
    snprintf(source, sizeof source, "synthetic (program %s, seed %lu)", prog_name(opt),
             opt->seed);
    fn.eval = lf_program_eval;
    fn.ctx = &pg;
    h = finish(m, p, tr, opt, &fn, source, truth, rep, err);
    lf_program_clear(&pg);
    return h;
}

lf_history *lf_synth_make(const lf_model *m, const double *p, const lf_synth_options *opt,
                          lf_history **truth, lf_error *err)
{
    return lf_synth_make_ex(m, p, opt, truth, NULL, err);
}

lf_history *lf_synth_from_stroke_ex(const lf_model *m, const double *p,
                                    const lf_history *stroke, const lf_synth_options *opt,
                                    lf_history **truth, lf_synth_truth_report *rep,
                                    lf_error *err)
{
    lf_synth_options def;
    lf_history *tr = NULL, *h;
    spline_fn sp;
    lf_stroke_fn fn;
    size_t n;

    if (truth)
        *truth = NULL;
    if (!opt) {
        lf_synth_default_options(&def);
        opt = &def;
    }
    if (!stroke || !stroke->t || !stroke->x) {
        lf_error_set(err, LF_EINTERNAL, "lf_synth_from_stroke: NULL stroke");
        return NULL;
    }
    if (stroke->n < 2) {
        lf_error_set(err, LF_EDATA, "%s: a stroke history needs at least 2 samples",
                     stroke->source ? stroke->source : "stroke");
        return NULL;
    }
    if (check_model(m, p, err) != LF_OK || lf_synth_options_check(opt, 0, err) != LF_OK)
        return NULL;
    n = stroke->n;
    tr = lf_history_alloc(n, 1, err);
    if (!tr)
        return NULL;
    memcpy(tr->t, stroke->t, n * sizeof *tr->t);
    memcpy(tr->x, stroke->x, n * sizeof *tr->x);
    memcpy(tr->x_raw, stroke->x, n * sizeof *tr->x);
    memset(&sp, 0, sizeof sp);
    sp.t = tr->t;
    sp.x = tr->x;
    sp.n = n;
    sp.ip = gsl_interp_alloc(n >= 3 ? gsl_interp_cspline : gsl_interp_linear, n);
    sp.acc = gsl_interp_accel_alloc();
    if (!sp.ip || !sp.acc || gsl_interp_init(sp.ip, sp.t, sp.x, n) != GSL_SUCCESS) {
        gsl_interp_free(sp.ip);
        gsl_interp_accel_free(sp.acc);
        lf_history_free(tr);
        lf_error_set(err, LF_EDATA, "%s: cannot interpolate the stroke (are the times strictly "
                                    "increasing?)",
                     stroke->source ? stroke->source : "stroke");
        return NULL;
    }
    fn.eval = spline_eval;
    fn.ctx = &sp;
    h = finish(m, p, tr, opt, &fn, stroke->source, truth, rep, err);
    gsl_interp_free(sp.ip);
    gsl_interp_accel_free(sp.acc);
    return h;
}

lf_history *lf_synth_from_stroke(const lf_model *m, const double *p, const lf_history *stroke,
                                 const lf_synth_options *opt, lf_history **truth, lf_error *err)
{
    return lf_synth_from_stroke_ex(m, p, stroke, opt, truth, NULL, err);
}

int lf_synth_info_compute(const lf_history *rec, const lf_history *truth, lf_synth_info *info,
                          lf_error *err)
{
    size_t i, n;
    double sf = 0.0, sx = 0.0;
    if (!rec || !truth || !info || !rec->f || !truth->f || rec->n != truth->n || rec->n < 1)
        return lf_error_set(err, LF_EINTERNAL, "lf_synth_info_compute: unusable arguments");
    n = rec->n;
    memset(info, 0, sizeof *info);
    info->n = n;
    info->duration = truth->t[n - 1] - truth->t[0];
    info->force_min = INFINITY;
    info->force_max = -INFINITY;
    for (i = 0; i < n; i++) {
        double df = rec->f[i] - truth->f[i], dx = rec->x_raw[i] - truth->x[i];
        sf += df * df;
        sx += dx * dx;
        if (fabs(truth->x[i]) > info->stroke_peak)
            info->stroke_peak = fabs(truth->x[i]);
        if (fabs(truth->v[i]) > info->velocity_peak)
            info->velocity_peak = fabs(truth->v[i]);
        if (truth->f[i] < info->force_min)
            info->force_min = truth->f[i];
        if (truth->f[i] > info->force_max)
            info->force_max = truth->f[i];
    }
    info->force_noise_rms = sqrt(sf / (double)n);
    info->stroke_noise_rms = sqrt(sx / (double)n);
    return LF_OK;
}

/* ------------------------------------------------------------------ */
/* The truth file                                                      */

static int put_quantity(json_t *o, const char *key, double v, const char *unit)
{
    json_t *q = json_pack("{s:f,s:s}", "value", v, "unit", unit);
    return q ? json_object_set_new(o, key, q) : -1;
}

char *lf_synth_truth_dump(const lf_paramset *truth, const lf_synth_options *opt,
                          const lf_history *stroke_input, const lf_synth_info *info,
                          const char *command, lf_error *err)
{
    char *text = NULL, *out = NULL;
    json_t *root = NULL, *syn = NULL;
    json_error_t je;
    int bad = 0, k;
    size_t len;

    if (!truth || !opt) {
        lf_error_set(err, LF_EINTERNAL, "lf_synth_truth_dump: NULL argument");
        return NULL;
    }
    text = lf_paramset_dump(truth, err);
    if (!text)
        return NULL;
    root = json_loads(text, 0, &je);
    if (!root) {
        lf_error_set(err, LF_EINTERNAL, "re-reading the dumped parameter set failed: %s", je.text);
        goto done;
    }
    syn = json_object();
    if (!syn)
        goto oom;
    k = lf_synth_program_index(prog_name(opt));
    if (stroke_input) {
        json_t *js = json_pack("{s:s,s:s}", "path",
                               stroke_input->source ? stroke_input->source : "",
                               "sha256", stroke_input->sha256);
        bad |= !js || json_object_set_new(syn, "stroke", js);
    } else {
        bad |= json_object_set_new(syn, "program", json_string(prog_name(opt)));
    }
    bad |= json_object_set_new(syn, "samples", json_integer(info ? (json_int_t)info->n
                                                          : (json_int_t)lf_synth_sample_count(opt)));
    if (!stroke_input) {
        bad |= put_quantity(syn, "duration", opt->duration, "s");
        bad |= put_quantity(syn, "rate", opt->rate, "Hz");
        bad |= put_quantity(syn, "amplitude", opt->amplitude, "m");
        if (k == PROG_SINE || k == PROG_STEPS)
            bad |= put_quantity(syn, "frequency", opt->frequency, "Hz");
        if (k == PROG_CHIRP || k == PROG_RANDOM) {
            bad |= put_quantity(syn, "f0", opt->f0, "Hz");
            bad |= put_quantity(syn, "f1", opt->f1, "Hz");
        }
    }
    bad |= put_quantity(syn, "force_noise", opt->force_noise, "N");
    bad |= put_quantity(syn, "stroke_noise", opt->stroke_noise, "m");
    bad |= put_quantity(syn, "stroke_quantum", opt->stroke_quantum, "m");
    bad |= put_quantity(syn, "force_quantum", opt->force_quantum, "N");
    if (opt->dither_amplitude > 0.0) {
        bad |= put_quantity(syn, "dither_amplitude", opt->dither_amplitude, "m");
        bad |= put_quantity(syn, "dither_frequency", opt->dither_frequency, "Hz");
    }
    bad |= json_object_set_new(syn, "seed", json_integer((json_int_t)opt->seed));
    bad |= json_object_set_new(syn, "rng", json_string("gsl_rng_mt19937"));
    if (info) {
        json_t *jr = json_object();
        bad |= !jr;
        if (jr) {
            bad |= put_quantity(jr, "force_noise_rms", info->force_noise_rms, "N");
            bad |= put_quantity(jr, "stroke_noise_rms", info->stroke_noise_rms, "m");
            bad |= put_quantity(jr, "force_min", info->force_min, "N");
            bad |= put_quantity(jr, "force_max", info->force_max, "N");
            bad |= put_quantity(jr, "stroke_peak", info->stroke_peak, "m");
            bad |= put_quantity(jr, "velocity_peak", info->velocity_peak, "m/s");
            bad |= json_object_set_new(syn, "realised", jr);
        }
    }
    if (info) {
        const lf_synth_truth_report *tr = &info->truth;
        json_t *jt = json_object();
        bad |= !jt;
        if (jt) {
            const char *nm = lf_synth_truth_name(tr->model);
            bad |= json_object_set_new(jt, "model", json_string(nm ? nm : "?"));
            if (tr->model == LF_SYNTH_TRUTH_CONTINUOUS) {
                json_t *jc = json_object();
                bad |= json_object_set_new(jt, "solver", json_string("gsl odeiv2 msbdf"));
                bad |= json_object_set_new(jt, "rtol", json_real(tr->rtol));
                bad |= put_quantity(jt, "max_step", tr->hmax, "s");
                bad |= !jc;
                if (jc) {
                    bad |= json_object_set_new(jc, "rtol", json_real(16.0 * tr->rtol));
                    bad |= put_quantity(jc, "max_step", 2.0 * tr->hmax, "s");
                    bad |= put_quantity(jc, "max_force_difference", tr->check_diff, "N");
                    bad |= json_object_set_new(jt, "check", jc);
                }
                bad |= json_object_set_new(jt, "steps", json_integer((json_int_t)tr->steps));
                bad |= json_object_set_new(jt, "events", json_integer((json_int_t)tr->events));
            } else {
                bad |= json_object_set_new(jt, "between",
                                           json_string(lf_between_name((lf_between)tr->between)));
            }
            bad |= json_object_set_new(syn, "truth", jt);
        }
    }
    if (command)
        bad |= json_object_set_new(syn, "command", json_string(command));
    if (bad)
        goto oom;
    if (json_object_set(root, "synth", syn))
        goto oom;
    out = json_dumps(root, JSON_INDENT(2) | JSON_REAL_PRECISION(17));
    if (!out) {
        lf_error_set(err, LF_EINTERNAL, "cannot serialise the truth file (non-finite value?)");
        goto done;
    }
    len = strlen(out);
    {
        char *o2 = malloc(len + 2);
        if (!o2) {
            free(out);
            out = NULL;
            goto oom;
        }
        memcpy(o2, out, len);
        o2[len] = '\n';
        o2[len + 1] = '\0';
        free(out);
        out = o2;
    }
    goto done;
oom:
    lf_error_set(err, LF_EINTERNAL, "out of memory writing the truth file");
done:
    json_decref(syn);
    json_decref(root);
    free(text);
    return out;
}
