/* lugrefit — loading PLplot's table (report/pl.h). */
#include "report/pl.h"

const void *rp_pl_table;

int rp_plplot_load(lf_error *err)
{
    return lf_module_load("plplot", sizeof(lf_plplot_module), "figures (PLplot)", &rp_pl_table,
                          err);
}
