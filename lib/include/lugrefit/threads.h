/* lugrefit — how many threads the library's parallel loops use.
 *
 * The parallel loops (the batched replay and the grid scans, the fit's grid
 * stage, the diagnosis's candidates, a batch of fits) are OpenMP loops.
 * Their results do not depend on the number of threads: every parallel
 * task computes one independent result (a parameter set's SSR, a grid
 * point's sums, a candidate, a file) in a fixed order of its own, and
 * nothing is summed across threads.  So a run on one thread and a run on
 * many give the same bits.
 *
 * The setting is the OpenMP runtime's, for the whole process (it is what
 * OMP_NUM_THREADS sets at start-up); functions that take a threads option
 * (lf_replay_options, lf_scan_options) use it when that option is 0.
 */
#ifndef LUGREFIT_THREADS_H
#define LUGREFIT_THREADS_H

#ifdef __cplusplus
extern "C" {
#endif

/* Sets the number of threads of later parallel loops (n >= 1; n <= 0 leaves
 * the setting alone).  Returns the number now in force; 1 in a build
 * without OpenMP. */
int lf_threads_set(int n);

/* The number of threads a parallel loop started now would use. */
int lf_threads_max(void);

/* The processors this process may run on (the OpenMP runtime's count). */
int lf_threads_available(void);

#ifdef __cplusplus
}
#endif
#endif
