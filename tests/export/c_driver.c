/* Runs a `lugrefit export --format c` header on a shipped test and compares
 * with `lugrefit replay`: both the record replay (NAME_replay) and the
 * simulator's form (NAME_step with rejected trials), to 1e-9 of the peak.
 * usage: c_driver DATA.csv REPLAY.csv   (built with -DEXPORT_NAME=NAME,
 * -DEXPORT_HEADER='"NAME.h"' -DNAME_IMPLEMENTATION) */
#include "drvutil.h"

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define FN(x) CAT(EXPORT_NAME, x)

#include EXPORT_HEADER

int main(int argc, char **argv)
{
    drv_data d;
    double *F, *G, e1, e2;
    size_t i;
    FN(_state) s;
    if (argc != 3 || drv_read(argv[1], argv[2], &d) != 0) {
        fprintf(stderr, "c_driver: cannot read the data\n");
        return 2;
    }
    F = (double *)malloc(d.n * sizeof(double));
    G = (double *)malloc(d.n * sizeof(double));
    if (FN(_replay)(d.t, d.x, d.n, F) != 0)
        return 2;
    FN(_init)(&s, d.x[0]);
    G[0] = F[0];
    for (i = 1; i < d.n; i++) {
        FN(_state) trial = s; /* a trial that is thrown away */
        FN(_step)(&trial, 3e-4, d.t[i] - d.t[i - 1]);
        G[i] = FN(_step)(&s, d.x[i] - d.x[i - 1], d.t[i] - d.t[i - 1]);
    }
    e1 = drv_error(&d, F);
    e2 = drv_error(&d, G);
    printf("C export: max |F - replay| / peak = %.3g (NAME_replay), %.3g (NAME_step), %zu samples\n",
           e1, e2, d.n);
    free(F);
    free(G);
    drv_free(&d);
    return e1 <= 1e-9 && e2 <= 1e-9 ? 0 : 1;
}
