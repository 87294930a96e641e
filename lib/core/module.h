/* lugrefit — private: the parts of the library that are loaded on first use.
 *
 * The heavy dependencies are not linked into liblugrefit; each sits in a
 * module of its own, a shared object built with the library and installed
 * beside it:
 *
 *   <dir of liblugrefit.so>/lugrefit/lugrefit-NAME.so
 *
 *   ceres   the Ceres backend of the least-squares problem (fit/ceres.cc;
 *           Ceres, glog, gflags, SuiteSparse, LAPACK, libstdc++)
 *   nlopt   the NLopt backend (fit/nlopt.c; libnlopt)
 *   plplot  the PLplot entry points the figures draw with
 *           (report/plplot_module.c; PLplot, freetype, its drivers)
 *   lapack  the LAPACKE routines of the building simulation
 *           (building/lapack_module.c; LAPACK, BLAS, gfortran)
 *
 * A module is found relative to the library's own file (dladdr), never on
 * the system's search path, so a build tree and an install each load their
 * own.  The environment variable LUGREFIT_MODULE_DIR, when set (and the
 * process is not set-uid), names the folder instead.
 *
 * Each module defines one object, `lf_module_table`, whose first member is
 * an lf_module_head; the loader checks its ABI number, its name, the size
 * the caller expects and that it was built with this very library version.
 * Modules are opened once (RTLD_LAZY | RTLD_LOCAL) and never closed.
 */
#ifndef LF_CORE_MODULE_H
#define LF_CORE_MODULE_H

#include <stddef.h>

#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped whenever a module table's layout changes. */
#define LF_MODULE_ABI 1u

typedef struct lf_module_head {
    unsigned abi;        /* LF_MODULE_ABI at the module's build */
    const char *name;    /* "ceres", "nlopt", "plplot", "lapack" */
    const char *version; /* the library version the module was built with */
    size_t size;         /* sizeof the whole table */
} lf_module_head;

/* Marks a module's lf_module_table as its one exported symbol (modules are
 * built with hidden visibility). */
#define LF_MODULE_EXPORT __attribute__((visibility("default")))

/* Defines the head of a module table (in the module's source). */
#define LF_MODULE_HEAD(name, type) {LF_MODULE_ABI, name, LUGREFIT_VERSION, sizeof(type)}

/* Loads module `name` (once; thread-safe) and returns its lf_module_table
 * in *table (static storage of the module, valid for the life of the
 * process).  size: sizeof the table the caller expects.  what: a short
 * description of what needs it, for the message ("the Ceres backend of
 * fit").  LF_EINTERNAL with a message naming the file, the loader's reason
 * and the folder looked in when the module is missing, cannot be loaded or
 * does not match; *table is NULL then.  A failure is remembered: later calls
 * fail alike without trying again.  *table is written under the loader's
 * lock, so it may be a global that other threads read once their own call
 * has returned LF_OK. */
int lf_module_load(const char *name, size_t size, const char *what, const void **table,
                   lf_error *err);

/* The folder modules are loaded from (as lf_module_load would look):
 * written to buf (size bytes, NUL-terminated).  LF_EINTERNAL when the
 * library's own location cannot be found. */
int lf_module_dir(char *buf, size_t size, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
