/* lugrefit — private: the library's one clock. */
#ifndef LF_CORE_CLOCK_H
#define LF_CORE_CLOCK_H

/* Seconds on a monotonic clock (CLOCK_MONOTONIC), for durations only. */
double lf_clock_seconds(void);

#endif
