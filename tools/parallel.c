/* lugrefit — the program's parallel set-up: --threads N on any command
 * line (flags only; the work is the library's, see lugrefit/threads.h). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/threads.h"

int tool_threads_init(int *argc, char **argv)
{
    int i, j = 1;
    for (i = 1; i < *argc; i++) {
        const char *val = NULL;
        if (strcmp(argv[i], "--threads") == 0) {
            if (i + 1 >= *argc) {
                fprintf(stderr, "lugrefit: --threads needs a number of threads (e.g. --threads "
                                "2), or 'auto'\n");
                return LF_EUSAGE;
            }
            val = argv[++i];
        } else if (strncmp(argv[i], "--threads=", 10) == 0) {
            val = argv[i] + 10;
        }
        if (val) {
            char *end;
            long n;
            if (strcmp(val, "auto") == 0) {
                lf_threads_set(lf_threads_available());
                continue;
            }
            errno = 0;
            n = strtol(val, &end, 10);
            if (*val == '\0' || *end || errno || n < 1 || n > 4096) {
                fprintf(stderr, "lugrefit: --threads '%s': expected a whole number of threads "
                                "from 1 to 4096, or 'auto'\n",
                        val);
                return LF_EUSAGE;
            }
            lf_threads_set((int)n);
            continue;
        }
        argv[j++] = argv[i];
    }
    argv[j] = NULL;
    *argc = j;
    return LF_OK;
}

/* ---- MPI: the module, loaded under mpirun ------------------------------ */

#include <dlfcn.h>
#include <limits.h>
#include <unistd.h>

#include "mpi/lugrefit_mpi.h"

static const lugrefit_mpi_ops *the_mpi;
static int the_rank, the_size = 1;

/* The launcher's rank and size from the environment (Open MPI, PMI, PMIx):
 * 1 when a count was found. */
static int launcher_env(int *rank, int *size)
{
    static const char *sizes[] = {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", NULL};
    static const char *ranks[] = {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK", NULL};
    int k;
    *rank = 0;
    *size = 1;
    for (k = 0; sizes[k]; k++) {
        const char *s = getenv(sizes[k]), *r = getenv(ranks[k]);
        if (s && *s) {
            *size = atoi(s);
            *rank = r ? atoi(r) : 0;
            return 1;
        }
    }
    if (getenv("PMIX_RANK")) {
        *rank = atoi(getenv("PMIX_RANK"));
        *size = 2; /* some rank count beyond one; the module tells */
        return 1;
    }
    return 0;
}

static void *load_module(char *why, size_t size)
{
    char exe[PATH_MAX], path[PATH_MAX + 64];
    static const char *rel[] = {"/../lib/lugrefit_mpi.so", "/../lib/lugrefit/lugrefit_mpi.so",
                                "/../lib64/lugrefit/lugrefit_mpi.so", NULL};
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    void *h = NULL;
    int k;
    why[0] = '\0';
    if (n > 0) {
        char *slash;
        exe[n] = '\0';
        slash = strrchr(exe, '/');
        if (slash)
            *slash = '\0';
        for (k = 0; rel[k] && !h; k++) {
            snprintf(path, sizeof path, "%s%s", exe, rel[k]);
            if (access(path, R_OK) == 0 && !(h = dlopen(path, RTLD_NOW | RTLD_GLOBAL)))
                snprintf(why, size, "%s", dlerror());
        }
    }
    if (!h && !why[0])
        snprintf(why, size, "this build of lugrefit has no MPI module (lugrefit_mpi.so: CMake "
                            "found no MPI when it was configured)");
    return h;
}

int tool_mpi_init(int *argc, char ***argv)
{
    int rank, size;
    char why[512], msg[256];
    void *h;
    lugrefit_mpi_init_fn init;
    if (!launcher_env(&rank, &size) || size <= 1)
        return LF_OK;
    h = load_module(why, sizeof why);
    init = h ? (lugrefit_mpi_init_fn)dlsym(h, LUGREFIT_MPI_ENTRY) : NULL;
    if (!init) {
        /* no MPI here: the first rank does the whole job, alone */
        if (rank != 0)
            return -1;
        fprintf(stderr, "lugrefit: running under mpirun, but %s: rank 0 does all the work and "
                        "the other ranks stop\n",
                h ? "the MPI module has no entry point" : why);
        return LF_OK;
    }
    the_mpi = init(argc, argv, msg, sizeof msg);
    if (!the_mpi || the_mpi->abi != LUGREFIT_MPI_ABI) {
        fprintf(stderr, "lugrefit: MPI: %s\n", the_mpi ? "the MPI module is of another version"
                                                        : msg);
        the_mpi = NULL;
        return LF_EINTERNAL;
    }
    the_rank = the_mpi->rank;
    the_size = the_mpi->size;
    if (the_rank != 0) {
        /* one voice: rank 0 prints, the others' results travel to it */
        if (!freopen("/dev/null", "w", stdout) || !freopen("/dev/null", "w", stderr))
            return LF_EINTERNAL;
    }
    return LF_OK;
}

const lugrefit_mpi_ops *tool_mpi(void) { return the_mpi; }
int tool_rank(void) { return the_rank; }
int tool_ranks(void) { return the_size; }

void tool_mpi_finalize(void)
{
    if (the_mpi)
        the_mpi->finalize();
    the_mpi = NULL;
}

void tool_mpi_abort(int code)
{
    if (the_mpi)
        the_mpi->abort(code);
}

int tool_mpi_aware(const char *cmd, int argc, char **argv)
{
    int i;
    if (strcmp(cmd, "surface") == 0)
        return 1;
    if (strcmp(cmd, "fit") == 0)
        for (i = 2; i < argc; i++)
            if (strcmp(argv[i], "--batch") == 0 || strncmp(argv[i], "--batch=", 8) == 0)
                return 1;
    return 0;
}
