/* lugrefit — the module lugrefit-lapack.so: the LAPACKE routines of the
 * building simulation, as a table (building/lapack.h, core/module.h). */
#define LF_LAPACK_MODULE
#include "building/lapack.h"

/* The module's one exported object (core/module.h). */
LF_MODULE_EXPORT const lf_lapack_module lf_module_table = {
    LF_MODULE_HEAD("lapack", lf_lapack_module),
#define LF_LAPACK_ENTRY_(m, f) f,
    LF_LAPACK_FUNCS(LF_LAPACK_ENTRY_)
#undef LF_LAPACK_ENTRY_
};
