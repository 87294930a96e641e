/* lugrefit — the motion regimes of a history (history.h): the one
 * definition `compare`, the fit report and the diagnosis share. */
#include <math.h>

#include "lugrefit/history.h"

void lf_history_regimes(const lf_history *h, unsigned char *fl)
{
    size_t i, n = h->n, last = 0;
    double vmax = 0.0, thr;
    int lastsign = 0;
    for (i = 0; i < n; i++)
        if ((!h->mask || h->mask[i]) && isfinite(h->v[i]))
            vmax = fmax(vmax, fabs(h->v[i]));
    thr = LF_REGIME_STICK_FRACTION * vmax;
    for (i = 0; i < n; i++) {
        const double v = h->v[i];
        fl[i] = 0;
        if ((h->mask && !h->mask[i]) || !isfinite(v))
            continue;
        if (!(vmax > 0) || fabs(v) < thr) {
            fl[i] = LF_REGIME_STICKING;
        } else {
            const double vp = i > 0 ? fabs(h->v[i - 1]) : 0.0;
            const double vn = i + 1 < n ? fabs(h->v[i + 1]) : 0.0;
            fl[i] = v > 0 ? LF_REGIME_SLIDING_POS : LF_REGIME_SLIDING_NEG;
            if (vn > vp)
                fl[i] |= LF_REGIME_ACCELERATING;
            else if (vn < vp)
                fl[i] |= LF_REGIME_DECELERATING;
        }
    }
    /* near reversal: samples j-2 ... i+2 around each sign change j -> i of v */
    for (i = 0; i < n; i++) {
        const int sg = h->v[i] > 0 ? 1 : (h->v[i] < 0 ? -1 : 0);
        if (!sg)
            continue;
        if (lastsign && sg != lastsign) {
            size_t a = last >= 2 ? last - 2 : 0, b = i + 2 < n ? i + 2 : n - 1, k;
            for (k = a; k <= b; k++)
                if (fl[k])
                    fl[k] |= LF_REGIME_REVERSAL;
        }
        lastsign = sg;
        last = i;
    }
}
