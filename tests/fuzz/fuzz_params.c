/* libFuzzer harness: the parameter reader (lib/io/params.c) on arbitrary
 * text, with the write -> read fixed point: a set that is read must be
 * written, the written text read again to the same set (every value bit for
 * bit, the counts, the provenance), and written again to the same text. */
#include <math.h>

#include "fuzz.h"
#include "lugrefit/params.h"

static int same_double(double a, double b)
{
    return (isnan(a) && isnan(b)) || memcmp(&a, &b, sizeof a) == 0;
}

static void same_set(const lf_paramset *a, const lf_paramset *b)
{
    size_t j;
    FUZZ_ASSERT(strcmp(a->model->name, b->model->name) == 0);
    FUZZ_ASSERT(a->model->np == b->model->np);
    for (j = 0; j < a->model->np; j++) {
        FUZZ_ASSERT(same_double(a->value[j], b->value[j]));
        FUZZ_ASSERT(same_double(a->stderr_[j], b->stderr_[j]) ||
                    (!isfinite(a->stderr_[j]) && isnan(b->stderr_[j])));
        FUZZ_ASSERT(a->identifiable[j] == b->identifiable[j]);
        FUZZ_ASSERT(a->fixed[j] == b->fixed[j]);
    }
    FUZZ_ASSERT(a->fit.present == b->fit.present);
    if (a->fit.present) {
        FUZZ_ASSERT(a->fit.n == b->fit.n && a->fit.evaluations == b->fit.evaluations);
        FUZZ_ASSERT(strcmp(a->fit.method, b->fit.method) == 0);
    }
    FUZZ_ASSERT(a->ndata == b->ndata);
    for (j = 0; j < a->ndata; j++) {
        FUZZ_ASSERT(strcmp(a->data[j].path, b->data[j].path) == 0);
        FUZZ_ASSERT(strcmp(a->data[j].sha256, b->data[j].sha256) == 0);
        FUZZ_ASSERT(a->data[j].samples == b->data[j].samples);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1), *t1 = NULL, *t2 = NULL;
    lf_paramset *a = NULL, *b = NULL;
    lf_error err;
    if (!text)
        return 0;
    memcpy(text, data, size);
    text[size] = '\0';
    lf_error_clear(&err);
    a = lf_paramset_parse(text, "fuzz.json", &err);
    if (!a) {
        fuzz_check_error(&err, err.status);
        goto done;
    }
    t1 = lf_paramset_dump(a, &err);
    FUZZ_ASSERT(t1 != NULL); /* what was read can be written */
    b = lf_paramset_parse(t1, "fuzz-written.json", &err);
    if (!b)
        fprintf(stderr, "the written set does not read back: %s\n", err.msg);
    FUZZ_ASSERT(b != NULL);
    same_set(a, b);
    t2 = lf_paramset_dump(b, &err);
    FUZZ_ASSERT(t2 != NULL && strcmp(t1, t2) == 0);
done:
    lf_paramset_free(a);
    lf_paramset_free(b);
    free(t1);
    free(t2);
    free(text);
    return 0;
}
