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

void lf_json_shorten_reals(char *text);

#endif
