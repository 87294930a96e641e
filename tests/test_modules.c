/* The modules loaded on first use (lugrefit/modules.h, lib/core/module.c):
 * each of the four loads from the build tree and its table matches; names
 * that are not modules are usage errors; a module missing from the folder
 * LUGREFIT_MODULE_DIR names is LF_EINTERNAL naming the file and the
 * loader's reason, and is remembered; a prefetch and first uses from
 * several threads at once all see one load; a child forked while a
 * prefetch runs finds the module loaded (fork waits for the load), neither
 * half-loaded ("undefined symbol") nor waiting forever; the
 * loaded Ceres backend solves a problem through lf_lsq_ceres.
 *
 * The tests that change the environment or fork run in child processes
 * (fork), since a module's state is the process's. */
#include "testutil.h"

#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/module.h"
#include "fit/lsq.h"
#include "lugrefit/modules.h"

/* Runs fn in a forked child with a time limit; returns its exit status
 * (128 + signal when it was killed). */
static int in_child(int (*fn)(void), unsigned seconds)
{
    int st = 0;
    pid_t pid = fork();
    if (pid == 0) {
        alarm(seconds);
        _exit(fn());
    }
    if (pid < 0 || waitpid(pid, &st, 0) != pid)
        return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

static int child_missing(void)
{
    lf_error err = {0};
    const void *t = (const void *)1;
    char dir[4096];
    if (setenv("LUGREFIT_MODULE_DIR", "/nonexistent-lugrefit-modules", 1) != 0)
        return 10;
    if (lf_module_dir(dir, sizeof dir, &err) != LF_OK ||
        strcmp(dir, "/nonexistent-lugrefit-modules") != 0)
        return 11;
    if (lf_module_check("lapack", &err) != LF_EINTERNAL)
        return 12;
    if (!strstr(err.msg, "/nonexistent-lugrefit-modules/lugrefit-lapack.so cannot be loaded") ||
        !strstr(err.msg, "No such file") || !strstr(err.msg, "LUGREFIT_MODULE_DIR"))
        return 13;
    /* the library's own entry: the caller's words first, *table NULL */
    if (lf_module_load("lapack", sizeof(lf_module_head), "the test", &t, &err) != LF_EINTERNAL ||
        t != NULL || strncmp(err.msg, "the test: module ", 17) != 0)
        return 14;
    /* remembered: the folder is not looked at again */
    if (setenv("LUGREFIT_MODULE_DIR", "", 1) != 0 || lf_module_check("lapack", &err) != LF_EINTERNAL)
        return 15;
    /* the others are separate */
    if (lf_module_check("nlopt", &err) != LF_OK)
        return 16;
    return 0;
}

static void test_missing_module(void **state)
{
    (void)state;
    assert_int_equal(in_child(child_missing, 60), 0);
}

static void test_names(void **state)
{
    lf_error err = {0};
    const void *t = NULL;
    (void)state;
    assert_int_equal(lf_module_check("nope", &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "no module 'nope'"));
    assert_int_equal(lf_module_check(NULL, &err), LF_EUSAGE);
    assert_int_equal(lf_module_check("nope", NULL), LF_EUSAGE);
    assert_int_equal(lf_module_load("nope", 8, "x", &t, &err), LF_EINTERNAL);
    lf_module_prefetch("nope"); /* no effect */
    lf_module_prefetch(NULL);
}

static void test_each_loads(void **state)
{
    static const char *const names[] = {"ceres", "nlopt", "plplot", "lapack"};
    lf_error err = {0};
    const void *t = NULL;
    char dir[4096], want[4200];
    size_t i;
    (void)state;
    assert_int_equal(lf_module_dir(dir, sizeof dir, &err), LF_OK);
    snprintf(want, sizeof want, "%s/lib/lugrefit", tu_bindir());
    assert_string_equal(dir, want);
    for (i = 0; i < 4; i++) {
        assert_int_equal(lf_module_check(names[i], &err), LF_OK);
        assert_int_equal(lf_module_load(names[i], sizeof(lf_module_head), "x", &t, &err),
                         LF_EINTERNAL); /* the wrong size is refused */
        assert_non_null(strstr(err.msg, "reinstall"));
        assert_null(t);
    }
    assert_int_equal(lf_module_load("ceres", sizeof(lf_lsq_ceres_module), "x", &t, &err), LF_OK);
    assert_non_null(t);
    assert_string_equal(((const lf_module_head *)t)->name, "ceres");
    assert_string_equal(((const lf_module_head *)t)->version, lf_version());
    assert_int_equal(lf_module_dir(dir, 4, &err), LF_EINTERNAL); /* too small */
}

/* The loaded backend works: min (u - 3)² through lf_lsq_ceres. */
static int parabola(void *ctx, const double *u, double *r, double *J)
{
    (void)ctx;
    if (r)
        r[0] = u[0] - 3.0;
    if (J)
        J[0] = 1.0;
    return 0;
}

static void test_ceres_through_module(void **state)
{
    double lo = -10, hi = 10, u = 0;
    lf_lsq_problem pb = {1, 1, &lo, &hi, parabola, NULL};
    lf_lsq_options opt;
    lf_lsq_summary s;
    lf_error err = {0};
    (void)state;
    lf_lsq_default_options(&opt);
    assert_int_equal(lf_lsq_ceres(&pb, &opt, &u, &s, &err), LF_OK);
    assert_true(fabs(u - 3.0) < 1e-10);
    assert_int_equal(lf_lsq_nlopt(&pb, "LN_BOBYQA", &opt, &u, &s, &err), LF_OK);
    assert_true(fabs(u - 3.0) < 1e-6);
}

static void *check_thread(void *arg)
{
    lf_error err;
    *(int *)arg = lf_module_check("ceres", &err);
    return NULL;
}

static int child_threads(void)
{
    pthread_t th[4];
    int rc[4] = {-1, -1, -1, -1}, i;
    const void *t1 = NULL, *t2 = NULL;
    lf_error err;
    lf_module_prefetch("ceres");
    lf_module_prefetch("ceres"); /* a second prefetch: no effect */
    for (i = 0; i < 4; i++)
        if (pthread_create(&th[i], NULL, check_thread, &rc[i]) != 0)
            return 20;
    for (i = 0; i < 4; i++)
        pthread_join(th[i], NULL);
    for (i = 0; i < 4; i++)
        if (rc[i] != LF_OK)
            return 21;
    if (lf_module_load("ceres", sizeof(lf_lsq_ceres_module), "x", &t1, &err) != LF_OK ||
        lf_module_load("ceres", sizeof(lf_lsq_ceres_module), "x", &t2, &err) != LF_OK || t1 != t2)
        return 22;
    return 0;
}

static void test_prefetch_and_threads(void **state)
{
    (void)state;
    assert_int_equal(in_child(child_threads, 60), 0);
}

static int grandchild_check(void)
{
    lf_error err;
    if (lf_module_check("plplot", &err) == LF_OK)
        return 0;
    fprintf(stderr, "grandchild: %s\n", err.msg);
    return 30;
}

static int child_fork_during_prefetch(void)
{
    lf_error err;
    int rc;
    lf_module_prefetch("plplot");
    rc = in_child(grandchild_check, 30); /* forked at once, most likely mid-load */
    if (rc != 0)
        return rc == 128 + SIGALRM ? 31 : rc;
    return lf_module_check("plplot", &err) == LF_OK ? 0 : 32;
}

static void test_fork_during_prefetch(void **state)
{
    (void)state;
    assert_int_equal(in_child(child_fork_during_prefetch, 60), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_missing_module),       cmocka_unit_test(test_names),
        cmocka_unit_test(test_prefetch_and_threads), cmocka_unit_test(test_fork_during_prefetch),
        cmocka_unit_test(test_each_loads),           cmocka_unit_test(test_ceres_through_module),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
