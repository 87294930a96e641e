/* lugrefit effects — the effects catalogue: the base LuGre model, then each
 * effect (built in or from a --plugin) with its equations and parameters. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "common.h"
#include "lugrefit/effect.h"

static const char base_equations[] =
    "dz/dt = v - sigma0*|v|*z/g(v),   g(v) = Fc + (Fs - Fc)*exp(-(v/vs)^2)\n"
    "F     = sigma0*z + sigma1*dz/dt + sigma2*v";

static void help(void)
{
    printf("usage: lugrefit effects [NAME...] [--json] [--plugin FILE.so ...]\n\n"
           "Prints the effects catalogue: the LuGre base model first, then every effect\n"
           "that can be added to it in a model string (\"lugre+thermal+offset\") with its\n"
           "physical meaning, equations and parameters (name, SI unit, bounds, the null\n"
           "value at which the effect vanishes, a typical value, meaning).  Effects from\n"
           "plugins loaded with --plugin are listed after the built-in ones.\n\n"
           "  NAME...     print only these effects (\"lugre\": the base model)\n"
           "  --json      print one JSON document on stdout:\n"
           "              {\"base\": {\"name\": \"lugre\", \"equations\": …, \"parameters\": […]},\n"
           "               \"effects\": [{\"name\": …, \"summary\": …, \"equations\": …,\n"
           "                 \"explanation\": …, \"states\": n, \"source\": \"built-in\"|\"plugin\",\n"
           "                 \"parameters\": [{\"name\": …, \"unit\": …, \"lo\": …, \"hi\": …,\n"
           "                   \"null\": …, \"typical\": …, \"positive\": bool,\n"
           "                   \"meaning\": …}]}]}\n"
           "              (an unbounded bound is null)\n"
           "  --plugin FILE.so  load a user's effects (a shared object exporting\n"
           "              lugrefit_plugin_register); may be repeated\n\n"
           "examples:\n"
           "  lugrefit effects\n"
           "  lugrefit effects thermal\n"
           "  lugrefit effects --plugin ./ripple.so --json\n");
}

/* ---- JSON ------------------------------------------------------------- */

static void json_str(const char *s)
{
    const unsigned char *p = (const unsigned char *)(s ? s : "");
    putchar('"');
    for (; *p; p++) {
        switch (*p) {
        case '"': fputs("\\\"", stdout); break;
        case '\\': fputs("\\\\", stdout); break;
        case '\n': fputs("\\n", stdout); break;
        case '\t': fputs("\\t", stdout); break;
        case '\r': fputs("\\r", stdout); break;
        default:
            if (*p < 0x20)
                printf("\\u%04x", *p);
            else
                putchar(*p);
        }
    }
    putchar('"');
}

static void json_num(double x)
{
    if (isfinite(x))
        printf("%.17g", x);
    else
        fputs("null", stdout);
}

static void json_params(const lf_param_info *pi, size_t np, int with_null)
{
    size_t j;
    putchar('[');
    for (j = 0; j < np; j++) {
        const lf_param_info *q = &pi[j];
        printf("%s{\"name\": ", j ? ", " : "");
        json_str(q->name);
        fputs(", \"unit\": ", stdout);
        json_str(q->unit);
        fputs(", \"lo\": ", stdout);
        json_num(q->lo);
        fputs(", \"hi\": ", stdout);
        json_num(q->hi);
        if (with_null) {
            fputs(", \"null\": ", stdout);
            json_num(q->null_value);
        }
        fputs(", \"typical\": ", stdout);
        json_num(q->typical);
        printf(", \"positive\": %s, \"meaning\": ", q->positive ? "true" : "false");
        json_str(q->meaning);
        putchar('}');
    }
    putchar(']');
}

static void json_effect(const lf_effect_type *e, int builtin)
{
    fputs("{\"name\": ", stdout);
    json_str(e->name);
    fputs(", \"summary\": ", stdout);
    json_str(e->summary);
    fputs(", \"equations\": ", stdout);
    json_str(e->equations);
    fputs(", \"explanation\": ", stdout);
    json_str(e->explanation);
    printf(", \"states\": %zu, \"source\": \"%s\", \"parameters\": ", e->nstate,
           builtin ? "built-in" : "plugin");
    json_params(e->param, e->np, 1);
    putchar('}');
}

/* ---- text ------------------------------------------------------------- */

static void text_indented(const char *s)
{
    const char *p = s ? s : "";
    while (*p) {
        size_t n = strcspn(p, "\n");
        printf("    %.*s\n", (int)n, p);
        p += n;
        if (*p == '\n')
            p++;
    }
}

static void fmt_num(char *buf, size_t size, double x)
{
    if (isinf(x))
        snprintf(buf, size, "%sinf", x < 0 ? "-" : "");
    else
        snprintf(buf, size, "%.6g", x);
}

static void text_params(const lf_param_info *pi, size_t np, int with_null)
{
    size_t j;
    int wn = 9, wu = 4, wb = 6;
    char b[96], lo[32], hi[32], nv[32], ty[32];
    for (j = 0; j < np; j++) {
        int l;
        if ((l = (int)strlen(pi[j].name)) > wn)
            wn = l;
        if ((l = (int)strlen(pi[j].unit)) > wu)
            wu = l;
        fmt_num(lo, sizeof lo, pi[j].lo);
        fmt_num(hi, sizeof hi, pi[j].hi);
        if ((l = snprintf(b, sizeof b, "[%s, %s]", lo, hi)) > wb)
            wb = l;
    }
    if (with_null)
        printf("    %-*s  %-*s  %-*s  %-9s  %-9s  %s\n", wn, "parameter", wu, "unit", wb,
               "bounds", "null", "typical", "meaning");
    else
        printf("    %-*s  %-*s  %-*s  %-9s  %s\n", wn, "parameter", wu, "unit", wb, "bounds",
               "typical", "meaning");
    for (j = 0; j < np; j++) {
        const lf_param_info *q = &pi[j];
        fmt_num(lo, sizeof lo, q->lo);
        fmt_num(hi, sizeof hi, q->hi);
        fmt_num(nv, sizeof nv, q->null_value);
        fmt_num(ty, sizeof ty, q->typical);
        snprintf(b, sizeof b, "[%s, %s]", lo, hi);
        if (with_null)
            printf("    %-*s  %-*s  %-*s  %-9s  %-9s  %s%s\n", wn, q->name, wu, q->unit, wb, b,
                   nv, ty, q->meaning ? q->meaning : "", q->positive ? " (> 0)" : "");
        else
            printf("    %-*s  %-*s  %-*s  %-9s  %s%s\n", wn, q->name, wu, q->unit, wb, b, ty,
                   q->meaning ? q->meaning : "", q->positive ? " (> 0)" : "");
    }
}

static void text_effect(const lf_effect_type *e, int builtin)
{
    printf("%s%s — %s\n", e->name, builtin ? "" : " [plugin]", e->summary ? e->summary : "");
    text_indented(e->equations);
    if (e->np)
        text_params(e->param, e->np, 1);
    if (e->nstate)
        printf("    (%zu internal state%s)\n", e->nstate, e->nstate == 1 ? "" : "s");
    putchar('\n');
}

static int wanted(const char *const *names, size_t n, const char *name)
{
    size_t q;
    for (q = 0; q < n; q++)
        if (strcmp(names[q], name) == 0)
            return 1;
    return 0;
}

int cmd_effects(int argc, char **argv)
{
    lf_error err = {0};
    lf_registry *own = NULL, *builtin_only = NULL;
    const lf_registry *reg;
    lf_model *base = NULL;
    const char *names[64];
    int json = 0, i, rc = LF_OK, first = 1, want_base;
    size_t k, n, nplug = 0, nnames = 0, q;

    for (i = 1; i < argc; i++) {
        if (tool_is_help(argv[i])) {
            help();
            return 0;
        }
        if (tool_flag(argv, i, "--json")) {
            json = 1;
            continue;
        }
        if (argv[i][0] == '-' && argv[i][1] != '\0')
            return tool_usage_error("effects", "unknown option '%s'", argv[i]);
        if (nnames >= sizeof names / sizeof *names)
            return tool_usage_error("effects", "too many effect names");
        names[nnames++] = argv[i];
    }

    reg = tool_registry();
    if (!reg && !(reg = own = lf_registry_alloc(&err))) {
        rc = tool_fail(&err);
        goto done;
    }
    if (!(builtin_only = lf_registry_alloc(&err)) || !(base = lf_model_alloc("lugre", &err))) {
        rc = tool_fail(&err);
        goto done;
    }
    n = lf_registry_count(reg);
    for (q = 0; q < nnames; q++)
        if (strcmp(names[q], "lugre") != 0 && !lf_registry_find(reg, names[q])) {
            char list[1024];
            size_t len = 0;
            list[0] = '\0';
            for (k = 0; k < n && len < sizeof list; k++) {
                int w = snprintf(list + len, sizeof list - len, "%s%s", k ? ", " : "",
                                 lf_registry_get(reg, k)->name);
                if (w < 0)
                    break;
                len += (size_t)w;
            }
            rc = tool_usage_error("effects", "unknown effect '%s' (known: %s)", names[q], list);
            goto done;
        }
    want_base = !nnames || wanted(names, nnames, "lugre");
    for (k = 0; k < n; k++)
        if (!lf_registry_find(builtin_only, lf_registry_get(reg, k)->name))
            nplug++;

    if (json) {
        fputs("{\"base\": {\"name\": \"lugre\", \"equations\": ", stdout);
        json_str(base_equations);
        fputs(", \"parameters\": ", stdout);
        json_params(base->param, base->np, 0);
        fputs("}, \"effects\": [", stdout);
        for (k = 0; k < n; k++) {
            const lf_effect_type *e = lf_registry_get(reg, k);
            if (nnames && !wanted(names, nnames, e->name))
                continue;
            if (!first)
                fputs(", ", stdout);
            first = 0;
            json_effect(e, lf_registry_find(builtin_only, e->name) != NULL);
        }
        fputs("]}\n", stdout);
        goto done;
    }

    if (want_base) {
        printf("lugre — the LuGre base model (every model has these parameters, SI)\n");
        text_indented(base_equations);
        text_params(base->param, base->np, 0);
        putchar('\n');
    }
    if (!nnames) {
        printf("Effects: add them to the base in a model string, lugre+EFFECT[+EFFECT...]\n"
               "(e.g. --model lugre+thermal+offset).  Each effect's parameters follow the base\n"
               "ones; at its null value an effect vanishes exactly.  %zu built in",
               n - nplug);
        if (nplug)
            printf(", %zu from plugins", nplug);
        printf(".\n\n");
    }
    for (k = 0; k < n; k++) {
        const lf_effect_type *e = lf_registry_get(reg, k);
        if (nnames && !wanted(names, nnames, e->name))
            continue;
        text_effect(e, lf_registry_find(builtin_only, e->name) != NULL);
    }

done:
    lf_model_free(base);
    lf_registry_free(builtin_only);
    lf_registry_free(own);
    return rc;
}
