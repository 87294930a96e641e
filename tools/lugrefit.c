/* lugrefit — the command-line program: git-style subcommand dispatch.
 *
 * This executable is a launcher that links libc alone: the usage text,
 * --help and --version need nothing else, and cost a process start.  Every
 * subcommand lives in the commands library liblugrefit-cli (cli.c, with
 * liblugrefit and what it maps), which is loaded (dlopen) only when a
 * command runs — found like any library of the executable, through its
 * RUNPATH ($ORIGIN/../LIBDIR when installed) — and checked against this
 * launcher's version. */
#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"

#ifndef LUGREFIT_VERSION
#define LUGREFIT_VERSION "0.0.0"
#endif
#ifndef LF_CLI_SONAME
#define LF_CLI_SONAME "liblugrefit-cli.so.0"
#endif

/* the program's exit codes (SPEC §1; lugrefit/status.h) */
enum { EXIT_USAGE = 64, EXIT_INTERNAL = 70 };

static const struct {
    const char *name, *summary;
} commands[] = {
#define LF_LAUNCHER_COMMAND_(name, summary) {#name, summary},
    LF_COMMANDS(LF_LAUNCHER_COMMAND_)
#undef LF_LAUNCHER_COMMAND_
};

static void usage(FILE *fp)
{
    size_t i;
    fprintf(fp,
            "usage: lugrefit COMMAND [ARGS...]\n"
            "       lugrefit COMMAND --help\n"
            "       lugrefit --version\n\n"
            "Identifies LuGre friction-model parameters from damper test data\n"
            "(time, stroke, force CSV exports) and replays the model.\n\n"
            "commands:\n");
    for (i = 0; i < sizeof commands / sizeof *commands; i++)
        fprintf(fp, "  %-9s %s\n", commands[i].name, commands[i].summary);
    fprintf(fp, "\nUnits: data files carry their units in the header (\"stroke [in]\");\n"
                "everything inside lugrefit and every parameter file is SI.\n"
                "Exit codes: 0 ok, 64 usage, 65 bad data, 66 missing input,\n"
                "70 internal/solver failure, 73 output cannot be created.\n");
}

static int is_help(const char *a) { return strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0; }

static int is_command(const char *a)
{
    size_t i;
    for (i = 0; i < sizeof commands / sizeof *commands; i++)
        if (strcmp(a, commands[i].name) == 0)
            return 1;
    return 0;
}

/* Loads the commands library and runs argv[1]. */
static int run(int argc, char **argv)
{
    const lf_cli_entry *e;
    void *h = dlopen(LF_CLI_SONAME, RTLD_LAZY | RTLD_GLOBAL); /* GLOBAL: plugins bind to it */
    if (!h) {
        const char *why = dlerror();
        fprintf(stderr, "lugrefit: cannot load the commands library %s (%s); reinstall lugrefit\n",
                LF_CLI_SONAME, why ? why : "no reason given");
        return EXIT_INTERNAL;
    }
    e = (const lf_cli_entry *)dlsym(h, "lugrefit_cli_entry");
    if (!e || e->abi != LF_CLI_ABI || !e->version || strcmp(e->version, LUGREFIT_VERSION) != 0) {
        fprintf(stderr,
                "lugrefit: the commands library %s does not match this program (%s %s, ABI %u; "
                "program %s, ABI %u); reinstall lugrefit\n",
                LF_CLI_SONAME, e ? "library" : "no entry", e && e->version ? e->version : "?",
                e ? e->abi : 0u, LUGREFIT_VERSION, LF_CLI_ABI);
        return EXIT_INTERNAL;
    }
    return e->run(argc, argv);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    if (strcmp(argv[1], "--version") == 0 || strcmp(argv[1], "version") == 0) {
        printf("lugrefit %s\n", LUGREFIT_VERSION);
        return 0;
    }
    if (is_help(argv[1]) || strcmp(argv[1], "help") == 0) {
        if (argc > 2 && strcmp(argv[1], "help") == 0 && is_command(argv[2])) {
            char help[] = "--help";
            char *sub[] = {argv[0], argv[2], help, NULL};
            return run(3, sub);
        }
        usage(stdout);
        return 0;
    }
    if (is_command(argv[1]))
        return run(argc, argv);
    fprintf(stderr, "lugrefit: unknown command '%s' (run 'lugrefit --help' for the list)\n",
            argv[1]);
    return EXIT_USAGE;
}
