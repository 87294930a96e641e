/* lugrefit — the monotonic clock (status.h). */
#include "lugrefit/status.h"

#include <time.h>

double lf_clock_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
