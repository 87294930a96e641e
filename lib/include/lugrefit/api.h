/* lugrefit — the export macro of the public API (LF_API).
 *
 * liblugrefit is built with hidden symbol visibility: only the functions
 * and objects marked LF_API (the ones declared in the public headers)
 * are exported from the shared object; everything else is private to the
 * library.  A program that includes the headers sees plain declarations.
 *
 * Thread safety: not applicable (a macro).
 */
#ifndef LUGREFIT_API_H
#define LUGREFIT_API_H

#if defined(__GNUC__) || defined(__clang__)
#define LF_API __attribute__((visibility("default")))
#else
#define LF_API
#endif

#endif
