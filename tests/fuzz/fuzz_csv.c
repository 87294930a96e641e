/* libFuzzer harness: the CSV reader (lib/io/csv.c) on arbitrary bytes.
 * The input is a file (a memfd, so nothing touches the disk); the first
 * bytes also pick reader options (a small line limit, --units for columns
 * without units, no force column required).  Invariants: a history read has
 * n >= 2 samples, time strictly increasing and every channel finite; a
 * failure has a status of SPEC §1 and a clean one-line message. */
#define _GNU_SOURCE
#include <math.h>
#include <sys/mman.h>
#include <unistd.h>

#include "fuzz.h"
#include "lugrefit/csv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    lf_csv_options opt;
    lf_error err;
    lf_history *h;
    size_t i;
    const char *path = fuzz_file(data, size);
    lf_csv_default_options(&opt);
    if (size > 0 && data[0] == '\x01')
        opt.max_line = 16 + (size > 1 ? data[1] : 0);
    if (size > 2 && data[2] == 'u') {
        opt.time_unit = "ms";
        opt.stroke_unit = "in";
        opt.force_unit = "kip";
        opt.velocity_unit = "in/s";
        opt.voltage_unit = "V";
    }
    if (size > 3 && data[3] == 'n')
        opt.require_force = 0;
    lf_error_clear(&err);
    h = lf_csv_read(path, &opt, &err);
    if (!h) {
        fuzz_check_error(&err, err.status);
        return 0;
    }
    FUZZ_ASSERT(h->n >= 2);
    for (i = 0; i < h->n; i++) {
        FUZZ_ASSERT(isfinite(h->t[i]) && isfinite(h->x[i]) && isfinite(h->v[i]));
        FUZZ_ASSERT(!h->f || isfinite(h->f[i]));
        FUZZ_ASSERT(!h->volt || isfinite(h->volt[i]));
        FUZZ_ASSERT(!h->v_meas || isfinite(h->v_meas[i]));
        FUZZ_ASSERT(i == 0 || h->t[i] > h->t[i - 1]);
    }
    FUZZ_ASSERT(strlen(h->sha256) == 64);
    lf_history_free(h);
    return 0;
}
