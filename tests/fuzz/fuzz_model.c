/* libFuzzer harness: model strings (--model, the "model" of a parameter
 * file), --units specifications, quantities with units ("0.2in") and the
 * message escaper, on arbitrary text.  Invariants: a model parsed has its
 * base parameters first and accepts its own typical values; failures are
 * clean one-line messages; escaped text is clean and fits its buffer. */
#include <math.h>

#include "fuzz.h"
#include "lugrefit/csv.h"
#include "lugrefit/effect.h"
#include "lugrefit/model.h"
#include "lugrefit/units.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static lf_registry *reg;
    char *text, buf[64];
    lf_error err;
    lf_model *m;
    lf_csv_options opt;
    char *store = NULL;
    double q;
    int has, d;
    size_t cap;
    if (size > 4096)
        return 0;
    if (!reg && !(reg = lf_registry_alloc(NULL)))
        abort();
    text = malloc(size + 1);
    if (!text)
        return 0;
    memcpy(text, data, size);
    text[size] = '\0';

    lf_error_clear(&err);
    m = lf_model_alloc_with(reg, text, &err);
    if (m) {
        double p[LF_MODEL_MAX_PARAMS];
        FUZZ_ASSERT(m->np >= LF_P_NBASE && m->np <= LF_MODEL_MAX_PARAMS);
        FUZZ_ASSERT(strcmp(m->param[0].name, "sigma0") == 0);
        FUZZ_ASSERT(strncmp(m->name, "lugre", 5) == 0);
        lf_model_typical(m, p);
        FUZZ_ASSERT(lf_model_check(m, p, &err) == LF_OK);
        lf_model_free(m);
    } else
        fuzz_check_error(&err, err.status);

    lf_csv_default_options(&opt);
    lf_error_clear(&err);
    if (lf_csv_parse_units_flag(text, &opt, &store, &err) == LF_OK)
        free(store);
    else
        fuzz_check_error(&err, LF_EUSAGE);

    for (d = LF_DIM_NONE; d <= LF_DIM_VELOCITY; d++)
        if (lf_quantity_parse(text, (lf_dimension)d, &q, &has) == 0)
            FUZZ_ASSERT(isfinite(q));

    /* the escaper, at every small buffer size */
    for (cap = 1; cap <= sizeof buf; cap += 7) {
        lf_text_escape_n(buf, cap, text, size);
        FUZZ_ASSERT(strlen(buf) < cap);
        FUZZ_ASSERT(lf_text_is_clean(buf, strlen(buf)));
    }
    free(text);
    return 0;
}
