/* lugrefit — effect registries: the built-in catalogue and plugins. */
#include "lugrefit/effect.h"

#include <dlfcn.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "model/effects/catalogue.h"
#include "model/registry_priv.h"

#define LF_EFFECT_ADDR_(id) &lf_effect_##id,
static const lf_effect_type *const builtins[] = {LF_EFFECT_CATALOGUE(LF_EFFECT_ADDR_)};
#undef LF_EFFECT_ADDR_
#define NBUILTIN (sizeof builtins / sizeof *builtins)

#define MAX_EFFECTS 64
#define MAX_PLUGINS 16

struct lf_registry {
    const lf_effect_type *type[MAX_EFFECTS];
    size_t n;
    void *handle[MAX_PLUGINS];
    size_t nhandle;
};

const lf_effect_type *lf_builtin_effect_find(const char *name)
{
    size_t i;
    for (i = 0; i < NBUILTIN; i++)
        if (strcmp(builtins[i]->name, name) == 0)
            return builtins[i];
    return NULL;
}

void lf_registry_names(const lf_registry *reg, char *buf, size_t size)
{
    size_t i, n = reg ? reg->n : NBUILTIN, len = 0;
    if (!size)
        return;
    buf[0] = '\0';
    for (i = 0; i < n; i++) {
        const lf_effect_type *e = reg ? reg->type[i] : builtins[i];
        int w = snprintf(buf + len, size - len, "%s%s", i ? ", " : "", e->name);
        if (w < 0 || (size_t)w >= size - len)
            return;
        len += (size_t)w;
    }
}

static int valid_name(const char *s)
{
    size_t i;
    if (!s || !*s || strlen(s) > 40)
        return 0;
    for (i = 0; s[i]; i++)
        if (!((s[i] >= 'a' && s[i] <= 'z') || (s[i] >= '0' && s[i] <= '9') || s[i] == '-' ||
              s[i] == '_'))
            return 0;
    return 1;
}

int lf_registry_add(lf_registry *reg, const lf_effect_type *e, lf_error *err)
{
    size_t i, j;
    if (!reg || !e)
        return lf_error_set(err, LF_EINTERNAL, "lf_registry_add: NULL argument");
    if (e->abi < LF_EFFECT_ABI_MIN || e->abi > LF_EFFECT_ABI)
        return lf_error_set(err, LF_EUSAGE,
                            "effect '%s' was built for effect ABI %d; this lugrefit accepts "
                            "%d to %d",
                            e->name ? e->name : "?", e->abi, LF_EFFECT_ABI_MIN, LF_EFFECT_ABI);
    if (!valid_name(e->name))
        return lf_error_set(err, LF_EUSAGE,
                            "effect name '%s' must be 1-40 characters of a-z, 0-9, '-', '_'",
                            e->name ? e->name : "(null)");
    if (lf_registry_find(reg, e->name))
        return lf_error_set(err, LF_EUSAGE, "an effect named '%s' is already registered",
                            e->name);
    if (e->nstate > LF_EFFECT_MAX_STATES || (e->np && !e->param) ||
        e->np > LF_MODEL_MAX_PARAMS - LF_P_NBASE)
        return lf_error_set(err, LF_EUSAGE, "effect '%s': inconsistent sizes", e->name);
    for (j = 0; j < e->np; j++) {
        const lf_param_info *p = &e->param[j];
        if (!p->name || !p->unit)
            return lf_error_set(err, LF_EUSAGE, "effect '%s': parameter %zu has no name/unit",
                                e->name, j + 1);
        if (!(p->lo <= p->null_value && p->null_value <= p->hi) ||
            !(p->lo <= p->typical && p->typical <= p->hi))
            return lf_error_set(err, LF_EUSAGE,
                                "effect '%s': parameter %s: null value and typical value must "
                                "lie inside [lo, hi]",
                                e->name, p->name);
    }
    if (reg->n >= MAX_EFFECTS)
        return lf_error_set(err, LF_EUSAGE, "too many effects registered");
    for (i = 0; i < reg->n; i++)
        for (j = 0; j < e->np; j++) {
            size_t k;
            for (k = 0; k < reg->type[i]->np; k++)
                if (strcmp(reg->type[i]->param[k].name, e->param[j].name) == 0)
                    return lf_error_set(err, LF_EUSAGE,
                                        "effect '%s': parameter name '%s' is already used by "
                                        "effect '%s'",
                                        e->name, e->param[j].name, reg->type[i]->name);
        }
    reg->type[reg->n++] = e;
    return LF_OK;
}

lf_registry *lf_registry_alloc(lf_error *err)
{
    lf_registry *reg = calloc(1, sizeof *reg);
    size_t i;
    if (!reg) {
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    for (i = 0; i < NBUILTIN; i++)
        if (lf_registry_add(reg, builtins[i], err) != LF_OK) {
            free(reg);
            return NULL;
        }
    return reg;
}

void lf_registry_free(lf_registry *reg)
{
    size_t i;
    if (!reg)
        return;
    for (i = 0; i < reg->nhandle; i++)
        dlclose(reg->handle[i]);
    free(reg);
}

int lf_registry_load_plugin(lf_registry *reg, const char *path, lf_error *err)
{
    typedef int (*reg_fn)(lf_registry *, lf_error *);
    char local[4096];
    const char *file = path;
    void *h;
    reg_fn fn;
    int rc;
    size_t before;
    if (!reg || !path)
        return lf_error_set(err, LF_EINTERNAL, "lf_registry_load_plugin: NULL argument");
    if (reg->nhandle >= MAX_PLUGINS)
        return lf_error_set(err, LF_EUSAGE, "at most %d plugins", MAX_PLUGINS);
    /* Only the file named is loaded: dlopen searches the library path
     * (LD_LIBRARY_PATH, /usr/lib, ...) for a name without a slash, so such
     * a name is taken relative to the current directory, as every other
     * file argument is.  It must be a regular file (not a FIFO to block
     * on, not a device). */
    {
        struct stat st;
        if (!strchr(path, '/')) {
            size_t n = strlen(path);
            if (n + 3 > sizeof local)
                return lf_error_set(err, LF_ENOINPUT, "%.200s...: the plugin's name is too long",
                                    path);
            memcpy(local, "./", 2);
            memcpy(local + 2, path, n + 1);
            file = local;
        }
        if (stat(file, &st) != 0)
            return lf_error_set(err, LF_ENOINPUT, "%s: cannot load the plugin: %s", path,
                                strerror(errno));
        if (!S_ISREG(st.st_mode))
            return lf_error_set(err, LF_ENOINPUT,
                                "%s: cannot load the plugin: not a regular file (a plugin is a "
                                "shared object, FILE.so)",
                                path);
    }
    h = dlopen(file, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *why = dlerror();
        return lf_error_set(err, LF_ENOINPUT, "%s: cannot load the plugin: %s", path,
                            why ? why : "unknown error");
    }
    *(void **)(&fn) = dlsym(h, "lugrefit_plugin_register");
    if (!fn) {
        dlclose(h);
        return lf_error_set(err, LF_EUSAGE,
                            "%s: not a lugrefit plugin (no function lugrefit_plugin_register)",
                            path);
    }
    before = reg->n;
    rc = fn(reg, err);
    if (rc != LF_OK) {
        reg->n = before;
        dlclose(h);
        if (err)
            lf_error_prefix(err, path);
        return rc == LF_OK ? LF_EUSAGE : rc;
    }
    reg->handle[reg->nhandle++] = h;
    return LF_OK;
}

size_t lf_registry_count(const lf_registry *reg) { return reg ? reg->n : 0; }

const lf_effect_type *lf_registry_get(const lf_registry *reg, size_t i)
{
    return reg && i < reg->n ? reg->type[i] : NULL;
}

const lf_effect_type *lf_registry_find(const lf_registry *reg, const char *name)
{
    size_t i;
    if (!reg || !name)
        return NULL;
    for (i = 0; i < reg->n; i++)
        if (strcmp(reg->type[i]->name, name) == 0)
            return reg->type[i];
    return NULL;
}
