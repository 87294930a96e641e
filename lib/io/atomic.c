/* lugrefit — output files (atomic.h): temporary file + rename for regular
 * files, direct checked writes for devices and FIFOs, refusals for the
 * rest, and the cleanup of temporary files after an interruption.
 *
 * The stream handed out is a glibc cookie stream (fopencookie) over the
 * file descriptor, so that every write(2) is checked where it happens and
 * its errno is kept for the message: stdio alone loses it once a buffer
 * flush has failed. */
#define _GNU_SOURCE /* fopencookie */
#include "lugrefit/atomic.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#ifndef O_CLOEXEC
#define O_CLOEXEC 0
#endif

#define TMP_TAG ".lugrefit-"
#define TMP_SUFFIX ".tmp"
#define BASE_MAX 200 /* bytes of the output's name kept in a temporary's name */

struct lf_atomic {
    FILE *fp;
    int fd;
    int direct;        /* written into an existing device or FIFO */
    int write_errno;   /* first failed write(2), 0 if none */
    char *path;        /* as given, for messages */
    char *target;      /* the file replaced: path, or a link's real target */
    char *tmp;         /* the temporary file (NULL when direct) */
    int slot;          /* index in the cleanup list, -1 if not listed */
    int had_old;       /* target existed (a regular file) */
    struct stat old;
};

/* ---- process-wide lists (see atomic.h for why) ------------------------ */

#define SLOT_PATH 4096
static char slot_path[LF_ATOMIC_MAX_OPEN][SLOT_PATH];
static atomic_int slot_state[LF_ATOMIC_MAX_OPEN]; /* 0 free, 1 filling, 2 listed */

static int slot_take(const char *tmp)
{
    size_t n = strlen(tmp);
    int k;
    if (n >= SLOT_PATH)
        return -1;
    for (k = 0; k < LF_ATOMIC_MAX_OPEN; k++) {
        int expect = 0;
        if (atomic_compare_exchange_strong(&slot_state[k], &expect, 1)) {
            memcpy(slot_path[k], tmp, n + 1);
            atomic_store(&slot_state[k], 2);
            return k;
        }
    }
    return -1;
}

static void slot_give_back(int k)
{
    if (k >= 0)
        atomic_store(&slot_state[k], 0);
}

void lf_atomic_cleanup_signal(void)
{
    int k;
    for (k = 0; k < LF_ATOMIC_MAX_OPEN; k++)
        if (atomic_load(&slot_state[k]) == 2)
            unlink(slot_path[k]);
}

#define MAX_PROTECTED 256
static pthread_mutex_t protect_lock = PTHREAD_MUTEX_INITIALIZER;
static dev_t protect_dev[MAX_PROTECTED];
static ino_t protect_ino[MAX_PROTECTED];
static size_t nprotect;

int lf_atomic_protect(const char *path, lf_error *err)
{
    struct stat st;
    size_t k;
    int rc = LF_OK;
    if (!path || stat(path, &st) != 0)
        return LF_OK;
    pthread_mutex_lock(&protect_lock);
    for (k = 0; k < nprotect; k++)
        if (protect_dev[k] == st.st_dev && protect_ino[k] == st.st_ino)
            break;
    if (k == nprotect) {
        if (nprotect < MAX_PROTECTED) {
            protect_dev[nprotect] = st.st_dev;
            protect_ino[nprotect] = st.st_ino;
            nprotect++;
        } else
            rc = lf_error_set(err, LF_EINTERNAL, "more than %d inputs to protect", MAX_PROTECTED);
    }
    pthread_mutex_unlock(&protect_lock);
    return rc;
}

static int is_protected(const struct stat *st)
{
    size_t k;
    int hit = 0;
    pthread_mutex_lock(&protect_lock);
    for (k = 0; k < nprotect && !hit; k++)
        hit = protect_dev[k] == st->st_dev && protect_ino[k] == st->st_ino;
    pthread_mutex_unlock(&protect_lock);
    return hit;
}

/* ---- the checked stream ------------------------------------------------ */

static ssize_t cookie_write(void *c, const char *buf, size_t n)
{
    lf_atomic *a = c;
    size_t done = 0;
    if (a->write_errno) {
        errno = a->write_errno; /* an error already: nothing more goes out */
        return 0;
    }
    while (done < n) {
        ssize_t w = write(a->fd, buf + done, n - done);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            a->write_errno = errno;
            return 0; /* glibc: 0 is an error */
        }
        if (w == 0) {
            a->write_errno = EIO;
            return 0;
        }
        done += (size_t)w;
    }
    return (ssize_t)n;
}

static int cookie_close(void *c)
{
    (void)c; /* the descriptor is the handle's */
    return 0;
}

/* ---- names ------------------------------------------------------------- */

/* dir (with a trailing '/', or "" for the current directory) and base of p */
static void split_path(const char *p, size_t *dir_len, const char **base)
{
    const char *slash = strrchr(p, '/');
    *dir_len = slash ? (size_t)(slash - p) + 1 : 0;
    *base = slash ? slash + 1 : p;
}

/* The prefix "DIR/BASE.lugrefit-" of the temporary files of target. */
static char *tmp_prefix(const char *target)
{
    size_t dl, bl;
    const char *base;
    char *s;
    split_path(target, &dl, &base);
    bl = strlen(base);
    if (bl > BASE_MAX)
        bl = BASE_MAX;
    s = malloc(dl + bl + sizeof TMP_TAG);
    if (!s)
        return NULL;
    memcpy(s, target, dl);
    memcpy(s + dl, base, bl);
    memcpy(s + dl + bl, TMP_TAG, sizeof TMP_TAG);
    return s;
}

/* Removes "BASE.lugrefit-PID-XXXXXX.tmp" files left in target's directory
 * by processes that no longer exist (a run killed with SIGKILL, a crash):
 * regular files of this user only. */
static void remove_stale(const char *target)
{
    size_t dl;
    const char *base;
    char *prefix = tmp_prefix(target), dir[PATH_MAX];
    const char *pbase;
    size_t plen;
    DIR *d;
    struct dirent *e;
    if (!prefix)
        return;
    split_path(target, &dl, &base);
    if (dl >= sizeof dir) {
        free(prefix);
        return;
    }
    memcpy(dir, target, dl);
    dir[dl] = '\0';
    pbase = prefix + dl;
    plen = strlen(pbase);
    d = opendir(dl ? dir : ".");
    if (!d) {
        free(prefix);
        return;
    }
    while ((e = readdir(d)) != NULL) {
        const char *q = e->d_name;
        char *end, full[PATH_MAX];
        long pid;
        size_t k;
        struct stat st;
        if (strncmp(q, pbase, plen) != 0)
            continue;
        q += plen;
        errno = 0;
        pid = strtol(q, &end, 10);
        if (end == q || errno || pid <= 0 || pid == (long)getpid() || *end != '-')
            continue;
        for (k = 1; k <= 6; k++)
            if (!end[k] || end[k] == '.')
                break;
        if (k != 7 || strcmp(end + 7, TMP_SUFFIX) != 0)
            continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH)
            continue; /* that process is alive (or not ours to ask): its file */
        if ((size_t)snprintf(full, sizeof full, "%s%s", dir, e->d_name) >= sizeof full)
            continue;
        if (lstat(full, &st) == 0 && S_ISREG(st.st_mode) && st.st_uid == geteuid())
            unlink(full);
    }
    closedir(d);
    free(prefix);
}

/* Creates the temporary file next to a->target: O_EXCL, mode 0666 (the
 * kernel applies the umask) or the replaced file's mode. */
static int create_tmp(lf_atomic *a, lf_error *err)
{
    static const char alnum[] = "abcdefghijklmnopqrstuvwxyz0123456789";
    char *prefix = tmp_prefix(a->target);
    size_t n;
    unsigned long long seed;
    struct timespec ts;
    int attempt;
    if (!prefix)
        return lf_error_set(err, LF_ECANTCREAT, "%s: out of memory", a->path);
    n = strlen(prefix);
    a->tmp = malloc(n + 32);
    if (!a->tmp) {
        free(prefix);
        return lf_error_set(err, LF_ECANTCREAT, "%s: out of memory", a->path);
    }
    clock_gettime(CLOCK_REALTIME, &ts);
    seed = (unsigned long long)ts.tv_nsec ^ ((unsigned long long)ts.tv_sec << 20) ^
           ((unsigned long long)getpid() << 40) ^ (unsigned long long)(uintptr_t)a;
    for (attempt = 0; attempt < 100; attempt++) {
        char suffix[7];
        int k, e;
        for (k = 0; k < 6; k++) {
            seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
            suffix[k] = alnum[(seed >> 33) % 36];
        }
        suffix[6] = '\0';
        snprintf(a->tmp, n + 32, "%s%ld-%s%s", prefix, (long)getpid(), suffix, TMP_SUFFIX);
        /* listed before it exists, so a signal cannot leave it behind */
        a->slot = slot_take(a->tmp);
        a->fd = open(a->tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOCTTY, 0666);
        if (a->fd >= 0)
            break;
        e = errno;
        slot_give_back(a->slot);
        a->slot = -1;
        if (e != EEXIST) {
            free(prefix);
            free(a->tmp);
            a->tmp = NULL;
            return lf_error_set(err, LF_ECANTCREAT, "%s: cannot create the output file: %s",
                                a->path, strerror(e));
        }
    }
    free(prefix);
    if (a->fd < 0) {
        free(a->tmp);
        a->tmp = NULL;
        return lf_error_set(err, LF_ECANTCREAT, "%s: cannot create a temporary file next to it",
                            a->path);
    }
    if (a->had_old) {
        /* the replaced file's owner (when allowed) and permissions */
        if ((a->old.st_uid != geteuid() || a->old.st_gid != getegid()) &&
            fchown(a->fd, a->old.st_uid, a->old.st_gid) != 0)
            (void)fchown(a->fd, (uid_t)-1, a->old.st_gid);
        (void)fchmod(a->fd, a->old.st_mode & 0777);
    }
    return LF_OK;
}

static void atomic_free(lf_atomic *a)
{
    slot_give_back(a->slot);
    free(a->path);
    free(a->target);
    free(a->tmp);
    free(a);
}

/* Opens an existing device or FIFO (path) for direct writing. */
static int open_direct(lf_atomic *a, const char *path, const struct stat *st, lf_error *err)
{
    int fl;
    if (S_ISFIFO(st->st_mode)) {
        a->fd = open(path, O_WRONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
        if (a->fd < 0 && errno == ENXIO)
            return lf_error_set(err, LF_ECANTCREAT,
                                "%s: the FIFO has no reader; start the reader first", a->path);
    } else
        a->fd = open(path, O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (a->fd < 0)
        return lf_error_set(err, LF_ECANTCREAT, "%s: cannot open the output: %s", a->path,
                            strerror(errno));
    if (S_ISFIFO(st->st_mode) && ((fl = fcntl(a->fd, F_GETFL)) == -1 ||
                                  fcntl(a->fd, F_SETFL, fl & ~O_NONBLOCK) == -1))
        return lf_error_set(err, LF_ECANTCREAT, "%s: cannot open the output: %s", a->path,
                            strerror(errno));
    a->direct = 1;
    return LF_OK;
}

/* What the output path is now; fills a->target / had_old / direct. */
static int classify(lf_atomic *a, lf_error *err)
{
    struct stat st;
    const char *p = a->path;
    if (lstat(p, &st) != 0) {
        if (errno != ENOENT)
            return lf_error_set(err, LF_ECANTCREAT, "%s: cannot create the output file: %s", p,
                                strerror(errno));
        a->target = strdup(p);
        return a->target ? LF_OK : lf_error_set(err, LF_ECANTCREAT, "%s: out of memory", p);
    }
    if (S_ISLNK(st.st_mode)) {
        struct stat real;
        char *rp;
        if (stat(p, &st) != 0)
            return lf_error_set(err, LF_ECANTCREAT,
                                "%s: a symbolic link that cannot be followed (%s); lugrefit does "
                                "not replace a link with a file",
                                p, errno == ENOENT ? "its target does not exist" : strerror(errno));
        if (S_ISREG(st.st_mode)) {
            rp = realpath(p, NULL);
            if (!rp || stat(rp, &real) != 0 || real.st_dev != st.st_dev ||
                real.st_ino != st.st_ino) {
                free(rp);
                return lf_error_set(err, LF_ECANTCREAT, "%s: cannot resolve the symbolic link",
                                    p);
            }
            a->target = rp; /* replaced there; the link stays a link */
            a->had_old = 1;
            a->old = st;
            return LF_OK;
        }
    } else if (S_ISREG(st.st_mode)) {
        a->target = strdup(p);
        a->had_old = 1;
        a->old = st;
        return a->target ? LF_OK : lf_error_set(err, LF_ECANTCREAT, "%s: out of memory", p);
    }
    if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
        a->old = st;
        a->had_old = 1;
        return open_direct(a, p, &st, err);
    }
    if (S_ISDIR(st.st_mode))
        return lf_error_set(err, LF_ECANTCREAT, "%s: is a directory; give a file name", p);
    if (S_ISBLK(st.st_mode))
        return lf_error_set(err, LF_ECANTCREAT,
                            "%s: is a block device (a disk); lugrefit does not write onto it", p);
    return lf_error_set(err, LF_ECANTCREAT, "%s: is a socket or another special file; give a "
                                            "file name", p);
}

lf_atomic *lf_atomic_open(const char *path, lf_error *err)
{
    static const cookie_io_functions_t io = {NULL, cookie_write, NULL, cookie_close};
    lf_atomic *a;
    if (!path || !*path) {
        lf_error_set(err, LF_ECANTCREAT, "no output file name given");
        return NULL;
    }
    if (strcmp(path, "-") == 0) {
        lf_error_set(err, LF_ECANTCREAT,
                     "-: lugrefit writes its outputs to files (standard output carries the "
                     "command's report); give a file name");
        return NULL;
    }
    a = calloc(1, sizeof *a);
    if (!a || !(a->path = strdup(path))) {
        free(a);
        lf_error_set(err, LF_ECANTCREAT, "%s: out of memory", path);
        return NULL;
    }
    a->fd = -1;
    a->slot = -1;
    if (classify(a, err) != LF_OK)
        goto fail;
    if (a->had_old && is_protected(&a->old)) {
        lf_error_set(err, LF_ECANTCREAT,
                     "%s: is an input of this command; refusing to write an output over it", path);
        goto fail;
    }
    if (!a->direct) {
        remove_stale(a->target);
        if (create_tmp(a, err) != LF_OK)
            goto fail;
    }
    a->fp = fopencookie(a, "w", io);
    if (!a->fp) {
        lf_error_set(err, LF_ECANTCREAT, "%s: cannot open the output stream", path);
        goto fail;
    }
    return a;
fail:
    if (a->fd >= 0)
        close(a->fd);
    if (a->tmp)
        unlink(a->tmp);
    atomic_free(a);
    return NULL;
}

int lf_atomic_check(const char *path, lf_error *err)
{
    struct stat st;
    lf_atomic *a;
    /* an existing device or FIFO is not opened: a FIFO's reader would take
     * the close for the end of the output */
    if (path && *path && strcmp(path, "-") != 0 && stat(path, &st) == 0 &&
        (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode))) {
        if (is_protected(&st))
            return lf_error_set(err, LF_ECANTCREAT,
                                "%s: is an input of this command; refusing to write an output "
                                "over it",
                                path);
        return LF_OK;
    }
    if (!(a = lf_atomic_open(path, err)))
        return LF_ECANTCREAT;
    lf_atomic_abort(a);
    return LF_OK;
}

FILE *lf_atomic_stream(lf_atomic *a) { return a ? a->fp : NULL; }

void lf_atomic_write(lf_atomic *a, const void *data, size_t n)
{
    if (a && n)
        fwrite(data, 1, n, a->fp);
}

int lf_atomic_commit(lf_atomic *a, lf_error *err)
{
    int e = 0;
    const char *stage = "writing";
    if (!a)
        return lf_error_set(err, LF_ECANTCREAT, "no output file");
    if (fflush(a->fp) != 0 || ferror(a->fp))
        e = a->write_errno ? a->write_errno : (errno ? errno : EIO);
    fclose(a->fp); /* the cookie stream: the descriptor stays open */
    a->fp = NULL;
    if (!e && !a->direct && fsync(a->fd) != 0 && errno != EINVAL)
        e = errno, stage = "syncing";
    if (close(a->fd) != 0 && !e && errno != EINTR)
        e = errno, stage = "closing";
    a->fd = -1;
    if (!e && !a->direct) {
        /* the target must still be something it is right to replace */
        struct stat st;
        if (lstat(a->target, &st) == 0 && (!S_ISREG(st.st_mode) || is_protected(&st))) {
            if (S_ISREG(st.st_mode))
                lf_error_set(err, LF_ECANTCREAT,
                             "%s: is an input of this command; refusing to write an output over it",
                             a->path);
            else
                lf_error_set(err, LF_ECANTCREAT,
                             "%s: became a special file while the output was written; it is "
                             "left alone",
                             a->path);
            unlink(a->tmp);
            atomic_free(a);
            return LF_ECANTCREAT;
        }
        if (rename(a->tmp, a->target) != 0)
            e = errno, stage = "renaming";
    }
    if (e) {
        if (a->tmp)
            unlink(a->tmp);
        if (a->direct)
            lf_error_set(err, LF_ECANTCREAT, "%s: cannot write the output: %s (%s; what was "
                                             "written so far is incomplete)",
                         a->path, strerror(e), stage);
        else
            lf_error_set(err, LF_ECANTCREAT,
                         "%s: cannot write the output: %s (%s; nothing was written%s)", a->path,
                         strerror(e), stage, a->had_old ? ", the existing file is unchanged" : "");
        atomic_free(a);
        return LF_ECANTCREAT;
    }
    if (!a->direct) {
        /* make the rename itself durable (best effort) */
        size_t dl;
        const char *base;
        char dir[PATH_MAX];
        split_path(a->target, &dl, &base);
        if (dl < sizeof dir) {
            int dfd;
            memcpy(dir, a->target, dl);
            dir[dl] = '\0';
            dfd = open(dl ? dir : ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
            if (dfd >= 0) {
                (void)fsync(dfd);
                close(dfd);
            }
        }
    }
    atomic_free(a);
    return LF_OK;
}

void lf_atomic_abort(lf_atomic *a)
{
    if (!a)
        return;
    if (a->fp)
        fclose(a->fp);
    if (a->fd >= 0)
        close(a->fd);
    if (a->tmp)
        unlink(a->tmp);
    atomic_free(a);
}

int lf_atomic_write_string(const char *path, const char *text, lf_error *err)
{
    lf_atomic *a = lf_atomic_open(path, err);
    if (!a)
        return LF_ECANTCREAT;
    fputs(text, a->fp);
    return lf_atomic_commit(a, err);
}

int lf_atomic_write_line(const char *path, const char *text, lf_error *err)
{
    lf_atomic *a = lf_atomic_open(path, err);
    if (!a)
        return LF_ECANTCREAT;
    fputs(text, a->fp);
    fputc('\n', a->fp);
    return lf_atomic_commit(a, err);
}
