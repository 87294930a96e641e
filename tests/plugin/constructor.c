/* A plugin whose constructor leaves a mark: the file named by the
 * environment variable LF_PLUGIN_MARKER.  tests/cli/plugin.sh uses it to
 * see when a plugin's code runs (it must not for --help). */
#include <stdio.h>
#include <stdlib.h>

#include "lugrefit/effect.h"

__attribute__((constructor)) static void leave_mark(void)
{
    const char *path = getenv("LF_PLUGIN_MARKER");
    FILE *fp = path ? fopen(path, "w") : NULL;
    if (fp)
        fclose(fp);
}

int lugrefit_plugin_register(lf_registry *reg, lf_error *err);

int lugrefit_plugin_register(lf_registry *reg, lf_error *err)
{
    (void)reg;
    (void)err;
    return LF_OK; /* registers nothing */
}
