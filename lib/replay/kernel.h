/* lugrefit — private: the inner loops of the replay (no argument checks).
 *
 * Both exponentials of an exact-ZOH step depend only on the velocity of
 * the interval, not on z, so a block of samples is prepared in a
 * branch-free, vectorisable pass (e = exp(−a·h), c = (1 − e)·z_ss), and
 * the sequential pass is one multiply-add per sample:
 *     z ← e·z + c,   dz/dt = a·(z_ss − z),   F = σ0·z + σ1·dz/dt + σ2·v.
 */
#ifndef LF_REPLAY_KERNEL_H
#define LF_REPLAY_KERNEL_H

#include <stddef.h>

/* exp(x) for x <= 0 (clamped at -708), within 2 ulp of libm; vectorisable. */
double lf_exp_nonpos(double x);

/* force[i] (and z[i] if zout != NULL) for i = 0..n-1; z(t0) = 0.
 * p: base LuGre parameters (LF_P_* order). */
void lf_kernel_replay(const double *p, const double *t, const double *v, size_t n,
                      double *force, double *zout);

/* Σ mask·(f − F)² without storing F (mask may be NULL). */
double lf_kernel_ssr(const double *p, const double *t, const double *v, const double *f,
                     const unsigned char *mask, size_t n);

/* Variable-projection sums (see lf_replay_vp_sums). */
void lf_kernel_vp_sums(const double *p, const double *t, const double *v, const double *f,
                       const unsigned char *mask, size_t n, double *sums);

/* Force and its sensitivities, dF row-major n × np (base columns only). */
void lf_kernel_jacobian(const double *p, const double *t, const double *v, size_t n,
                        size_t np, double *force, double *dF);

#endif
