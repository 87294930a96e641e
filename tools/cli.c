/* lugrefit — the commands library (liblugrefit-cli): the dispatch from the
 * launcher (lugrefit.c) to cmd_NAME.  Every subcommand and liblugrefit
 * itself are loaded with this library, only when a command runs; the
 * launcher alone answers --help and --version. */
#include <malloc.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "common.h"
#include "lugrefit/status.h"

#ifndef LUGREFIT_VERSION
#define LUGREFIT_VERSION "0.0.0"
#endif

typedef struct {
    const char *name;
    int (*fn)(int, char **);
} command;

static const command commands[] = {
#define LF_CLI_COMMAND_(name, summary) {#name, cmd_##name},
    LF_COMMANDS(LF_CLI_COMMAND_)
#undef LF_CLI_COMMAND_
};

static int run(int argc, char **argv)
{
    size_t i;
    /* Fits allocate and free buffers of a few MB per solver iteration; kept
     * on the heap instead of fresh mmaps, they are not zero-filled by the
     * kernel page by page each time. */
    mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
    for (i = 0; argc > 1 && i < sizeof commands / sizeof *commands; i++)
        if (strcmp(argv[1], commands[i].name) == 0) {
            int rc = tool_registry_init(&argc, argv);
            if (rc == LF_OK)
                rc = commands[i].fn(argc - 1, argv + 1);
            tool_registry_free();
            return rc;
        }
    fprintf(stderr, "lugrefit: unknown command '%s' (run 'lugrefit --help' for the list)\n",
            argc > 1 ? argv[1] : "");
    return LF_EUSAGE;
}

__attribute__((visibility("default"))) const lf_cli_entry lugrefit_cli_entry = {
    LF_CLI_ABI, LUGREFIT_VERSION, run};
