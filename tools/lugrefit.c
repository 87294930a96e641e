/* lugrefit — the command-line program: git-style subcommand dispatch.
 *
 * This executable is a launcher that links libc alone: the usage text,
 * --help and --version need nothing else, and cost a process start.  Every
 * subcommand lives in the commands library liblugrefit-cli (cli.c, with
 * liblugrefit and what it maps), which is loaded (dlopen) only when a
 * command runs — found like any library of the executable, through its
 * RUNPATH ($ORIGIN/../LIBDIR when installed) — and checked against this
 * launcher's version. */
#define _GNU_SOURCE /* dlinfo */
#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"

#ifndef LUGREFIT_VERSION
#define LUGREFIT_VERSION "0.0.0"
#endif
#ifndef LF_CLI_SONAME
#define LF_CLI_SONAME "liblugrefit-cli.so.0"
#endif

/* the program's exit codes (SPEC §1; lugrefit/status.h) */
enum { EXIT_USAGE = 64, EXIT_INTERNAL = 70, EXIT_CANTCREAT = 73 };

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

/* Opens the commands library (RTLD_GLOBAL: plugins bind to liblugrefit
 * through it).  By name first, which searches this program's RUNPATH; when
 * dlopen is interposed (AddressSanitizer's, whose own object has no
 * RUNPATH) that fails, and the folders the loader would search for this
 * program (its LD_LIBRARY_PATH, RUNPATH, system folders: RTLD_DI_SERINFO)
 * are tried by full path.  NULL with the first reason in why. */
static void *open_cli(char *why, size_t size)
{
    const int mode = RTLD_LAZY | RTLD_GLOBAL;
    void *h = dlopen(LF_CLI_SONAME, mode), *self;
    const char *e;
    Dl_serinfo sz, *si;
    unsigned i;
    if (h)
        return h;
    e = dlerror();
    snprintf(why, size, "%s", e ? e : "no reason given");
    if (!(self = dlopen(NULL, RTLD_LAZY)) || dlinfo(self, RTLD_DI_SERINFOSIZE, &sz) != 0 ||
        !(si = malloc(sz.dls_size)))
        return NULL;
    if (dlinfo(self, RTLD_DI_SERINFOSIZE, si) == 0 && dlinfo(self, RTLD_DI_SERINFO, si) == 0)
        for (i = 0; !h && i < si->dls_cnt; i++) {
            char path[4096];
            const char *dir = si->dls_serpath[i].dls_name;
            if (dir && *dir && snprintf(path, sizeof path, "%s/%s", dir, LF_CLI_SONAME) <
                                   (int)sizeof path)
                h = dlopen(path, mode);
        }
    free(si);
    return h;
}

/* Loads the commands library and runs argv[1]. */
static int run(int argc, char **argv)
{
    const lf_cli_entry *e;
    char why[1024];
    void *h = open_cli(why, sizeof why);
    if (!h) {
        fprintf(stderr, "lugrefit: cannot load the commands library %s (%s); reinstall lugrefit\n",
                LF_CLI_SONAME, why);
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

/* What the launcher itself printed is only delivered once stdout has taken
 * it: a full disk or a closed device behind stdout is an output that could
 * not be created (73), not a success.  (The commands library does the same
 * for what a command prints.) */
static int finish_stdout(int rc)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "lugrefit: cannot write to standard output: %s\n", strerror(errno));
        return rc != 0 ? rc : EXIT_CANTCREAT;
    }
    return rc;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    if (strcmp(argv[1], "--version") == 0 || strcmp(argv[1], "version") == 0) {
        printf("lugrefit %s\n", LUGREFIT_VERSION);
        return finish_stdout(0);
    }
    if (is_help(argv[1]) || strcmp(argv[1], "help") == 0) {
        if (argc > 2 && strcmp(argv[1], "help") == 0 && is_command(argv[2])) {
            char help[] = "--help";
            char *sub[] = {argv[0], argv[2], help, NULL};
            return run(3, sub);
        }
        usage(stdout);
        return finish_stdout(0);
    }
    /* an unknown command too goes to the commands library, which names it
     * with its control characters escaped (lf_text_escape) */
    return run(argc, argv);
}
