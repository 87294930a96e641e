/* lugrefit — private: the CRC-32 of ISO 3309 / ITU-T V.42 (polynomial
 * 0xedb88320, reflected, initial and final value 0xffffffff), which PNG
 * chunks and zip entries both carry. */
#ifndef LF_IO_CRC32_H
#define LF_IO_CRC32_H

#include <stddef.h>
#include <stdint.h>

/* The CRC-32 of the n bytes at p (n = 0: 0). */
uint32_t lf_crc32(const void *p, size_t n);

#endif
