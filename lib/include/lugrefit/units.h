/* lugrefit — units of the test-data columns (SPEC §2).
 *
 * Internally everything is SI.  A unit is parsed from its name (case as
 * written in SPEC: "s", "ms", "m", "mm", "cm", "in", "N", "kN", "lbf", "kip",
 * "kips", "V", plus "in/s", "m/s", "mm/s", "cm/s" for velocities, "g" and
 * "m/s2" for accelerations) and converts by one factor: SI = factor · value.
 */
#ifndef LUGREFIT_UNITS_H
#define LUGREFIT_UNITS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    LF_DIM_NONE = 0,
    LF_DIM_TIME,
    LF_DIM_LENGTH,
    LF_DIM_FORCE,
    LF_DIM_VOLTAGE,
    LF_DIM_VELOCITY,
    LF_DIM_ACCEL
} lf_dimension;

#define LF_LBF_N 4.4482216152605      /* one pound-force in newtons (exact) */
#define LF_INCH_M 0.0254              /* one inch in metres (exact) */
#define LF_G_MS2 9.80665              /* standard gravity [m/s²] (exact) */

/* Looks a unit name up.  Matching is exact for the SI prefixes (so "mm" and
 * "Mm" differ) except that "n", "kn", "KN", "v" are accepted for "N", "kN",
 * "V"; the imperial names ("in", "inch", "lbf", "lb", "kip", "kips",
 * "in/s") and "sec" match case-insensitively.  Also known: "mV", "um"/"µm",
 * "m/s^2", "cm/s2", "cm/s^2", "gal".  The name has no surrounding spaces
 * (callers trim).  On success sets *dim and *factor (SI per unit) and
 * returns 0; returns -1 for an unknown unit.  name must not be NULL (NULL
 * returns -1); dim/factor may be NULL. */
int lf_unit_lookup(const char *name, lf_dimension *dim, double *factor);

/* Parses "0.2in", "5 mm", "0.01" (no unit: returns *has_unit = 0) into an SI
 * value of the given dimension (a number without a unit is taken as SI).
 * dim = LF_DIM_NONE accepts a unit of any dimension.  Returns 0 on success,
 * -1 on a malformed or non-finite number, an unknown unit or a unit of
 * another dimension.  si and has_unit may be NULL. */
int lf_quantity_parse(const char *text, lf_dimension dim, double *si,
                      int *has_unit);

/* Writes the usual spellings of the units of one dimension, comma-separated
 * ("m, mm, cm, in" for LF_DIM_LENGTH; aliases such as "inch" or "lb" are not
 * listed) into buf (size bytes, always NUL-terminated when size > 0; a list
 * that does not fit is cut after the last whole name).  buf may be NULL
 * with size 0.  Returns the length the full list needs (like snprintf), for
 * error messages such as "known length units: m, mm, cm, in". */
size_t lf_unit_names(lf_dimension dim, char *buf, size_t size);

/* Writes x [any unit] as the shortest decimal that reads back (strtod) as
 * the very same double: the first of "%.15g", "%.16g", "%.17g" that does
 * (0.025 rather than 0.025000000000000001).  This is how lugrefit writes
 * numbers for people and simulators (device and parameter files, exports).
 * buf holds cap bytes (32 always suffice; the text is cut to fit
 * otherwise); non-finite values are written as printf's "%g" does.
 * Returns buf (NULL if buf is NULL). */
char *lf_format_double(char *buf, size_t cap, double x);

/* Name of a dimension ("time", "length", ...); static. */
const char *lf_dimension_name(lf_dimension dim);

#ifdef __cplusplus
}
#endif
#endif
