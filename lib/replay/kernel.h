/* lugrefit — private: the inner loops of the replay (no checks here). */
#ifndef LF_REPLAY_KERNEL_H
#define LF_REPLAY_KERNEL_H

#include <math.h>
#include <stddef.h>

#include "lugrefit/model.h"

/* One exact-ZOH step of the bristle state over h seconds at velocity v.
 * Returns the new z and sets *zdot (dz/dt at the end of the step). */
static inline double lf_lugre_zoh_step(const double *p, double z, double v,
                                       double h, double *zdot)
{
    double r, g, a, zss, e;
    if (v == 0.0) {
        *zdot = 0.0;
        return z;
    }
    r = v / p[LF_P_VS];
    g = p[LF_P_FC] + (p[LF_P_FS] - p[LF_P_FC]) * exp(-r * r);
    a = p[LF_P_SIGMA0] * fabs(v) / g;
    zss = (v > 0.0 ? g : -g) / p[LF_P_SIGMA0];
    e = a * h < 700.0 ? exp(-a * h) : 0.0;
    z = zss + (z - zss) * e;
    *zdot = a * (zss - z);
    return z;
}

/* force[i] (and z[i] if z != NULL) for i = 0..n-1; z(t0) = 0. */
static inline void lf_kernel_replay(const double *p, const double *t,
                                    const double *v, size_t n, double *force,
                                    double *zout)
{
    double z = 0.0, zdot = 0.0;
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    size_t i;
    force[0] = s2 * v[0];
    if (zout)
        zout[0] = 0.0;
    for (i = 1; i < n; i++) {
        z = lf_lugre_zoh_step(p, z, v[i], t[i] - t[i - 1], &zdot);
        force[i] = s0 * z + s1 * zdot + s2 * v[i];
        if (zout)
            zout[i] = z;
    }
}

/* Σ mask·(f − F)² without storing F. */
static inline double lf_kernel_ssr(const double *p, const double *t,
                                   const double *v, const double *f,
                                   const unsigned char *mask, size_t n)
{
    double z = 0.0, zdot = 0.0, ssr, r;
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    size_t i;
    r = f[0] - s2 * v[0];
    ssr = (!mask || mask[0]) ? r * r : 0.0;
    for (i = 1; i < n; i++) {
        z = lf_lugre_zoh_step(p, z, v[i], t[i] - t[i - 1], &zdot);
        r = f[i] - (s0 * z + s1 * zdot + s2 * v[i]);
        if (!mask || mask[i])
            ssr += r * r;
    }
    return ssr;
}

#endif
