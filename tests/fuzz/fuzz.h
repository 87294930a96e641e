/* Shared by the libFuzzer harnesses of tests/fuzz (see README.md). */
#ifndef LF_FUZZ_H
#define LF_FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/status.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* A broken invariant is a finding: say which, and abort so that libFuzzer
 * (or the regression driver) records the input. */
#define FUZZ_ASSERT(cond)                                                              \
    do {                                                                               \
        if (!(cond)) {                                                                 \
            fprintf(stderr, "%s:%d: invariant broken: %s\n", __FILE__, __LINE__, #cond); \
            abort();                                                                   \
        }                                                                              \
    } while (0)

/* The input as a file the readers open by name: a memfd (nothing touches
 * the disk), rewritten for every input; returns its /proc/self/fd path.
 * Needs _GNU_SOURCE, <sys/mman.h> and <unistd.h> (memfd_create, pwrite). */
#ifdef MFD_CLOEXEC
static inline const char *fuzz_file(const uint8_t *data, size_t size)
{
    static int fd = -1;
    static char path[64];
    if (fd < 0) {
        fd = memfd_create("fuzz.input", 0);
        if (fd < 0)
            abort();
        snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
    }
    if (ftruncate(fd, 0) != 0 || (size && pwrite(fd, data, size, 0) != (ssize_t)size))
        abort();
    return path;
}
#endif

/* A failure is reported as the library promises: a known status and one
 * line of text without control characters. */
static inline void fuzz_check_error(const lf_error *err, int status)
{
    FUZZ_ASSERT(status == LF_EUSAGE || status == LF_EDATA || status == LF_ENOINPUT ||
                status == LF_EINTERNAL || status == LF_ECANTCREAT);
    FUZZ_ASSERT(err->status == status);
    FUZZ_ASSERT(err->msg[0] != '\0');
    FUZZ_ASSERT(memchr(err->msg, '\0', sizeof err->msg) != NULL);
    FUZZ_ASSERT(lf_text_is_clean(err->msg, strlen(err->msg)));
}

#endif
