/* lugrefit — SHA-256 (FIPS 180-4), private to the library.
 *
 * A small streaming implementation: lf_sha256_init, then any number of
 * lf_sha256_update calls, then lf_sha256_final.  Used to record the digest
 * of a data file in the history and the parameter-set JSON (README "Parameter files (JSON)" "data").
 * The context is a plain struct owned by the caller; nothing is allocated.
 */
#ifndef LUGREFIT_IO_SHA256_H
#define LUGREFIT_IO_SHA256_H

#include <stddef.h>
#include <stdint.h>

typedef struct lf_sha256_ctx {
    uint32_t state[8];
    uint64_t bytes;            /* message length so far [bytes] */
    unsigned char block[64];   /* partial block */
    size_t fill;               /* bytes in block */
} lf_sha256_ctx;

void lf_sha256_init(lf_sha256_ctx *c);

/* Adds n bytes (data may be NULL when n == 0). */
void lf_sha256_update(lf_sha256_ctx *c, const void *data, size_t n);

/* Finishes the digest into out[32]; c must be re-initialised before reuse. */
void lf_sha256_final(lf_sha256_ctx *c, unsigned char out[32]);

/* Finishes the digest as 64 lower-case hex digits plus NUL into hex[65]. */
void lf_sha256_final_hex(lf_sha256_ctx *c, char hex[65]);

/* Hashes a whole buffer into hex[65]. */
void lf_sha256_hex(const void *data, size_t n, char hex[65]);

/* Hashes the bytes of the file at path into hex[65].  Returns 0, or -1 when
 * the file cannot be opened or read (errno is left set; hex = ""). */
int lf_sha256_file(const char *path, char hex[65]);

#endif
