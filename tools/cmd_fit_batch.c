/* lugrefit fit --batch DIR -o OUTDIR — every test of a folder fitted, one
 * parameter set each, with the diagnosis's verdict and a summary table
 * that flags the devices standing out from the batch.  A driver of the
 * public API (lf_fit, lf_diagnose, lugrefit/batch.h): flags, files,
 * threads and MPI ranks only.
 *
 * For every DIR/NAME.csv it writes OUTDIR/NAME.json (the parameter set,
 * as `fit -o`) and OUTDIR/NAME.diagnosis.json (`diagnose --json`), then
 * OUTDIR/summary.csv and OUTDIR/summary.json, and prints the table.  A
 * test whose two files are there, made from the same data (the sha256 the
 * parameter set records) with the same model, is not fitted again: an
 * interrupted batch resumes.  The tests are fitted in rounds, several at
 * once (one per thread; each fit and diagnosis then runs on its thread),
 * and under mpirun the rounds' tests are dealt to the ranks; the results
 * travel to rank 0, which writes every file — so the output is that of one
 * process, whatever the threads and ranks. */
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "common.h"
#include "lugrefit/atomic.h"
#include "lugrefit/batch.h"
#include "lugrefit/diagnose.h"
#include "lugrefit/fit.h"
#include "lugrefit/threads.h"
#include "mpi/lugrefit_mpi.h"

/* One test of the batch. */
typedef struct item {
    char *csv;         /* DIR/NAME.csv */
    char *out_p;       /* OUTDIR/NAME.json */
    char *out_d;       /* OUTDIR/NAME.diagnosis.json */
    char name[256];    /* NAME.csv */
    int done;          /* its outputs are there and current */
    char *err;         /* the message when it failed (this run) */
} item;

static char *join(const char *dir, const char *name, const char *suffix)
{
    size_t n = strlen(dir) + strlen(name) + strlen(suffix) + 2;
    char *s = malloc(n);
    if (s)
        snprintf(s, n, "%s/%s%s", dir, name, suffix);
    return s;
}

static int cmp_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int is_csv(const char *name)
{
    size_t n = strlen(name);
    return name[0] != '.' && n > 4 && strcasecmp(name + n - 4, ".csv") == 0;
}

/* The CSV files of dir, sorted by name.  Returns their number or -1. */
static long list_csv(const char *dir, char ***names, lf_error *err)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    char **v = NULL;
    size_t n = 0, cap = 0;
    *names = NULL;
    if (!d) {
        lf_error_set(err, LF_ENOINPUT, "%s: %s", dir, strerror(errno));
        return -1;
    }
    while ((e = readdir(d)) != NULL) {
        char *path;
        struct stat st;
        int regular;
        if (!is_csv(e->d_name))
            continue;
        path = join(dir, e->d_name, "");
        regular = path && stat(path, &st) == 0 && S_ISREG(st.st_mode);
        free(path);
        if (!regular)
            continue;
        if (n == cap) {
            size_t nc = cap ? 2 * cap : 64;
            char **t = realloc(v, nc * sizeof *t);
            if (!t)
                break;
            v = t;
            cap = nc;
        }
        if (!(v[n] = malloc(strlen(e->d_name) + 1)))
            break;
        strcpy(v[n++], e->d_name);
    }
    closedir(d);
    if (n)
        qsort(v, n, sizeof *v, cmp_name);
    *names = v;
    return (long)n;
}

static char *read_text(const char *path)
{
    FILE *fp = fopen(path, "rb");
    char *s = NULL;
    long n;
    if (!fp)
        return NULL;
    if (fseek(fp, 0, SEEK_END) == 0 && (n = ftell(fp)) >= 0 && fseek(fp, 0, SEEK_SET) == 0 &&
        (s = malloc((size_t)n + 1)) != NULL) {
        if (fread(s, 1, (size_t)n, fp) != (size_t)n) {
            free(s);
            s = NULL;
        } else {
            s[n] = '\0';
        }
    }
    fclose(fp);
    return s;
}

/* Are the outputs of it current: both there, the parameter set of this
 * model and made from these very bytes? */
static int is_current(const item *it, const lf_model *m)
{
    lf_error err = {0};
    lf_paramset *ps;
    char hex[65];
    struct stat st;
    int ok;
    if (stat(it->out_d, &st) != 0 || !S_ISREG(st.st_mode))
        return 0;
    /* a result of an earlier run, about to be replaced if it is not
     * current: read, not protected as an input (tool_params_read would) */
    if (!(ps = lf_paramset_read_with(tool_registry(), it->out_p, &err)))
        return 0;
    ok = strcmp(ps->model->name, m->name) == 0 && ps->ndata == 1 &&
         lf_batch_file_sha256(it->csv, hex, &err) == LF_OK &&
         strcmp(ps->data[0].sha256, hex) == 0;
    lf_paramset_free(ps);
    return ok;
}

/* The result of one test, as it travels to rank 0: status, then the two
 * documents (or the message). */
typedef struct result {
    int status;
    char *params, *diag, *msg;
} result;

/* Fits and diagnoses one test (on the calling thread). */
static void run_one(const item *it, const lf_model *m, const lf_fit_options *fo,
                    const tool_data_flags *df, int diagnose, result *res)
{
    lf_error err = {0};
    lf_history *h = NULL;
    lf_fit_result *fr = NULL;
    lf_diagnosis *d = NULL;
    lf_fit_options opt = *fo;
    const lf_history *hs[1];
    memset(res, 0, sizeof *res);
    opt.progress = NULL;
    if ((res->status = tool_load_history(it->csv, df, 1, &h, &err)) != LF_OK)
        goto fail;
    hs[0] = h;
    if ((res->status = lf_fit(m, hs, 1, &opt, &fr, &err)) != LF_OK)
        goto fail;
    if (!(res->params = lf_paramset_dump(fr->params, &err))) {
        res->status = err.status ? err.status : LF_EINTERNAL;
        goto fail;
    }
    if (diagnose) {
        lf_diagnose_options dopt;
        lf_diagnose_default_options(&dopt);
        dopt.registry = tool_registry();
        if ((res->status = lf_diagnose(h, fr->params, &dopt, &d, &err)) != LF_OK)
            goto fail;
        if (!(res->diag = lf_diagnosis_json(d, &err))) {
            res->status = err.status ? err.status : LF_EINTERNAL;
            goto fail;
        }
    }
    goto done;
fail:
    free(res->params);
    free(res->diag);
    res->params = res->diag = NULL;
    {
        size_t n = strlen(err.msg) + 1;
        if ((res->msg = malloc(n)) != NULL)
            memcpy(res->msg, err.msg, n);
    }
done:
    lf_diagnosis_free(d);
    lf_fit_result_free(fr);
    lf_history_free(h);
}

static void result_clear(result *r)
{
    free(r->params);
    free(r->diag);
    free(r->msg);
    memset(r, 0, sizeof *r);
}

/* The results of a rank's share of a round as one buffer: for each, the
 * item index, status and three lengths, then the texts. */
static char *pack(const size_t *which, const result *res, size_t cnt, size_t *len)
{
    size_t k, n = sizeof(size_t);
    char *buf, *p;
    for (k = 0; k < cnt; k++)
        n += 4 * sizeof(size_t) + sizeof(int) + (res[k].params ? strlen(res[k].params) : 0) +
             (res[k].diag ? strlen(res[k].diag) : 0) + (res[k].msg ? strlen(res[k].msg) : 0);
    if (!(buf = malloc(n)))
        return NULL;
    p = buf;
    memcpy(p, &cnt, sizeof cnt);
    p += sizeof cnt;
    for (k = 0; k < cnt; k++) {
        const char *t[3];
        size_t q, l[3];
        t[0] = res[k].params;
        t[1] = res[k].diag;
        t[2] = res[k].msg;
        memcpy(p, &which[k], sizeof(size_t));
        p += sizeof(size_t);
        memcpy(p, &res[k].status, sizeof(int));
        p += sizeof(int);
        for (q = 0; q < 3; q++) {
            l[q] = t[q] ? strlen(t[q]) : 0;
            memcpy(p, &l[q], sizeof(size_t));
            p += sizeof(size_t);
        }
        for (q = 0; q < 3; q++) {
            if (l[q])
                memcpy(p, t[q], l[q]);
            p += l[q];
        }
    }
    *len = n;
    return buf;
}

static char *dup_n(const char *s, size_t n)
{
    char *d = malloc(n + 1);
    if (d) {
        memcpy(d, s, n);
        d[n] = '\0';
    }
    return d;
}

/* Writes one test's outputs (rank 0).  A failure is recorded in it->err. */
static int write_one(item *it, size_t idx, const result *r, lf_error *err)
{
    (void)idx;
    free(it->err);
    it->err = NULL;
    if (r->status != LF_OK || !r->params) {
        const char *m = r->msg && *r->msg ? r->msg : "the fit failed";
        it->err = dup_n(m, strlen(m));
        return LF_OK;
    }
    if (lf_atomic_write_string(it->out_p, r->params, err) != LF_OK)
        return err->status;
    if (r->diag) {
        size_t n = strlen(r->diag);
        char *t = malloc(n + 2);
        int rc;
        if (!t)
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        memcpy(t, r->diag, n);
        t[n] = '\n';
        t[n + 1] = '\0';
        rc = lf_atomic_write_string(it->out_d, t, err);
        free(t);
        if (rc != LF_OK)
            return rc;
    }
    it->done = 1;
    return LF_OK;
}

/* Unpacks a rank's buffer and writes its results. */
static int unpack_write(const char *p, const char *end, item *items, lf_error *err)
{
    size_t cnt, k;
    if ((size_t)(end - p) < sizeof cnt)
        return lf_error_set(err, LF_EINTERNAL, "MPI: a short message");
    memcpy(&cnt, p, sizeof cnt);
    p += sizeof cnt;
    for (k = 0; k < cnt; k++) {
        result r;
        size_t idx, l[3], q;
        int rc;
        memset(&r, 0, sizeof r);
        memcpy(&idx, p, sizeof idx);
        p += sizeof idx;
        memcpy(&r.status, p, sizeof(int));
        p += sizeof(int);
        for (q = 0; q < 3; q++) {
            memcpy(&l[q], p, sizeof(size_t));
            p += sizeof(size_t);
        }
        if (l[0])
            r.params = dup_n(p, l[0]);
        p += l[0];
        if (l[1])
            r.diag = dup_n(p, l[1]);
        p += l[1];
        if (l[2])
            r.msg = dup_n(p, l[2]);
        p += l[2];
        rc = write_one(&items[idx], idx, &r, err);
        result_clear(&r);
        if (rc != LF_OK)
            return rc;
    }
    return LF_OK;
}

int tool_fit_batch(const char *dir, const char *outdir, const lf_model *m,
                   const lf_fit_options *fo, const tool_data_flags *df_in, int json,
                   int restart, int diagnose)
{
    const lugrefit_mpi_ops *mpi = tool_mpi();
    const int rank = tool_rank(), nranks = tool_ranks();
    tool_data_flags df = *df_in;
    lf_error err = {0};
    char **names = NULL;
    item *items = NULL;
    size_t *todo = NULL, ntodo = 0, n = 0, k, pos, nfailed = 0, ndone_before = 0;
    long got;
    int rc = LF_OK, threads = lf_threads_max();
    tool_progress prog;
    lf_batch_row *rows = NULL;
    lf_batch_options bo;
    struct stat st;

    df.quiet = 1; /* no per-file notes from parallel work */
    if (!outdir)
        return tool_usage_error("fit", "--batch DIR needs -o OUTDIR (the folder for the "
                                       "parameter sets and the summary)");
    if ((got = list_csv(dir, &names, &err)) < 0)
        return tool_fail(&err);
    if (got == 0) {
        lf_error_set(&err, LF_ENOINPUT, "%s: no CSV files (NAME.csv) to fit", dir);
        return tool_fail(&err);
    }
    n = (size_t)got;
    if (rank == 0) {
        if (stat(outdir, &st) == 0) {
            if (!S_ISDIR(st.st_mode)) {
                lf_error_set(&err, LF_ECANTCREAT, "%s: exists and is not a folder", outdir);
                rc = tool_fail(&err);
            }
        } else if (mkdir(outdir, 0777) != 0) {
            lf_error_set(&err, LF_ECANTCREAT, "%s: %s", outdir, strerror(errno));
            rc = tool_fail(&err);
        }
    }
    items = calloc(n, sizeof *items);
    todo = malloc(n * sizeof *todo);
    if (!items || !todo) {
        lf_error_set(&err, LF_EINTERNAL, "out of memory");
        rc = tool_fail(&err);
    }
    for (k = 0; rc == LF_OK && k < n; k++) {
        size_t l = strlen(names[k]);
        char stem[256];
        snprintf(stem, sizeof stem, "%.*s", (int)(l - 4 < 255 ? l - 4 : 255), names[k]);
        snprintf(items[k].name, sizeof items[k].name, "%s", names[k]);
        items[k].csv = join(dir, names[k], "");
        items[k].out_p = join(outdir, stem, ".json");
        items[k].out_d = join(outdir, stem, ".diagnosis.json");
        if (!items[k].csv || !items[k].out_p || !items[k].out_d) {
            lf_error_set(&err, LF_EINTERNAL, "out of memory");
            rc = tool_fail(&err);
        } else if (strcmp(stem, "summary") == 0) {
            rc = tool_usage_error("fit", "%s: a test named summary.csv would be written over by "
                                         "the batch's summary.json; rename it",
                                  items[k].csv);
        } else if (rank == 0 && (tool_same_file(items[k].csv, items[k].out_p) ||
                                 tool_same_file(items[k].csv, items[k].out_d))) {
            rc = tool_usage_error("fit", "%s would be written over the test %s", items[k].out_p,
                                  items[k].csv);
        }
    }
    /* rank 0 decides what is left to do, and tells the others */
    if (rank == 0 && rc == LF_OK)
        for (k = 0; k < n; k++) {
            items[k].done = !restart && is_current(&items[k], m);
            if (items[k].done)
                ndone_before++;
            else
                todo[ntodo++] = k;
        }
    if (mpi) {
        int st0 = rc;
        if (mpi->bcast(&st0, sizeof st0) != 0 || mpi->bcast(&ntodo, sizeof ntodo) != 0 ||
            (st0 == LF_OK && ntodo && mpi->bcast(todo, ntodo * sizeof *todo) != 0)) {
            lf_error_set(&err, LF_EINTERNAL, "MPI: broadcast failed");
            rc = tool_fail(&err);
            goto done;
        }
        rc = st0;
    }
    if (rc != LF_OK)
        goto done;
    if (rank == 0 && !df_in->quiet) {
        if (ndone_before)
            fprintf(stderr, "lugrefit: %zu of %zu tests already fitted in %s (same data and "
                            "model); fitting the other %zu\n",
                    ndone_before, n, outdir, ntodo);
        else
            fprintf(stderr, "lugrefit: fitting %zu tests from %s on %d thread%s%s\n", n, dir,
                    threads, threads == 1 ? "" : "s",
                    nranks > 1 ? " per rank" : "");
        if (nranks > 1)
            fprintf(stderr, "lugrefit: %d MPI ranks share the tests\n", nranks);
    }

    /* rounds: every rank up to `per` tests, several at once; then rank 0
     * writes what the round produced */
    tool_progress_init(&prog, "fit --batch");
    if (df_in->quiet || rank != 0)
        prog.enabled = 0;
    prog.start -= 1.0; /* a batch is long: show the bar at once */
    tool_progress_cb(&prog, 0, ntodo);
    {
        const size_t per = (size_t)threads * 2;
        result *res = calloc(per, sizeof *res);
        size_t *mine = malloc(per * sizeof *mine);
        if (!res || !mine) {
            free(res);
            free(mine);
            lf_error_set(&err, LF_EINTERNAL, "out of memory");
            rc = tool_fail(&err);
            goto done;
        }
        for (pos = 0; pos < ntodo && rc == LF_OK; pos += per * (size_t)nranks) {
            size_t cnt = 0, q;
            long j;
            /* this rank's tests of the round: every nranks-th from its own */
            for (q = pos + (size_t)rank; q < ntodo && q < pos + per * (size_t)nranks;
                 q += (size_t)nranks)
                mine[cnt++] = todo[q];
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
            for (j = 0; j < (long)cnt; j++)
                run_one(&items[mine[j]], m, fo, &df, diagnose, &res[j]);
            if (mpi) {
                size_t len = 0, counts[1024], *cp;
                char *buf = pack(mine, res, cnt, &len);
                void *all = NULL;
                cp = nranks <= 1024 ? counts : malloc((size_t)nranks * sizeof *cp);
                if (!buf || !cp || mpi->gather_bytes_alloc(buf, len, &all, cp) != 0) {
                    lf_error_set(&err, LF_EINTERNAL, "MPI: gathering the results failed");
                    rc = err.status;
                } else if (rank == 0) {
                    const char *p = all;
                    int r;
                    for (r = 0; r < nranks && rc == LF_OK; r++) {
                        rc = unpack_write(p, p + cp[r], items, &err);
                        p += cp[r];
                    }
                }
                free(buf);
                free(all);
                if (cp != counts)
                    free(cp);
                {
                    int st1 = rc;
                    if (mpi->bcast(&st1, sizeof st1) != 0)
                        st1 = LF_EINTERNAL;
                    rc = st1;
                }
            } else {
                for (q = 0; q < cnt && rc == LF_OK; q++)
                    rc = write_one(&items[mine[q]], mine[q], &res[q], &err);
            }
            for (q = 0; q < cnt; q++)
                result_clear(&res[q]);
            if (rank == 0) {
                size_t through = pos + per * (size_t)nranks;
                tool_progress_cb(&prog, through < ntodo ? through : ntodo, ntodo);
            }
        }
        free(res);
        free(mine);
    }
    tool_progress_end(&prog);
    if (rc != LF_OK) {
        if (rank == 0)
            tool_fail(&err);
        goto done;
    }
    if (rank != 0)
        goto done;

    /* the summary, from the files written (this run's and earlier ones) */
    rows = calloc(n, sizeof *rows);
    if (!rows) {
        lf_error_set(&err, LF_EINTERNAL, "out of memory");
        rc = tool_fail(&err);
        goto done;
    }
    for (k = 0; k < n; k++) {
        char *tp, *td;
        if (items[k].err || !items[k].done) {
            lf_batch_row_failed(items[k].name, items[k].err ? items[k].err : "not fitted",
                                &rows[k]);
            nfailed++;
            continue;
        }
        tp = read_text(items[k].out_p);
        td = diagnose ? read_text(items[k].out_d) : NULL;
        if (!tp || lf_batch_row_read(items[k].name, tp, td, tool_registry(), &rows[k], &err) !=
                       LF_OK) {
            lf_batch_row_failed(items[k].name, tp ? err.msg : "its parameter set cannot be read",
                                &rows[k]);
            nfailed++;
        }
        free(tp);
        free(td);
    }
    lf_batch_default_options(&bo);
    if ((rc = lf_batch_flag_outliers(rows, n, &bo, NULL, &err)) != LF_OK) {
        rc = tool_fail(&err);
        goto done;
    }
    {
        char *sc = join(outdir, "summary", ".csv"), *sj = join(outdir, "summary", ".json");
        lf_atomic *a;
        int k2;
        for (k2 = 0; k2 < 2 && rc == LF_OK; k2++) {
            const char *path = k2 ? sj : sc;
            if (!path || !(a = lf_atomic_open(path, &err))) {
                rc = tool_fail(&err);
                break;
            }
            rc = k2 ? lf_batch_summary_json(lf_atomic_stream(a), rows, n, &bo, &err)
                    : lf_batch_summary_csv(lf_atomic_stream(a), rows, n, &err);
            if (rc != LF_OK) {
                lf_atomic_abort(a);
                rc = tool_fail(&err);
            } else if ((rc = lf_atomic_commit(a, &err)) != LF_OK) {
                rc = tool_fail(&err);
            }
        }
        if (rc == LF_OK && !df_in->quiet)
            fprintf(stderr, "lugrefit: wrote %s/NAME.json and NAME.diagnosis.json for %zu tests, "
                            "and %s, %s\n",
                    outdir, n - nfailed, sc, sj);
        free(sc);
        free(sj);
        if (rc != LF_OK)
            goto done;
    }
    rc = json ? lf_batch_summary_json(stdout, rows, n, &bo, &err)
              : lf_batch_summary_text(stdout, rows, n, &bo, &err);
    if (rc != LF_OK) {
        rc = tool_fail(&err);
        goto done;
    }
    if (nfailed == n) {
        lf_error_set(&err, LF_EDATA, "no test of %s could be fitted", dir);
        rc = tool_fail(&err);
    }
done:
    for (k = 0; names && k < n; k++)
        free(names[k]);
    free(names);
    for (k = 0; items && k < n; k++) {
        free(items[k].csv);
        free(items[k].out_p);
        free(items[k].out_d);
        free(items[k].err);
    }
    free(items);
    free(todo);
    free(rows);
    return rc;
}
