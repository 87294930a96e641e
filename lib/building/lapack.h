/* lugrefit — private: LAPACKE, loaded with the first building solve.
 *
 * The library does not link LAPACK (LAPACKE, LAPACK, BLAS, gfortran and
 * quadmath cost a do-nothing process start more than the rest of the
 * library): the three routines the building uses are a table in the module
 * lugrefit-lapack.so (building/lapack_module.c, core/module.h), loaded by
 * lfb_lapack_load, which each function calling them runs first.  Include
 * this header instead of <lapacke.h>; after it LAPACKE_dgees(…) and the
 * others are calls through the table (lfb_lapack).  A LAPACKE routine used
 * but missing from LF_LAPACK_FUNCS fails the library's link (-z defs).
 */
#ifndef LF_BUILDING_LAPACK_H
#define LF_BUILDING_LAPACK_H

#include <lapacke.h>

#include "core/module.h"
#include "lugrefit/status.h"

/* X(member, the LAPACKE function) */
#define LF_LAPACK_FUNCS(X) \
    X(dgebal, LAPACKE_dgebal) \
    X(dgees, LAPACKE_dgees) \
    X(dsygv, LAPACKE_dsygv)

typedef struct lf_lapack_module {
    lf_module_head head;
#define LF_LAPACK_MEMBER_(m, f) __typeof__(&f) m;
    LF_LAPACK_FUNCS(LF_LAPACK_MEMBER_)
#undef LF_LAPACK_MEMBER_
} lf_lapack_module;

/* The table in use (an lf_lapack_module); NULL until lfb_lapack_load has
 * succeeded.  Written only under the loader's lock. */
extern const void *lfb_lapack_table;
#define lfb_lapack ((const lf_lapack_module *)lfb_lapack_table)

/* Loads lugrefit-lapack.so once (thread-safe) and sets
 * lfb_lapack_table.  LF_OK,
 * or LF_EINTERNAL with the loader's message (which names the file). */
int lfb_lapack_load(lf_error *err);

#ifndef LF_LAPACK_MODULE /* the module itself names the real functions */
#define LAPACKE_dgebal (lfb_lapack->dgebal)
#define LAPACKE_dgees (lfb_lapack->dgees)
#define LAPACKE_dsygv (lfb_lapack->dsygv)
#endif

#endif
