/* libFuzzer harness: the replay with effects (lib/replay, lib/model/effects)
 * over fuzzed parameters and short histories.  The bytes choose the effects
 * (a subset of the catalogue, in catalogue order), each parameter (a point
 * of its bounds, log-uniform for an unbounded one, or one of its special
 * values: the bounds, the null and the typical value), and a history of 2 to
 * 64 samples (time steps from 1e-9 to 10 s, optionally epoch-style time
 * stamps, strokes from nm to m, forces).  Invariants: a replay that
 * succeeds gives finite forces and states, the same forces twice, and the
 * SSR that lf_replay_ssr computes; a plain LuGre replay gives the forces of
 * its Jacobian; failures are clean one-line messages. */
#include <math.h>

#include "fuzz.h"
#include "lugrefit/effect.h"
#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/replay.h"

typedef struct {
    const uint8_t *p;
    size_t n;
} bytes;

static unsigned take(bytes *b, unsigned bits)
{
    unsigned v = 0, k;
    for (k = 0; k < (bits + 7) / 8; k++) {
        v = (v << 8) | (b->n ? *b->p : 0u);
        if (b->n)
            b->p++, b->n--;
    }
    return bits >= 32 ? v : v & ((1u << bits) - 1u);
}

static double unit(bytes *b) { return (double)take(b, 16) / 65535.0; }

static double param_value(const lf_param_info *pi, bytes *b)
{
    unsigned sel = take(b, 8);
    double u = unit(b), lo = pi->lo, hi = pi->hi, t = fabs(pi->typical);
    switch (sel % 8) {
    case 0:
        return pi->null_value;
    case 1:
        return pi->typical;
    case 2:
        return isfinite(lo) ? lo : -1e300;
    case 3:
        return isfinite(hi) ? hi : 1e300;
    default:
        break;
    }
    if (isfinite(lo) && isfinite(hi))
        return lo + u * (hi - lo);
    if (!(t > 0))
        t = 1.0;
    /* an unbounded side: log-uniform over twelve decades around typical */
    return (isfinite(lo) ? lo : 0.0) + t * pow(10.0, 12.0 * u - 6.0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static lf_registry *reg;
    bytes b = {data, size};
    char spec[512] = "lugre";
    unsigned mask, k;
    lf_model *m = NULL;
    lf_history *h = NULL;
    double p[LF_MODEL_MAX_PARAMS], *F = NULL, *F2 = NULL, *z = NULL, *dF = NULL, ssr = 0.0;
    size_t n, i, j, used;
    lf_error err;
    int rc, epoch;
    if (size < 4)
        return 0;
    if (!reg && !(reg = lf_registry_alloc(NULL)))
        abort();
    mask = take(&b, 16);
    for (k = 0; k < lf_registry_count(reg) && k < 16; k++)
        if (mask & (1u << k)) {
            strcat(spec, "+");
            strcat(spec, lf_registry_get(reg, k)->name);
        }
    m = lf_model_alloc_with(reg, spec, &err);
    FUZZ_ASSERT(m != NULL);
    for (j = 0; j < m->np; j++)
        p[j] = param_value(&m->param[j], &b);
    n = 2 + take(&b, 8) % 63;
    epoch = (int)take(&b, 1);
    h = lf_history_alloc(n, 1, &err);
    FUZZ_ASSERT(h != NULL);
    {
        double t = epoch ? 1.7e9 : 0.0, x = 0.0;
        double xscale = pow(10.0, -9.0 + 9.0 * unit(&b));
        for (i = 0; i < n; i++) {
            if (i)
                t += pow(10.0, -9.0 + 10.0 * unit(&b));
            x += xscale * (2.0 * unit(&b) - 1.0);
            h->t[i] = t;
            h->x[i] = h->x_raw[i] = x;
            h->f[i] = 1e5 * (2.0 * unit(&b) - 1.0);
        }
    }
    if (lf_history_difference(h, &err) != LF_OK) {
        fuzz_check_error(&err, err.status);
        goto done;
    }
    F = malloc(n * sizeof *F);
    F2 = malloc(n * sizeof *F2);
    z = malloc(n * sizeof *z);
    dF = malloc(n * m->np * sizeof *dF);
    if (!F || !F2 || !z || !dF)
        goto done;
    lf_error_clear(&err);
    rc = lf_replay(m, p, h, F, z, &err);
    if (rc != LF_OK) {
        fuzz_check_error(&err, rc);
        goto done;
    }
    for (i = 0; i < n; i++)
        FUZZ_ASSERT(isfinite(F[i]) && isfinite(z[i]));
    /* deterministic: the same forces again */
    FUZZ_ASSERT(lf_replay(m, p, h, F2, NULL, &err) == LF_OK);
    FUZZ_ASSERT(memcmp(F, F2, n * sizeof *F) == 0);
    /* the SSR of the library equals the one of the forces */
    rc = lf_replay_ssr(m, p, h, &ssr, &used, &err);
    if (rc == LF_OK) {
        double s = 0.0;
        for (i = 0; i < n; i++)
            s += (h->f[i] - F[i]) * (h->f[i] - F[i]);
        FUZZ_ASSERT(used == n);
        if (isfinite(s))
            FUZZ_ASSERT(fabs(ssr - s) <= 1e-9 * fmax(s, ssr) + 1e-300);
    } else
        fuzz_check_error(&err, rc);
    /* plain LuGre: the Jacobian's forces are the replay's */
    if (m->n_effects == 0 && lf_replay_jacobian(m, p, h, F2, dF, &err) == LF_OK) {
        double fmax_ = 0.0;
        for (i = 0; i < n; i++)
            fmax_ = fmax(fmax_, fabs(F[i]));
        for (i = 0; i < n; i++)
            FUZZ_ASSERT(fabs(F2[i] - F[i]) <= 1e-9 * fmax_ + 1e-300);
    }
done:
    free(F);
    free(F2);
    free(z);
    free(dF);
    lf_history_free(h);
    lf_model_free(m);
    return 0;
}
