/* lugrefit — private: PLplot, loaded with the first figure.
 *
 * The library does not link PLplot (it loads freetype, its drivers and a
 * dozen more libraries: about a third of a do-nothing process start): the
 * entry points the figures use are a table in the module lugrefit-plplot.so
 * (report/plplot_module.c, core/module.h), loaded by rp_plplot_load, which
 * plot.c's figure start calls before any PLplot call.  Include this header
 * instead of <plplot.h>: after it, plcol0(…) and the rest are calls through
 * the table (rp_pl), and the code reads as plain PLplot.
 *
 * A PLplot function used but missing from LF_PL_FUNCS fails the library's
 * link (it is linked with -z defs): add it to the list.
 */
#ifndef LF_REPORT_PL_H
#define LF_REPORT_PL_H

#include <plplot.h>

#include "core/module.h"
#include "lugrefit/status.h"

/* X(member, the PLplot function) */
#define LF_PL_FUNCS(X) \
    X(adv, c_pladv) \
    X(box, c_plbox) \
    X(col0, c_plcol0) \
    X(colorbar, c_plcolorbar) \
    X(cont, c_plcont) \
    X(end1, c_plend1) \
    X(fill, c_plfill) \
    X(gFileDevs, plgFileDevs) \
    X(gchr, c_plgchr) \
    X(gspa, c_plgspa) \
    X(gstrm, c_plgstrm) \
    X(gvpd, c_plgvpd) \
    X(gvpw, c_plgvpw) \
    X(init, c_plinit) \
    X(legend, c_pllegend) \
    X(line, c_plline) \
    X(lsty, c_pllsty) \
    X(mkstrm, c_plmkstrm) \
    X(mtex, c_plmtex) \
    X(psty, c_plpsty) \
    X(ptex, c_plptex) \
    X(sError, plsError) \
    X(sabort, plsabort) \
    X(schr, c_plschr) \
    X(scmap0n, c_plscmap0n) \
    X(scmap1l, c_plscmap1l) \
    X(scmap1n, c_plscmap1n) \
    X(scol0, c_plscol0) \
    X(scol0a, c_plscol0a) \
    X(sdev, c_plsdev) \
    X(setopt, c_plsetopt) \
    X(sfile, plsfile) \
    X(shades, c_plshades) \
    X(slabelfunc, c_plslabelfunc) \
    X(sstrm, c_plsstrm) \
    X(string, c_plstring) \
    X(tr1, pltr1) \
    X(vpor, c_plvpor) \
    X(width, c_plwidth) \
    X(wind, c_plwind)

typedef struct lf_plplot_module {
    lf_module_head head;
#define LF_PL_MEMBER_(m, f) __typeof__(&f) m;
    LF_PL_FUNCS(LF_PL_MEMBER_)
#undef LF_PL_MEMBER_
} lf_plplot_module;

/* The table in use (an lf_plplot_module); NULL until rp_plplot_load has
 * succeeded.  Written only under the loader's lock. */
extern const void *rp_pl_table;
#define rp_pl ((const lf_plplot_module *)rp_pl_table)

/* Loads lugrefit-plplot.so once (thread-safe) and sets rp_pl_table.  LF_OK, or
 * LF_EINTERNAL with the loader's message (which names the file). */
int rp_plplot_load(lf_error *err);

#ifndef LF_PLPLOT_MODULE /* the module itself names the real functions */
#undef pladv
#define pladv (rp_pl->adv)
#undef plbox
#define plbox (rp_pl->box)
#undef plcol0
#define plcol0 (rp_pl->col0)
#undef plcolorbar
#define plcolorbar (rp_pl->colorbar)
#undef plcont
#define plcont (rp_pl->cont)
#undef plend1
#define plend1 (rp_pl->end1)
#undef plfill
#define plfill (rp_pl->fill)
#undef plgFileDevs
#define plgFileDevs (rp_pl->gFileDevs)
#undef plgchr
#define plgchr (rp_pl->gchr)
#undef plgspa
#define plgspa (rp_pl->gspa)
#undef plgstrm
#define plgstrm (rp_pl->gstrm)
#undef plgvpd
#define plgvpd (rp_pl->gvpd)
#undef plgvpw
#define plgvpw (rp_pl->gvpw)
#undef plinit
#define plinit (rp_pl->init)
#undef pllegend
#define pllegend (rp_pl->legend)
#undef plline
#define plline (rp_pl->line)
#undef pllsty
#define pllsty (rp_pl->lsty)
#undef plmkstrm
#define plmkstrm (rp_pl->mkstrm)
#undef plmtex
#define plmtex (rp_pl->mtex)
#undef plpsty
#define plpsty (rp_pl->psty)
#undef plptex
#define plptex (rp_pl->ptex)
#undef plsError
#define plsError (rp_pl->sError)
#undef plsabort
#define plsabort (rp_pl->sabort)
#undef plschr
#define plschr (rp_pl->schr)
#undef plscmap0n
#define plscmap0n (rp_pl->scmap0n)
#undef plscmap1l
#define plscmap1l (rp_pl->scmap1l)
#undef plscmap1n
#define plscmap1n (rp_pl->scmap1n)
#undef plscol0
#define plscol0 (rp_pl->scol0)
#undef plscol0a
#define plscol0a (rp_pl->scol0a)
#undef plsdev
#define plsdev (rp_pl->sdev)
#undef plsetopt
#define plsetopt (rp_pl->setopt)
#undef plsfile
#define plsfile (rp_pl->sfile)
#undef plshades
#define plshades (rp_pl->shades)
#undef plslabelfunc
#define plslabelfunc (rp_pl->slabelfunc)
#undef plsstrm
#define plsstrm (rp_pl->sstrm)
#undef plstring
#define plstring (rp_pl->string)
#undef pltr1
#define pltr1 (rp_pl->tr1)
#undef plvpor
#define plvpor (rp_pl->vpor)
#undef plwidth
#define plwidth (rp_pl->width)
#undef plwind
#define plwind (rp_pl->wind)
#endif

#endif
