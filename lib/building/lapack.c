/* lugrefit — loading LAPACKE's table (building/lapack.h). */
#include "building/lapack.h"

const void *lfb_lapack_table;

int lfb_lapack_load(lf_error *err)
{
    return lf_module_load("lapack", sizeof(lf_lapack_module),
                          "the building's linear algebra (LAPACK)", &lfb_lapack_table, err);
}
