/* lugrefit — the module lugrefit-plplot.so: the PLplot entry points the
 * figures draw with, as a table (report/pl.h, core/module.h). */
#define LF_PLPLOT_MODULE
#include "report/pl.h"

/* The module's one exported object (core/module.h). */
LF_MODULE_EXPORT const lf_plplot_module lf_module_table = {
    LF_MODULE_HEAD("plplot", lf_plplot_module),
#define LF_PL_ENTRY_(m, f) f,
    LF_PL_FUNCS(LF_PL_ENTRY_)
#undef LF_PL_ENTRY_
};
