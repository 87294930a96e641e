/* lugrefit — the command-line program: git-style subcommand dispatch. */
#include <malloc.h>
#include <stdio.h>
#include <string.h>

#include "common.h"
#include "lugrefit/status.h"

typedef struct {
    const char *name;
    int (*fn)(int, char **);
    const char *summary;
} command;

static const command commands[] = {
    {"synth", cmd_synth, "make a synthetic test history (stroke program + model force + noise)"},
    {"replay", cmd_replay, "model force for a measured stroke, beside the measured force"},
    {"fit", cmd_fit, "identify the parameters (grid + Ceres/NLopt), with uncertainty"},
    {"surface", cmd_surface, "sum of squared residuals over a 1-D or 2-D parameter grid"},
    {"compare", cmd_compare, "parameter sets side by side: rms, noise ratio, AIC/BIC, regimes"},
    {"diagnose", cmd_diagnose, "where and why the model fails; which effect is missing"},
    {"effects", cmd_effects, "the effects catalogue: each effect's equations and parameters"},
    {"scale", cmd_scale, "scale a fitted friction element to a device (the 200 kN MFD)"},
    {"loops", cmd_loops, "force-displacement and force-velocity loops of a device under a sine"},
    {"export", cmd_export, "a parameter set for simulators: FMU, OpenSees, MATLAB, C, SSP, ..."},
    {"building", cmd_building, "the thesis's building under an earthquake: MFD, MR damper, control"},
    {"bench", cmd_bench, "speed figures on a synthetic 12,000-sample history"},
    {"tour", cmd_tour, "the main job on the shipped default data"},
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

int main(int argc, char **argv)
{
    size_t i;
    /* Fits allocate and free buffers of a few MB per solver iteration; kept
     * on the heap instead of fresh mmaps, they are not zero-filled by the
     * kernel page by page each time. */
    mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
    if (argc < 2) {
        usage(stderr);
        return LF_EUSAGE;
    }
    if (strcmp(argv[1], "--version") == 0 || strcmp(argv[1], "version") == 0) {
        printf("lugrefit %s\n", lf_version());
        return 0;
    }
    if (tool_is_help(argv[1]) || strcmp(argv[1], "help") == 0) {
        if (argc > 2 && strcmp(argv[1], "help") == 0) {
            char help[] = "--help";
            char *sub[] = {argv[2], help, NULL};
            for (i = 0; i < sizeof commands / sizeof *commands; i++)
                if (strcmp(argv[2], commands[i].name) == 0)
                    return commands[i].fn(2, sub);
        }
        usage(stdout);
        return 0;
    }
    for (i = 0; i < sizeof commands / sizeof *commands; i++)
        if (strcmp(argv[1], commands[i].name) == 0) {
            int rc = tool_mpi_init(&argc, &argv);
            if (rc < 0)
                return 0; /* under mpirun without MPI: rank 0 works alone */
            if (rc == LF_OK && tool_ranks() > 1 && !tool_mpi_aware(argv[1], argc, argv) &&
                tool_rank() != 0) {
                tool_mpi_finalize(); /* one process is enough for this command */
                return 0;
            }
            if (rc == LF_OK)
                rc = tool_threads_init(&argc, argv);
            if (rc == LF_OK)
                rc = tool_registry_init(&argc, argv);
            if (rc == LF_OK)
                rc = commands[i].fn(argc - 1, argv + 1);
            tool_registry_free();
            tool_mpi_finalize();
            return rc;
        }
    fprintf(stderr, "lugrefit: unknown command '%s' (run 'lugrefit --help' for the list)\n",
            argv[1]);
    return LF_EUSAGE;
}
