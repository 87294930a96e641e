/* libFuzzer harness: the ground-motion readers (lib/io/ground.c: PEER .AT2
 * and two-column CSV) on arbitrary bytes.  The input is a file (a memfd),
 * whole; its length picks the reader (size % 3: the AT2 one, the CSV one,
 * or lf_ground_read's own choice), so that corpus files keep their
 * meaning.  Invariants: a record read has n >= 2
 * samples, t[0] = 0, time strictly increasing, every value finite, pga the
 * largest |a|, a uniform dt when one is reported, a clean one-line
 * description; resampling it gives finite step means; a failure has a
 * status of SPEC §1 and a clean one-line message. */
#define _GNU_SOURCE
#include <math.h>
#include <sys/mman.h>
#include <unistd.h>

#include "fuzz.h"
#include "lugrefit/ground.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    lf_error err;
    lf_ground *g;
    double peak = 0.0, out[64], h;
    size_t i;
    int which = (int)(size % 3);
    const char *path = fuzz_file(data, size);
    lf_error_clear(&err);
    g = which == 0 ? lf_ground_read_at2(path, &err)
        : which == 1 ? lf_ground_read_csv(path, &err)
                     : lf_ground_read(path, &err);
    if (!g) {
        fuzz_check_error(&err, err.status);
        FUZZ_ASSERT(err.status == LF_EDATA || err.status == LF_ENOINPUT ||
                    err.status == LF_EINTERNAL);
        return 0;
    }
    FUZZ_ASSERT(g->n >= 2 && g->t && g->a);
    FUZZ_ASSERT(g->t[0] == 0.0);
    for (i = 0; i < g->n; i++) {
        FUZZ_ASSERT(isfinite(g->t[i]) && isfinite(g->a[i]));
        FUZZ_ASSERT(i == 0 || g->t[i] > g->t[i - 1]);
        if (fabs(g->a[i]) > peak)
            peak = fabs(g->a[i]);
    }
    FUZZ_ASSERT(g->pga == peak);
    FUZZ_ASSERT(g->dt >= 0.0 && isfinite(g->dt));
    FUZZ_ASSERT(lf_text_is_clean(g->description, strlen(g->description)));
    FUZZ_ASSERT(lf_ground_duration(g) == g->t[g->n - 1]);
    /* the step means over the record (and one step past its end) lie within
     * the record's range (where steps are normal numbers: subnormal ones
     * carry too few bits for a relative bound) */
    h = lf_ground_duration(g) / 63.0;
    if (h > 1e-290 && isfinite(h)) {
        FUZZ_ASSERT(lf_ground_resample(g, h, 64, out, &err) == LF_OK);
        for (i = 0; i < 64; i++)
            FUZZ_ASSERT(isfinite(out[i]) && fabs(out[i]) <= peak * (1.0 + 1e-9) + 1e-300);
    }
    lf_ground_free(g);
    return 0;
}
