/* lugrefit — parameter sets and devices for simulators (lugrefit export).
 *
 * Every code export replays the same exact zero-order-hold step as
 * lf_replay (velocity = displacement increment / step, bristle state from
 * the committed state), written out as self-contained code: the C header,
 * the MATLAB/Octave function, the FMI 2.0 co-simulation FMU and the OpenSees
 * uniaxialMaterial all carry one step implementation (lib/device/export/
 * lfx.h, embedded; the MATLAB one is its line-by-line translation).  They
 * take a fitted parameter set (model "lugre" or "lugre+EFFECTS" with effects
 * of the built-in catalogue); effects that cannot be stepped inside a
 * simulator's step (sensor-delay, inertia) and plugin effects are refused
 * with the reason.  The parameter formats (json, csv, ssv) take any device.
 *
 * Generated files state their licence: they are not covered by lugrefit's
 * GPL but granted under the zero-clause BSD licence (0BSD), so that they can
 * be compiled into OpenSees and into proprietary simulators.
 */
#ifndef LUGREFIT_EXPORT_H
#define LUGREFIT_EXPORT_H

#include "lugrefit/device.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum lf_export_format {
    LF_EXPORT_JSON = 0, /* the lugrefit-params/1 file (device files as they are) */
    LF_EXPORT_CSV,      /* name,value,unit */
    LF_EXPORT_SSV,      /* SSP 1.0 System Structure Parameter Values (XML) */
    LF_EXPORT_MATLAB,   /* NAME.m: [F, z] = NAME(t, x); p = NAME() */
    LF_EXPORT_C,        /* NAME.h: one self-contained header */
    LF_EXPORT_FMU,      /* NAME.fmu: FMI 2.0 co-simulation, linux64 binary + sources */
    LF_EXPORT_OPENSEES  /* DIR/: LuGre.cpp, example.tcl, BUILD.txt */
} lf_export_format;

/* "json" "csv" "ssv" "matlab" "c" "fmu" "opensees" -> *f; LF_EUSAGE (with
 * the list) otherwise.  name and f must not be NULL. */
int lf_export_format_parse(const char *name, lf_export_format *f, lf_error *err);

/* Writes device d in format f to path (files written atomically; for
 * opensees path is a folder, created if missing).  The export's NAME (C
 * prefix, MATLAB function, FMU model identifier) is the file name without
 * its extension, which must be the format's (NAME.h, NAME.m, NAME.fmu); NAME
 * must be a C identifier, and for matlab also a MATLAB function name (a
 * letter first, at most 63 characters, not a keyword) - LF_EUSAGE
 * otherwise.  source
 * (may be NULL) is named in the generated files' headers.  LF_EUSAGE when
 * the format cannot carry this device (the reason in err), LF_ECANTCREAT
 * when the output cannot be written. */
int lf_export(const lf_device *d, lf_export_format f, const char *path, const char *source,
              lf_error *err);

/* ---- a store-only ZIP writer (used for the FMU) -------------------------- */

typedef struct lf_zip lf_zip;

/* Opens path for writing (atomically: nothing appears until lf_zip_close). */
lf_zip *lf_zip_open(const char *path, lf_error *err);

/* Adds a file (name: '/'-separated path inside the archive; data copied to
 * the stream at once).  mode: Unix permission bits (e.g. 0644, 0755). */
int lf_zip_add(lf_zip *z, const char *name, const void *data, size_t size, unsigned mode,
               lf_error *err);

/* Writes the central directory and renames the file into place; frees z.
 * On error the partial file is removed.  NULL returns LF_ECANTCREAT. */
int lf_zip_close(lf_zip *z, lf_error *err);

/* Removes the partial file and frees z.  NULL is a no-op. */
void lf_zip_abort(lf_zip *z);

#ifdef __cplusplus
}
#endif
#endif
