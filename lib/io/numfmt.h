/* lugrefit — numbers in the JSON the library writes (private).
 *
 * jansson writes a real with "%.17g" (0.025 becomes 0.025000000000000001).
 * lf_json_shorten_reals rewrites, in place, every real of a JSON text that
 * jansson produced as the shortest decimal that reads back as the same
 * double (lf_format_double, units.h), in jansson's spelling: a real keeps a
 * '.' or an exponent (200000.0, 1e-5), the exponent has no '+' and no
 * leading zeros.  Integers and strings are left alone.  The text never
 * grows.  text may be NULL (a no-op). */
#ifndef LF_IO_NUMFMT_H
#define LF_IO_NUMFMT_H

#include <stdio.h>

#include "lugrefit/status.h"

void lf_json_shorten_reals(char *text);

/* The one way the library writes a JSON document: root (jansson; its
 * reference is stolen, NULL from a failed construction gives LF_EINTERNAL
 * "out of memory") is dumped (indented by 2 when indent, else on one line
 * with ", " and ": " separators), its reals shortened as above, with a
 * newline, to fp.  LF_ECANTCREAT when the stream reports an error. */
struct json_t;
int lf_json_write(FILE *fp, struct json_t *root, int indent, lf_error *err);

/* A JSON number for a double: a real, or null for NaN and infinities. */
struct json_t *lf_json_number(double v);

/* Sets key of object o to value (stolen); 1 when that failed (out of
 * memory, or value NULL). */
int lf_json_set(struct json_t *o, const char *key, struct json_t *value);

#endif
