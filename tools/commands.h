/* lugrefit — the list of subcommands: name and one-line summary.
 *
 * Shared by the launcher (lugrefit.c: the usage text, which needs no
 * library at all) and the commands library (cli.c: the dispatch to
 * cmd_NAME, declared in common.h).  A new subcommand is one line here and
 * its cmd_NAME. */
#ifndef LF_TOOLS_COMMANDS_H
#define LF_TOOLS_COMMANDS_H

/* X(name, summary), in the order `lugrefit --help` lists them */
#define LF_COMMANDS(X)                                                                           \
    X(synth, "make a synthetic test history (stroke program + model force + noise)")             \
    X(replay, "model force for a measured stroke, beside the measured force")                   \
    X(fit, "identify the parameters (grid + Ceres/NLopt), with uncertainty")                   \
    X(surface, "sum of squared residuals over a 1-D or 2-D parameter grid")                    \
    X(compare, "parameter sets side by side: rms, noise ratio, AIC/BIC, regimes")              \
    X(diagnose, "where and why the model fails; which effect is missing")                      \
    X(effects, "the effects catalogue: each effect's equations and parameters")                \
    X(scale, "scale a fitted friction element to a device (the 200 kN MFD)")                   \
    X(loops, "force-displacement and force-velocity loops of a device under a sine")           \
    X(export, "a parameter set for simulators: FMU, OpenSees, MATLAB, C, SSP, ...")            \
    X(building, "the thesis's building under an earthquake: MFD, MR damper, control")          \
    X(bench, "speed figures on a synthetic 12,000-sample history")                             \
    X(tour, "the main job on the shipped default data")

/* The commands library's entry (cli.c), found by the launcher with dlsym
 * under the name lugrefit_cli_entry.  run: argv[1] is a command of the
 * list; returns the exit code.  abi and version are checked first. */
#define LF_CLI_ABI 1u
typedef struct lf_cli_entry {
    unsigned abi;        /* LF_CLI_ABI */
    const char *version; /* the project version the library was built as */
    int (*run)(int argc, char **argv);
} lf_cli_entry;

#endif
