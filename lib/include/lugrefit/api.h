/* lugrefit — the export macro of the public API (LF_API).
 *
 * LF_API marks a function or object of the public API as exported from
 * the shared object.  Today liblugrefit is still built with default
 * visibility (every external symbol is exported: some unit tests call
 * private functions of io/, fit/, replay/ and building/), and only part
 * of the public headers carry the macro yet (fit.h, objective.h,
 * replay.h); hidden visibility by default is the intended end state.
 * A program that includes the headers sees plain declarations.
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
