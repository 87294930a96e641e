/* lugrefit — the face of the MPI module (tools/mpi/lugrefit_mpi.c).
 *
 * The program does not link MPI: when it runs under mpirun it loads this
 * module (lugrefit_mpi.so, built only when CMake finds MPI) with dlopen, so
 * that a plain run never maps libmpi and its dozens of libraries, and a
 * build without MPI still runs everywhere.  The module fills a table of
 * the few collective operations the commands use; every call is
 * collective over MPI_COMM_WORLD and returns 0 on success (an MPI error
 * code otherwise).
 */
#ifndef LUGREFIT_TOOLS_MPI_H
#define LUGREFIT_TOOLS_MPI_H

#include <stddef.h>

#define LUGREFIT_MPI_ABI 1

typedef struct lugrefit_mpi_ops {
    int abi;      /* LUGREFIT_MPI_ABI */
    int rank, size;
    /* gathers n[r] bytes from every rank r into recv on rank 0 (in rank
     * order; recv needs the sum of n there, may be NULL elsewhere); n is
     * gathered first, so ranks may send different amounts; on rank 0
     * counts[r] receives each rank's n */
    int (*gather_bytes)(const void *send, size_t n, void *recv, size_t *counts);
    /* the same with an unknown total: *recv is malloc'd on rank 0 (caller
     * frees), NULL elsewhere */
    int (*gather_bytes_alloc)(const void *send, size_t n, void **recv, size_t *counts);
    /* broadcasts n bytes from rank 0 */
    int (*bcast)(void *buf, size_t n);
    int (*barrier)(void);
    int (*finalize)(void);
    /* ends every rank at once (after an error on one of them) */
    void (*abort)(int code);
} lugrefit_mpi_ops;

/* The module's one entry point: initialises MPI (argc, argv as main's) and
 * returns the table, or NULL with a message in msg. */
typedef const lugrefit_mpi_ops *(*lugrefit_mpi_init_fn)(int *argc, char ***argv, char *msg,
                                                         size_t msg_size);
#define LUGREFIT_MPI_ENTRY "lugrefit_mpi_init"

#endif
