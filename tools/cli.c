/* lugrefit — the commands library (liblugrefit-cli): the dispatch from the
 * launcher (lugrefit.c) to cmd_NAME.  Every subcommand and liblugrefit
 * itself are loaded with this library, only when a command runs; the
 * launcher alone answers --help and --version. */
#include <errno.h>
#include <malloc.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "common.h"
#include "lugrefit/atomic.h"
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

/* A command's output is only delivered once stdout has taken it: a full
 * disk or a closed device behind stdout is an output that could not be
 * created (73), not a success. */
static int finish_stdout(int rc)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "lugrefit: cannot write to standard output: %s\n", strerror(errno));
        return rc != 0 ? rc : LF_ECANTCREAT;
    }
    return rc;
}

/* An interrupted run removes its temporary output files, then dies of the
 * same signal (so the caller sees how it ended). */
static void on_fatal_signal(int sig)
{
    lf_atomic_cleanup_signal();
    signal(sig, SIG_DFL);
    raise(sig);
}

static void catch_fatal_signals(void)
{
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE, SIGXFSZ, SIGALRM};
    struct sigaction sa;
    size_t k;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_fatal_signal;
    sigemptyset(&sa.sa_mask);
    for (k = 0; k < sizeof sigs / sizeof *sigs; k++) {
        struct sigaction old;
        /* a signal ignored by the caller (nohup, a pipeline) stays ignored */
        if (sigaction(sigs[k], NULL, &old) == 0 && old.sa_handler == SIG_IGN)
            continue;
        sigaction(sigs[k], &sa, NULL);
    }
}

static int dispatch(int argc, char **argv)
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
    {
        char name[256];
        fprintf(stderr, "lugrefit: unknown command '%s' (run 'lugrefit --help' for the list)\n",
                lf_text_escape(name, sizeof name, argc > 1 ? argv[1] : ""));
    }
    return LF_EUSAGE;
}

static int run(int argc, char **argv)
{
    catch_fatal_signals();
    return finish_stdout(dispatch(argc, argv));
}

__attribute__((visibility("default"))) const lf_cli_entry lugrefit_cli_entry = {
    LF_CLI_ABI, LUGREFIT_VERSION, run};
