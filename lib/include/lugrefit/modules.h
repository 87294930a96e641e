/* lugrefit — the library's optional parts, loaded on first use.
 *
 * liblugrefit itself maps only libc, libm, GSL's CBLAS, jansson and
 * OpenMP's runtime (GSL and libcsv are linked into it, their symbols kept
 * local).  The heavy dependencies sit in modules, shared objects
 * built and installed with the library in the folder `lugrefit` beside the
 * library's own file (LIBDIR/lugrefit/lugrefit-NAME.so); the library opens a
 * module the first time a function needs it, so a program that does not fit
 * or draw never maps Ceres or PLplot:
 *
 *   "ceres"   Ceres (and glog, gflags, SuiteSparse, LAPACK, libstdc++):
 *             lf_fit with method "auto" or "ceres", lf_fit_profile,
 *             lf_bench_run's fit figure (the diagnosis has its own solver)
 *   "nlopt"   NLopt: lf_fit with method "nlopt:ALGORITHM"
 *   "plplot"  PLplot: every function that writes a PNG figure (report.h,
 *             diagnose.h, device.h, building.h)
 *   "lapack"  LAPACKE: the building's modes and the LQR gains
 *             (lf_structure_modes, lf_care_solve and what calls them)
 *
 * A function whose module is missing or cannot be loaded returns
 * LF_EINTERNAL with a message naming the module's file and the loader's
 * reason; nothing crashes.  The environment variable LUGREFIT_MODULE_DIR,
 * when set (and the process is not set-uid), names the folder instead.
 * Loading is thread-safe; a module, once loaded, stays for the life of the
 * process.
 */
#ifndef LUGREFIT_MODULES_H
#define LUGREFIT_MODULES_H

#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Loads module `name` now unless it is loaded already (or waits for a
 * prefetch under way).  LF_OK when it is usable; LF_EINTERNAL with the
 * reason when it is not (the same reason every later use reports: a failed
 * load is not retried); LF_EUSAGE for a name not in the list above (NULL
 * included).  err may be NULL. */
int lf_module_check(const char *name, lf_error *err);

/* Starts loading module `name` in a background thread and returns at once,
 * so that the load overlaps other work (a program calls it when it starts a
 * command that will need the module, before reading its input); the first
 * function that needs the module then waits for that load instead of doing
 * it.  No effect for a module loaded or being loaded already, for an
 * unknown name or NULL, or when no thread can be started (then the first
 * use loads it).  Never fails, never reports: errors surface at first use.
 * The thread is detached; a process may exit while it runs; fork() waits
 * for it (and for any load under way) to end, so a child never inherits a
 * module half-loaded. */
void lf_module_prefetch(const char *name);

#ifdef __cplusplus
}
#endif
#endif
