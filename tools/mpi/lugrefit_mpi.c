/* lugrefit — the MPI module: the collective operations of lugrefit_mpi.h on
 * MPI_COMM_WORLD.  Built as a loadable module against Open MPI; loaded by
 * the program only when it runs under mpirun. */
#include <limits.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit_mpi.h"

const lugrefit_mpi_ops *lugrefit_mpi_init(int *argc, char ***argv, char *msg, size_t msg_size);

static lugrefit_mpi_ops ops;

/* MPI counts are int: larger messages go in pieces. */
#define PIECE ((size_t)1 << 30)

/* Every rank's n on rank 0 (*all malloc'd there, NULL elsewhere). */
static int gather_sizes(size_t n, unsigned long long **all)
{
    unsigned long long mine = n;
    int rc;
    *all = NULL;
    if (ops.rank == 0 && !(*all = malloc((size_t)ops.size * sizeof **all)))
        return MPI_ERR_NO_MEM;
    rc = MPI_Gather(&mine, 1, MPI_UNSIGNED_LONG_LONG, *all, 1, MPI_UNSIGNED_LONG_LONG, 0,
                    MPI_COMM_WORLD);
    if (rc != MPI_SUCCESS) {
        free(*all);
        *all = NULL;
    }
    return rc;
}

/* The payloads after the sizes: rank 0 receives into recv in rank order. */
static int gather_payload(const void *send, size_t n, void *recv, const unsigned long long *all,
                          size_t *counts)
{
    int r, rc = MPI_SUCCESS;
    if (ops.rank == 0) {
        size_t off = n;
        if (counts)
            for (r = 0; r < ops.size; r++)
                counts[r] = (size_t)all[r];
        if (n)
            memmove(recv, send, n);
        for (r = 1; r < ops.size && rc == MPI_SUCCESS; r++) {
            size_t got = 0;
            while (got < all[r] && rc == MPI_SUCCESS) {
                size_t piece = all[r] - got < PIECE ? all[r] - got : PIECE;
                rc = MPI_Recv((char *)recv + off + got, (int)piece, MPI_BYTE, r, 17,
                              MPI_COMM_WORLD, MPI_STATUS_IGNORE);
                got += piece;
            }
            off += all[r];
        }
        return rc;
    }
    {
        size_t sent = 0;
        while (sent < n && rc == MPI_SUCCESS) {
            size_t piece = n - sent < PIECE ? n - sent : PIECE;
            rc = MPI_Send((const char *)send + sent, (int)piece, MPI_BYTE, 0, 17, MPI_COMM_WORLD);
            sent += piece;
        }
    }
    return rc;
}

static int gather_bytes(const void *send, size_t n, void *recv, size_t *counts)
{
    unsigned long long *all;
    int rc = gather_sizes(n, &all);
    if (rc == MPI_SUCCESS)
        rc = gather_payload(send, n, recv, all, counts);
    free(all);
    return rc;
}

static int gather_bytes_alloc(const void *send, size_t n, void **recv, size_t *counts)
{
    unsigned long long *all, total = 0;
    int r, rc = gather_sizes(n, &all);
    *recv = NULL;
    if (rc != MPI_SUCCESS)
        return rc;
    if (ops.rank == 0) {
        for (r = 0; r < ops.size; r++)
            total += all[r];
        if (!(*recv = malloc(total ? (size_t)total : 1))) {
            free(all);
            return MPI_ERR_NO_MEM;
        }
    }
    rc = gather_payload(send, n, *recv, all, counts);
    free(all);
    return rc;
}

static int bcast(void *buf, size_t n)
{
    size_t done = 0;
    int rc = MPI_SUCCESS;
    while (done < n && rc == MPI_SUCCESS) {
        size_t piece = n - done < PIECE ? n - done : PIECE;
        rc = MPI_Bcast((char *)buf + done, (int)piece, MPI_BYTE, 0, MPI_COMM_WORLD);
        done += piece;
    }
    return rc;
}

static int barrier(void) { return MPI_Barrier(MPI_COMM_WORLD); }

static int finalize(void) { return MPI_Finalize(); }

static void abort_all(int code) { MPI_Abort(MPI_COMM_WORLD, code); }

const lugrefit_mpi_ops *lugrefit_mpi_init(int *argc, char ***argv, char *msg, size_t msg_size)
{
    int provided = 0, rc;
    rc = MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    if (rc != MPI_SUCCESS) {
        snprintf(msg, msg_size, "MPI_Init_thread failed (MPI error %d)", rc);
        return NULL;
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &ops.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ops.size);
    ops.abi = LUGREFIT_MPI_ABI;
    ops.gather_bytes = gather_bytes;
    ops.gather_bytes_alloc = gather_bytes_alloc;
    ops.bcast = bcast;
    ops.barrier = barrier;
    ops.finalize = finalize;
    ops.abort = abort_all;
    return &ops;
}
