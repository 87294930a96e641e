/* Shared flag parsing and printing for the lugrefit subcommands.
 * tools/ only parses flags and prints; all computation is in lib/. */
#ifndef LF_TOOLS_COMMON_H
#define LF_TOOLS_COMMON_H

#include <stddef.h>
#include <stdio.h>

#include "lugrefit/csv.h"
#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/params.h"
#include "lugrefit/status.h"
#include "lugrefit/units.h"

/* Each subcommand: argv[0] is the subcommand name; returns the exit code. */
int cmd_synth(int argc, char **argv);
int cmd_replay(int argc, char **argv);
int cmd_surface(int argc, char **argv);
int cmd_bench(int argc, char **argv);
int cmd_tour(int argc, char **argv);
int cmd_fit(int argc, char **argv);
int cmd_compare(int argc, char **argv);
int cmd_diagnose(int argc, char **argv);
int cmd_effects(int argc, char **argv);
/* issue 10: the device commands */
int cmd_scale(int argc, char **argv);
int cmd_loops(int argc, char **argv);
int cmd_export(int argc, char **argv);
/* issue 11: the building simulation */
int cmd_building(int argc, char **argv);

/* Prints "lugrefit: MESSAGE" to stderr (control characters escaped) and
 * returns the status (exit code). */
int tool_fail(const lf_error *err);


/* Prints "lugrefit: fmt..." plus a hint to run --help; returns LF_EUSAGE. */
int tool_usage_error(const char *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Flag matching.  Accepts "--name VALUE" and "--name=VALUE".
 * Returns 1 and sets *value (and advances *i) when argv[*i] is that flag,
 * 0 when it is another flag, -1 when the value is missing (an error message
 * has been printed; return LF_EUSAGE). */
int tool_flag_value(int argc, char **argv, int *i, const char *name,
                    const char **value);

/* 1 when argv[i] is exactly the boolean flag `name`. */
int tool_flag(char **argv, int i, const char *name);

/* 1 when argv[i] is -h or --help. */
int tool_is_help(const char *arg);

/* The data-reading flags every command that reads data takes (README "Test data (CSV)"). */
typedef struct tool_data_flags {
    const char *window;     /* "T0:T1" seconds */
    const char *max_stroke; /* "0.2in" */
    const char *smooth;     /* "SECONDS" or "auto" */
    const char *velocity;   /* "difference" (default) or "measured" */
    const char *units;      /* "time=s,stroke=in,force=kip" */
    const char *between;    /* --between smooth|linear (NULL: smooth) */
    int quiet;              /* --quiet: no notes on stderr */
    int lean;               /* not a flag: the command asks for a lean history
                               (no v array; replay only, see history.h) */
} tool_data_flags;

/* Consumes one of --window --max-stroke --smooth --velocity --units
 * --between --quiet at argv[*i].  Same return convention as
 * tool_flag_value. */
int tool_data_flag(int argc, char **argv, int *i, tool_data_flags *df);

/* The help text block describing the data flags (for --help). */
extern const char tool_data_flags_help[];

/* Reads a CSV and applies the data flags in the order README "Test data (CSV)" gives (window, velocity
 * choice, smoothing, max-stroke, between-sample model).  Prints a one-line note on stderr naming
 * the columns used (unless quiet).  require_force: the command needs the
 * force column.  Returns LF_OK and *out, or an error status (err filled). */
int tool_load_history(const char *path, const tool_data_flags *df,
                      int require_force, lf_history **out, lf_error *err);

/* 1 when stderr is a terminal (progress bars are drawn only then). */
int tool_stderr_is_tty(void);

/* Progress callback for long library work: draws a bar on stderr when it
 * is a terminal and the work has run longer than one second.  ctx must
 * point to a tool_progress initialised with tool_progress_init. */
typedef struct tool_progress {
    double start;     /* monotonic seconds */
    int enabled;      /* stderr is a tty */
    int drawn;        /* something was drawn (needs a final newline) */
    const char *label;
} tool_progress;
void tool_progress_init(tool_progress *p, const char *label);
int tool_progress_cb(void *ctx, size_t done, size_t total);
void tool_progress_end(tool_progress *p);

/* The program's effect registry: the built-in catalogue plus the plugins
 * given with --plugin FILE.so anywhere on the command line (main loads
 * them before the subcommand runs).  Never NULL after tool_registry_init. */
struct lf_registry;
struct lf_registry *tool_registry(void);
/* Creates the registry and loads every "--plugin FILE" of argv, removing
 * those arguments; returns LF_OK or an exit code (message printed). */
int tool_registry_init(int *argc, char **argv);
void tool_registry_free(void);
/* lf_model_alloc_with / lf_paramset_read_with against tool_registry(). */
lf_model *tool_model_alloc(const char *spec, lf_error *err);
lf_paramset *tool_params_read(const char *path, lf_error *err);
/* Reads a parameter file and, when model is non-NULL, converts it to that
 * model by parameter name (effects the file lacks start at their null
 * values; a note says so unless quiet). */
lf_paramset *tool_params_for_model(const char *path, const char *model, int quiet,
                                   lf_error *err);

/* 1 when a and b name the same existing file (an output must never replace
 * one of its command's inputs, README "Commands"); 0 otherwise or if either is
 * NULL.  (An output over an input is refused by lf_atomic itself once the
 * input is protected: tool_output_check.) */
int tool_same_file(const char *a, const char *b);

/* The inputs of the device commands, read as the other inputs are: each
 * path is protected first (lf_atomic_protect: no output of this run may
 * replace it), then read (device files with the tools' registry). */
struct lf_device;
struct lf_ground;
struct lf_structure;
struct lf_device *tool_device_read(const char *path, lf_error *err);
struct lf_ground *tool_ground_read(const char *path, lf_error *err);
struct lf_structure *tool_structure_read(const char *path, lf_error *err);

/* Checks before a long run that output path (NULL: nothing) would be
 * accepted (lf_atomic_check: not an input of this command, not a
 * directory, a FIFO with a reader ...).  LF_OK, or prints the reason and
 * returns LF_ECANTCREAT (73).  Protect the inputs first. */
int tool_output_check(const char *path);

/* s escaped for a line of text (lf_text_escape: no control characters, no
 * bytes that are not UTF-8), for the paths and names a report prints.  The
 * text lives until the fourth next call. */
const char *tool_esc(const char *s);
/* Consumes every "--threads N" / "--threads=N" / "--threads auto" of argv
 * (anywhere on the command line, for any command) and sets the library's
 * threads (lugrefit/threads.h); returns LF_OK or LF_EUSAGE (message
 * printed). */
int tool_threads_init(int *argc, char **argv);

/* MPI (tools/parallel.c).  Under mpirun (an Open MPI, PMI or PMIx
 * environment with more than one rank) tool_mpi_init loads the MPI module
 * (tools/mpi/lugrefit_mpi.h) and initialises MPI; ranks other than 0 then
 * print nothing (their stdout and stderr go to /dev/null).  Returns LF_OK,
 * an exit code, or -1 for a rank that should stop at once (no MPI module:
 * rank 0 works alone).  tool_mpi() is NULL outside MPI; tool_rank() 0 and
 * tool_ranks() 1 then. */
struct lugrefit_mpi_ops;
int tool_mpi_init(int *argc, char ***argv);
const struct lugrefit_mpi_ops *tool_mpi(void);
int tool_rank(void);
int tool_ranks(void);
void tool_mpi_finalize(void);
void tool_mpi_abort(int code);
/* 1 for the commands that split their work across MPI ranks (surface, fit
 * --batch); the others run on rank 0 alone. */
int tool_mpi_aware(const char *cmd, int argc, char **argv);

/* fit --batch DIR -o OUTDIR (tools/cmd_fit_batch.c): every test of dir fitted
 * with model m and options fo (its start, progress and report fields are not
 * used), diagnosed unless diagnose == 0, the summary printed (JSON when json);
 * returns the exit code. */
struct lf_fit_options;
int tool_fit_batch(const char *dir, const char *outdir, const lf_model *m,
                   const struct lf_fit_options *fo, const tool_data_flags *df, int json,
                   int restart, int diagnose);

/* The path of a shipped file of fits/ (e.g. "thesis-table2-mfd200.json"):
 * ./fits, then the source tree's, then the installed copy; the first that
 * is readable, else "fits/FILE" (whose reading then reports it missing).
 * Written into buf (cap bytes); returns buf. */
const char *tool_shipped_fit(const char *file, char *buf, size_t cap);

/* mkdir -p: creates path and its missing parents (0777 & umask).  0 on
 * success, -1 with errno set. */
int tool_mkdir_p(const char *path);

#endif
