/* lugrefit — loading the optional parts on first use (core/module.h,
 * lugrefit/modules.h). */
#define _GNU_SOURCE /* dladdr, secure_getenv */
#include "core/module.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/modules.h"

#ifndef LUGREFIT_VERSION
#define LUGREFIT_VERSION "0.0.0"
#endif

/* The folder under the library's own directory that holds the modules. */
#define MODULE_SUBDIR "lugrefit"

enum { IDLE, LOADING, DONE };

/* One module.  state is read and written under lock; table and why are
 * written by the one thread that loads (state LOADING) and read by others
 * once they have seen state DONE under the lock. */
typedef struct {
    const char *name;
    pthread_mutex_t lock;
    pthread_cond_t cond; /* signalled when state becomes DONE */
    int state;           /* IDLE, LOADING, DONE */
    const lf_module_head *table; /* NULL when the load failed */
    char why[900];               /* why it failed */
} slot;

#define SLOT(n) {n, PTHREAD_MUTEX_INITIALIZER, PTHREAD_COND_INITIALIZER, IDLE, NULL, ""}
static slot slots[] = {SLOT("ceres"), SLOT("nlopt"), SLOT("plplot"), SLOT("lapack")};

static slot *find(const char *name)
{
    size_t i;
    for (i = 0; name && i < sizeof slots / sizeof *slots; i++)
        if (strcmp(slots[i].name, name) == 0)
            return &slots[i];
    return NULL;
}

int lf_module_dir(char *buf, size_t size, lf_error *err)
{
    Dl_info info;
    const char *env = secure_getenv("LUGREFIT_MODULE_DIR"), *slash;
    int n;
    if (!buf || size == 0)
        return lf_error_set(err, LF_EINTERNAL, "the modules folder: no buffer to write it to (an internal error)");
    if (env && *env) {
        n = snprintf(buf, size, "%s", env);
    } else {
        if (!dladdr((const void *)&lf_module_dir, &info) || !info.dli_fname || !*info.dli_fname)
            return lf_error_set(err, LF_EINTERNAL,
                                "cannot find the lugrefit library's own file (dladdr failed), "
                                "so not its modules either");
        slash = strrchr(info.dli_fname, '/');
        if (slash)
            n = snprintf(buf, size, "%.*s/" MODULE_SUBDIR, (int)(slash - info.dli_fname),
                         info.dli_fname);
        else /* a library opened without a folder (dlopen("liblugrefit.so.0")) */
            n = snprintf(buf, size, "./" MODULE_SUBDIR);
    }
    if (n < 0 || (size_t)n >= size)
        return lf_error_set(err, LF_EINTERNAL, "the module folder's name is too long");
    return LF_OK;
}

/* Formats s->why (a long folder name is cut short, not overrun). */
static void set_why(slot *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void set_why(slot *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->why, sizeof s->why, fmt, ap);
    va_end(ap);
}

/* Opens dir/lugrefit-NAME.so and checks its head; fills s (state LOADING,
 * by the thread that set it). */
static void load(slot *s)
{
    char dir[2048], path[2100];
    const char *env = secure_getenv("LUGREFIT_MODULE_DIR");
    void *h;
    const lf_module_head *head;
    lf_error e;
    if (lf_module_dir(dir, sizeof dir, &e) != LF_OK) {
        set_why(s, "lugrefit-%s.so: %s", s->name, e.msg);
        return;
    }
    snprintf(path, sizeof path, "%s/lugrefit-%s.so", dir, s->name);
    dlerror();
    if (!(h = dlopen(path, RTLD_LAZY | RTLD_LOCAL))) {
        const char *why = dlerror();
        set_why(s, "%s cannot be loaded (%s); %s", path, why ? why : "no reason given",
                env && *env ? "LUGREFIT_MODULE_DIR names that folder"
                            : "modules are built and installed with the library, in the "
                              "folder 'lugrefit' beside its file");
        return;
    }
    head = (const lf_module_head *)dlsym(h, "lf_module_table");
    if (!head) {
        set_why(s, "%s is not a lugrefit module", path);
    } else if (head->abi != LF_MODULE_ABI || !head->name || strcmp(head->name, s->name) != 0 ||
               !head->version || strcmp(head->version, LUGREFIT_VERSION) != 0) {
        set_why(s,
                "%s does not match this library (module '%s' %s, ABI %u; library %s, ABI %u): "
                "reinstall lugrefit",
                path, head->name ? head->name : "?", head->version ? head->version : "?",
                head->abi, LUGREFIT_VERSION, LF_MODULE_ABI);
    } else {
        s->table = head;
        return;
    }
    dlclose(h);
}

/* Ends the load of a slot in state LOADING. */
static void finish(slot *s)
{
    pthread_mutex_lock(&s->lock);
    s->state = DONE;
    pthread_cond_broadcast(&s->cond);
    pthread_mutex_unlock(&s->lock);
}

/* fork: a child of a process in which a thread is inside dlopen may find
 * the loader half-way (a module mapped, its dependencies not relocated:
 * "undefined symbol" in the child).  So fork waits for the loads under way
 * to end, holding every slot's lock across it. */
static void fork_prepare(void)
{
    size_t i;
    for (i = 0; i < sizeof slots / sizeof *slots; i++) {
        pthread_mutex_lock(&slots[i].lock);
        while (slots[i].state == LOADING)
            pthread_cond_wait(&slots[i].cond, &slots[i].lock);
    }
}

static void fork_parent(void)
{
    size_t i = sizeof slots / sizeof *slots;
    while (i-- > 0)
        pthread_mutex_unlock(&slots[i].lock);
}

static void fork_child(void)
{
    size_t i;
    for (i = 0; i < sizeof slots / sizeof *slots; i++) {
        pthread_mutex_init(&slots[i].lock, NULL);
        pthread_cond_init(&slots[i].cond, NULL);
    }
}

static pthread_once_t atfork_once = PTHREAD_ONCE_INIT;
static int atfork_ok;
static void atfork_init(void)
{
    atfork_ok = pthread_atfork(fork_prepare, fork_parent, fork_child) == 0;
}

/* Loads s if nobody has; waits for a load under way (a prefetch). */
static void ensure(slot *s)
{
    int mine = 0;
    pthread_once(&atfork_once, atfork_init);
    pthread_mutex_lock(&s->lock);
    while (s->state == LOADING)
        pthread_cond_wait(&s->cond, &s->lock);
    if (s->state == IDLE) {
        s->state = LOADING;
        mine = 1;
    }
    pthread_mutex_unlock(&s->lock);
    if (mine) {
        load(s);
        finish(s);
    }
}

int lf_module_load(const char *name, size_t size, const char *what, const void **table,
                   lf_error *err)
{
    slot *s = find(name);
    int ok;
    if (!s || !table || !what)
        return lf_error_set(err, LF_EINTERNAL, "loading module '%s': an unknown module or a missing argument (an internal error)",
                            name ? name : "(null)");
    ensure(s);
    ok = s->table && s->table->size == size;
    /* written under the lock: callers keep it in a global that other
     * threads read after their own call */
    pthread_mutex_lock(&s->lock);
    *table = ok ? s->table : NULL;
    pthread_mutex_unlock(&s->lock);
    if (ok)
        return LF_OK;
    if (s->table)
        return lf_error_set(err, LF_EINTERNAL,
                            "%s: the module lugrefit-%s.so has a table of %zu bytes, this "
                            "library expects %zu: reinstall lugrefit",
                            what, name, s->table->size, size);
    return lf_error_set(err, LF_EINTERNAL, "%s: module %s", what, s->why);
}

/* ------------------------------------------------ lugrefit/modules.h */

int lf_module_check(const char *name, lf_error *err)
{
    slot *s = find(name);
    if (!s)
        return lf_error_set(err, LF_EUSAGE,
                            "lf_module_check: no module '%s' (ceres, nlopt, plplot, lapack)",
                            name ? name : "(null)");
    ensure(s);
    if (s->table)
        return LF_OK;
    return lf_error_set(err, LF_EINTERNAL, "module %s", s->why);
}

static void *prefetch_main(void *arg)
{
    load(arg);
    finish(arg);
    return NULL;
}

void lf_module_prefetch(const char *name)
{
    slot *s = find(name);
    pthread_attr_t attr;
    pthread_t t;
    if (!s || pthread_once(&atfork_once, atfork_init) != 0 || !atfork_ok)
        return;
    pthread_mutex_lock(&s->lock);
    if (s->state == IDLE && pthread_attr_init(&attr) == 0) {
        s->state = LOADING;
        if (pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED) != 0 ||
            pthread_create(&t, &attr, prefetch_main, s) != 0)
            s->state = IDLE; /* the first use loads it */
        pthread_attr_destroy(&attr);
    }
    pthread_mutex_unlock(&s->lock);
}
