/* lugrefit — lugrefit export: parameter files and code that simulators run
 * (see export.h).  The code templates live in lib/device/export/ and are
 * embedded at build time (embed.cmake); so is the FMU's binary. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "device/export/lfx.h"
#include "device/priv.h"
#include "io/sha256.h"
#include "lugrefit/atomic.h"
#include "lugrefit/export.h"
#include "lugrefit/units.h"

extern const unsigned char lf_embed_lfx_h[], lf_embed_fmu_runtime_c[], lf_embed_lf_fmi2_h[],
    lf_embed_LuGre_cpp_in[], lf_embed_lugre_m_in[], lf_embed_lf_fmu_runtime_so[];
extern const size_t lf_embed_lfx_h_size, lf_embed_fmu_runtime_c_size, lf_embed_lf_fmi2_h_size,
    lf_embed_LuGre_cpp_in_size, lf_embed_lugre_m_in_size, lf_embed_lf_fmu_runtime_so_size;

#define TXT(sym) ((const char *)(sym))

/* x as the shortest decimal that reads back as the same double (a
 * temporary that lives until the end of the enclosing block) */
#define NUM(x) lf_format_double((char[32]){0}, 32, (x))

/* ---- a growing string ----------------------------------------------------- */

typedef struct sb {
    char *s;
    size_t n, cap;
    int oom;
} sb;

static void sb_putn(sb *b, const char *t, size_t n)
{
    if (b->oom)
        return;
    if (b->n + n + 1 > b->cap) {
        size_t nc = b->cap ? b->cap : 4096;
        char *ns;
        while (nc < b->n + n + 1)
            nc *= 2;
        if (!(ns = realloc(b->s, nc))) {
            b->oom = 1;
            return;
        }
        b->s = ns;
        b->cap = nc;
    }
    memcpy(b->s + b->n, t, n);
    b->n += n;
    b->s[b->n] = '\0';
}

static void sb_puts(sb *b, const char *t) { sb_putn(b, t, strlen(t)); }

static void sb_printf(sb *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void sb_printf(sb *b, const char *fmt, ...)
{
    char tmp[2048];
    va_list ap;
    int n;
    va_start(ap, fmt);
    n = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (n < 0)
        return;
    if ((size_t)n < sizeof tmp) {
        sb_putn(b, tmp, (size_t)n);
    } else {
        char *big = malloc((size_t)n + 1);
        if (!big) {
            b->oom = 1;
            return;
        }
        va_start(ap, fmt);
        vsnprintf(big, (size_t)n + 1, fmt, ap);
        va_end(ap);
        sb_putn(b, big, (size_t)n);
        free(big);
    }
}

/* appends text with every `from` replaced by `to` */
static void sb_put_replaced(sb *b, const char *text, size_t n, const char *const *from,
                            const char *const *to, size_t nrep)
{
    size_t i = 0, k;
    while (i < n) {
        for (k = 0; k < nrep; k++) {
            size_t fl = strlen(from[k]);
            if (i + fl <= n && strncmp(text + i, from[k], fl) == 0) {
                sb_puts(b, to[k]);
                i += fl;
                break;
            }
        }
        if (k == nrep)
            sb_putn(b, text + i++, 1);
    }
}

/* ---- what is exported -------------------------------------------------- */

typedef struct xp {
    const lf_device *d;
    const lf_paramset *ps; /* the friction element */
    lfx_params p;
    char name[128];        /* NAME */
    char uname[128];       /* NAME in capitals */
    const char *source;
    char guid[40];
} xp;

/* the exported set as lfx parameters; LF_EUSAGE for what lfx cannot step */
static int to_lfx(const lf_paramset *ps, lfx_params *p, lf_error *err)
{
    const lf_model *m = ps->model;
    size_t k, j;
    int rc;
    if ((rc = lf_device_check_causal(m, err)) != LF_OK)
        return rc;
    memset(p, 0, sizeof *p);
    p->delta = 2.0;
    p->alpha = 1.0;
    p->tau = 60.0;
    for (j = 0; j < LF_P_NBASE; j++)
        *lfx_param_slot(p, (int)j) = ps->value[j];
    for (k = 0; k < m->n_effects; k++) {
        const lf_effect_type *e = m->etype[k];
        int bit;
        for (bit = 0; bit < 10; bit++)
            if (strcmp(lfx_effect_name(bit), e->name) == 0)
                break;
        if (bit == 10)
            return lf_error_set(err, LF_EUSAGE,
                                "effect '%s' is not part of the code exports (they carry the "
                                "built-in catalogue's causal effects; a plugin's code cannot be "
                                "exported): export json/csv/ssv, or refit without it",
                                e->name);
        p->effects |= 1u << bit;
        for (j = 0; j < e->np; j++) {
            int i;
            for (i = LF_P_NBASE; i < LFX_NPARAMS; i++)
                if (strcmp(lfx_param_name(i), e->param[j].name) == 0)
                    break;
            if (i == LFX_NPARAMS)
                return lf_error_set(err, LF_EINTERNAL, "export: no slot for parameter '%s'",
                                    e->param[j].name);
            *lfx_param_slot(p, i) = ps->value[m->eoffset[k] + j];
        }
    }
    return LF_OK;
}

/* the unit of lfx parameter i: the model's, or (an effect the set does not
 * use) the one the exported step documents */
static const char *param_unit(const lf_paramset *ps, int i)
{
    int k = lf_model_index(ps->model, lfx_param_name(i));
    return k >= 0 ? ps->model->param[k].unit : lfx_param_unit(i);
}

static int used(const xp *x, int i)
{
    unsigned f = lfx_param_flag(i);
    return f == 0 || (x->p.effects & f);
}

/* The name of the exported file for the generated files' comments: one
 * line of valid UTF-8 (lf_text_escape) that cannot end a C comment ("*" and
 * "/" kept apart) - a file whose name holds a comment's end, then code,
 * must not put that code into a header that a simulator compiles.  (XML comments: "--" is broken
 * where the SSV comment is written.)  Returns buf. */
static const char *comment_safe(char *buf, size_t cap, const char *source)
{
    char esc[1024];
    size_t i, j = 0;
    lf_text_escape(esc, sizeof esc, source);
    for (i = 0; esc[i] && j + 2 < cap; i++) {
        buf[j++] = esc[i];
        if (esc[i] == '*' && esc[i + 1] == '/')
            buf[j++] = ' ';
    }
    buf[j] = '\0';
    return buf;
}

/* the licence and provenance lines, each prefixed by `lead` */
static void header_lines(sb *b, const xp *x, const char *lead)
{
    sb_printf(b, "%sGenerated by lugrefit %s (`lugrefit export`) from %s, model %s.\n", lead,
              lf_version(), x->source ? x->source : "(a parameter set)", x->ps->model->name);
    sb_printf(b, "%sLicence of this generated file: it is not covered by lugrefit's GPL.\n", lead);
    sb_printf(b, "%sThe authors of lugrefit grant it under the zero-clause BSD licence (0BSD):\n",
              lead);
    sb_printf(b, "%sPermission to use, copy, modify, and/or distribute this file for any\n", lead);
    sb_printf(b, "%spurpose with or without fee is hereby granted.  THE FILE IS PROVIDED \"AS\n",
              lead);
    sb_printf(b, "%sIS\" AND THE AUTHORS DISCLAIM ALL WARRANTIES WITH REGARD TO IT.  (So it\n",
              lead);
    sb_printf(b, "%smay be compiled into OpenSees and into proprietary simulators.)\n", lead);
}

/* lfx.h split at its marker: types (0) or functions (1) without its include
 * guard (the export has its own), or the whole file (2); names prefixed */
static void put_lfx(sb *b, int part, const char *prefix, const char *uprefix)
{
    const char *t = TXT(lf_embed_lfx_h), *m = strstr(t, "/* @@LFX_FUNCTIONS@@");
    const char *from[4] = {"#ifndef LFX_H\n#define LFX_H\n", "lfx_", "LFX_", "@@LFX_FUNCTIONS@@"};
    const char *to[4];
    char p1[160], p2[160];
    size_t nrep = part == 2 ? 3 : 4;
    snprintf(p1, sizeof p1, "%slfx_", prefix);
    snprintf(p2, sizeof p2, "%sLFX_", uprefix);
    to[0] = "";
    to[1] = p1;
    to[2] = p2;
    to[3] = "";
    if (!m)
        m = t + strlen(t);
    if (part == 2) {
        sb_put_replaced(b, t, strlen(t), from + 1, to + 1, nrep); /* the whole file */
    } else if (part == 0) {
        sb_put_replaced(b, t, (size_t)(m - t), from, to, nrep);
    } else {
        const char *end = strrchr(m, '#'); /* the final #endif */
        const char *nl = strchr(m, '\n');
        m = nl ? nl + 1 : m;
        sb_put_replaced(b, m, end && end > m ? (size_t)(end - m) : strlen(m), from, to, nrep);
    }
}

/* ---- parameter formats --------------------------------------------------- */

static int write_text(const char *path, sb *b, lf_error *err)
{
    if (b->oom)
        return lf_error_set(err, LF_EINTERNAL, "out of memory writing %s", path);
    return lf_atomic_write_string(path, b->s ? b->s : "", err);
}

/* every (name, value, unit) of the device */
typedef struct pv {
    const char *name, *unit;
    double value;
    char ubuf[32];
} pv;

static size_t device_values(const lf_device *d, pv *out, size_t cap)
{
    size_t n = 0, i;
    if (d->friction)
        for (i = 0; i < d->friction->model->np && n < cap; i++, n++) {
            out[n].name = d->friction->model->param[i].name;
            out[n].unit = d->friction->model->param[i].unit;
            out[n].value = d->friction->value[i];
        }
    if (d->kind == LF_DEVICE_MFD) {
        const char *nm[5] = {"k", "c", "vmax", "tau_v", "drag0"};
        const char *un[5] = {"N/m", "N.s/m", "V", "s", "N"};
        double v[5] = {d->mfd.k, d->mfd.c, d->mfd.vmax, d->mfd.tau_v, d->mfd.drag0};
        for (i = 0; i < 5 && n < cap; i++, n++) {
            out[n].name = nm[i];
            out[n].unit = un[i];
            out[n].value = v[i];
        }
    } else if (d->kind == LF_DEVICE_MR) {
        lf_mr_params mr = d->mr;
        for (i = 0; i < LF_MR_NPARAMS && n < cap; i++, n++) {
            out[n].name = lf_mr_param_names[i];
            out[n].value = *lf_mr_slot(&mr, i);
            out[n].unit = lf_mr_unit(i, mr.n, out[n].ubuf, sizeof out[n].ubuf);
            if (out[n].unit == out[n].ubuf) {
                /* keep the text when the array is copied */
            }
        }
    }
    return n;
}

static int export_csv(const lf_device *d, const char *path, const char *source, lf_error *err)
{
    pv v[LF_MODEL_MAX_PARAMS + 20];
    size_t n = device_values(d, v, sizeof v / sizeof *v), i;
    sb b = {0};
    int rc;
    sb_printf(&b, "# lugrefit %s export of %s (model %s), SI units; generated file: 0BSD\n",
              lf_version(), source ? source : "a parameter set", lf_device_model(d));
    sb_puts(&b, "name,value,unit\n");
    for (i = 0; i < n; i++)
        sb_printf(&b, "%s,%s,%s\n", v[i].name, NUM(v[i].value), v[i].unit);
    rc = write_text(path, &b, err);
    free(b.s);
    return rc;
}

/* SI base-unit exponents of a unit (kg, m, s, A for V) */
static int si_exponents(const char *unit, int *kg, int *m, int *s, int *A)
{
    static const struct {
        const char *u;
        int kg, m, s, A;
    } t[] = {{"N/m", 1, 0, -2, 0},  {"N.s/m", 1, 0, -1, 0}, {"N", 1, 1, -2, 0},
             {"m/s", 0, 1, -1, 0},  {"m", 0, 1, 0, 0},      {"s", 0, 0, 1, 0},
             {"1/J", -1, -2, 2, 0}, {"J", 1, 2, -2, 0},     {"1/m", 0, -1, 0, 0},
             {"1/m^2", 0, -2, 0, 0}, {"s/m", 0, -1, 1, 0},  {"kg", 1, 0, 0, 0},
             {"V", 1, 2, -3, -1},   {"1/s", 0, 0, -1, 0},   {"N/(m.V)", 0, -2, 1, 1},
             {"N.s/(m.V)", 0, -2, 2, 1}};
    size_t i;
    for (i = 0; i < sizeof t / sizeof *t; i++)
        if (strcmp(unit, t[i].u) == 0) {
            *kg = t[i].kg;
            *m = t[i].m;
            *s = t[i].s;
            *A = t[i].A;
            return 0;
        }
    return -1;
}

/* <TAG kg=".." m=".." s=".." A=".."/> with the non-zero exponents */
static void xml_base_unit(sb *b, const char *tag, int kg, int m, int s, int A)
{
    sb_printf(b, "<%s", tag);
    if (kg)
        sb_printf(b, " kg=\"%d\"", kg);
    if (m)
        sb_printf(b, " m=\"%d\"", m);
    if (s)
        sb_printf(b, " s=\"%d\"", s);
    if (A)
        sb_printf(b, " A=\"%d\"", A);
    sb_puts(b, "/>");
}

static int export_ssv(const lf_device *d, const char *path, const char *source, lf_error *err)
{
    pv v[LF_MODEL_MAX_PARAMS + 20];
    size_t n = device_values(d, v, sizeof v / sizeof *v), i, j;
    sb b = {0};
    int rc;
    sb_puts(&b, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    {
        /* an XML comment may not hold "--" */
        sb c = {0};
        size_t k;
        sb_printf(&c,
                  "lugrefit %s export of %s (model %s). %s Generated file: zero-clause BSD "
                  "licence (0BSD), usable in any simulator.",
                  lf_version(), source ? source : "a parameter set", lf_device_model(d),
                  d->kind == LF_DEVICE_PASSIVE
                      ? "The parameter names are those of the FMU that 'lugrefit export' "
                        "writes in its fmu format."
                      : "The parameter names are those of the device file (SPEC 3); the code "
                        "exports (fmu, c, matlab, opensees) carry a fitted friction element, "
                        "not this device, so no FMU has these parameters.");
        for (k = 0; c.s && k + 1 < c.n; k++)
            if (c.s[k] == '-' && c.s[k + 1] == '-')
                c.s[k + 1] = '_';
        sb_printf(&b, "<!-- %s -->\n", c.s ? c.s : "");
        free(c.s);
    }
    sb_printf(&b,
              "<ssv:ParameterSet xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" "
              "xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" "
              "version=\"1.0\" name=\"%s\">\n",
              lf_device_model(d));
    sb_puts(&b, "  <ssv:Parameters>\n");
    for (i = 0; i < n; i++) {
        int kg, m, s, A;
        if (strcmp(v[i].unit, "1") == 0 || si_exponents(v[i].unit, &kg, &m, &s, &A) != 0)
            sb_printf(&b, "    <ssv:Parameter name=\"%s\"><ssv:Real value=\"%s\"/></ssv:Parameter>\n",
                      v[i].name, NUM(v[i].value));
        else
            sb_printf(&b,
                      "    <ssv:Parameter name=\"%s\"><ssv:Real value=\"%s\" unit=\"%s\"/>"
                      "</ssv:Parameter>\n",
                      v[i].name, NUM(v[i].value), v[i].unit);
    }
    sb_puts(&b, "  </ssv:Parameters>\n  <ssv:Units>\n");
    for (i = 0; i < n; i++) {
        int kg, m, s, A, dup = 0;
        if (strcmp(v[i].unit, "1") == 0 || si_exponents(v[i].unit, &kg, &m, &s, &A) != 0)
            continue;
        for (j = 0; j < i; j++)
            dup |= strcmp(v[j].unit, v[i].unit) == 0;
        if (dup)
            continue;
        sb_printf(&b, "    <ssc:Unit name=\"%s\">", v[i].unit);
        xml_base_unit(&b, "ssc:BaseUnit", kg, m, s, A);
        sb_puts(&b, "</ssc:Unit>\n");
    }
    sb_puts(&b, "  </ssv:Units>\n</ssv:ParameterSet>\n");
    rc = write_text(path, &b, err);
    free(b.s);
    return rc;
}

/* ---- C ------------------------------------------------------------------ */

static void c_params_init(sb *b, const lfx_params *p)
{
    int i;
    sb_puts(b, "{");
    for (i = 0; i < LFX_NPARAMS; i++) {
        if (i == LF_P_NBASE)
            sb_printf(b, "\n    0x%03xu,\n    ", p->effects);
        sb_printf(b, "%s%s", NUM(*lfx_param_slot((lfx_params *)p, i)),
                  i + 1 < LFX_NPARAMS ? (i == LF_P_NBASE - 1 ? "," : ", ") : "}");
    }
}

static void effects_doc(sb *b, const xp *x, const char *lead)
{
    int i;
    for (i = 0; i < LFX_NPARAMS; i++)
        if (used(x, i))
            sb_printf(b, "%s  %-8s = %s %s\n", lead, lfx_param_name(i),
                      NUM(*lfx_param_slot((lfx_params *)&x->p, i)), param_unit(x->ps, i));
}

static int export_c(const xp *x, const char *path, lf_error *err)
{
    sb b = {0};
    char pre[160], upre[160];
    const char *N = x->name, *U = x->uname;
    int rc;
    snprintf(pre, sizeof pre, "%s_", N);
    snprintf(upre, sizeof upre, "%s_", U);
    sb_printf(&b, "/* %s.h - the LuGre friction model, %s, as one self-contained C header.\n",
              N, x->ps->model->name);
    header_lines(&b, x, " * ");
    sb_printf(&b,
              " *\n * Use: in ONE C or C++ file\n *     #define %s_IMPLEMENTATION\n"
              " *     #include \"%s.h\"\n * and include it plainly elsewhere.  It needs only libm.\n"
              " *\n"
              " *   int %s_replay(const double *t, const double *x, size_t n, double *F);\n"
              " *       force F[i] [N] for the sampled stroke x[i] [m] at t[i] [s], from rest;\n"
              " *       0 on success, -1 if time does not increase.  (%s_replay_z also\n"
              " *       fills the bristle deflection z[i] [m].)\n"
              " *   void %s_init(%s_state *s, double x0);  at rest at x0 [m]\n"
              " *   double %s_step(%s_state *s, double dx, double h);\n"
              " *       for simulators: one step by the displacement increment dx [m] over\n"
              " *       h [s] > 0, the velocity dx/h held (lugrefit's exact zero-order-hold\n"
              " *       update, the one of `lugrefit replay`); advances *s, returns the force\n"
              " *       [N].  A state is plain data: copy it to commit or to revert.\n"
              " *\n * The parameters (SI):\n",
              U, N, N, N, N, N, N, N);
    effects_doc(&b, x, " * ");
    sb_puts(&b, " */\n");
    sb_printf(&b, "#ifndef %s_H\n#define %s_H\n\n#include <stddef.h>\n\n", U, U);
    put_lfx(&b, 0, pre, upre);
    sb_printf(&b,
              "typedef %slfx_state %s_state;\ntypedef %slfx_params %s_params;\n\n"
              "#ifdef __cplusplus\nextern \"C\" {\n#endif\n"
              "extern const %s_params %s_parameters; /* the exported set */\n"
              "void %s_init(%s_state *s, double x0);\n"
              "double %s_step(%s_state *s, double dx, double h);\n"
              "int %s_replay(const double *t, const double *x, size_t n, double *F);\n"
              "int %s_replay_z(const double *t, const double *x, size_t n, double *F, double *z);\n"
              "#ifdef __cplusplus\n}\n#endif\n#endif /* %s_H */\n\n",
              pre, N, pre, N, N, N, N, N, N, N, N, N, U);
    sb_printf(&b, "#ifdef %s_IMPLEMENTATION\n#ifndef %s_IMPLEMENTED\n#define %s_IMPLEMENTED\n", U,
              U, U);
    put_lfx(&b, 1, pre, upre);
    sb_printf(&b, "#ifdef __cplusplus\nextern \"C\" {\n#endif\nconst %s_params %s_parameters = ", N,
              N);
    c_params_init(&b, &x->p);
    sb_printf(&b,
              ";\n\nvoid %s_init(%s_state *s, double x0) { %slfx_init(&%s_parameters, s, x0); }\n\n"
              "double %s_step(%s_state *s, double dx, double h)\n{\n"
              "    return %slfx_step(&%s_parameters, s, dx, h);\n}\n\n"
              "int %s_replay(const double *t, const double *x, size_t n, double *F)\n{\n"
              "    return %slfx_replay(&%s_parameters, t, x, n, F, NULL);\n}\n\n"
              "int %s_replay_z(const double *t, const double *x, size_t n, double *F, double *z)\n{\n"
              "    return %slfx_replay(&%s_parameters, t, x, n, F, z);\n}\n"
              "#ifdef __cplusplus\n}\n#endif\n#endif\n#endif /* %s_IMPLEMENTATION */\n",
              N, N, pre, N, N, N, pre, N, N, pre, N, N, pre, N, U);
    rc = write_text(path, &b, err);
    free(b.s);
    return rc;
}

/* ---- MATLAB / Octave ------------------------------------------------------ */

static int export_matlab(const xp *x, const char *path, lf_error *err)
{
    sb b = {0}, hdr = {0}, par = {0};
    int i, bit, rc;
    const char *from[5] = {"@NAME@", "@UNAME@", "@MODEL@", "@HEADER@", "@PARAMS@"};
    const char *to[5];
    header_lines(&hdr, x, "%   ");
    for (i = 0; i < LFX_NPARAMS; i++)
        sb_printf(&par, "  '%s', %s, ... %% %s\n", lfx_param_name(i),
                  NUM(*lfx_param_slot((lfx_params *)&x->p, i)), param_unit(x->ps, i));
    for (bit = 0; bit < 10; bit++) {
        char flag[64];
        size_t k;
        snprintf(flag, sizeof flag, "has_%s", lfx_effect_name(bit));
        for (k = 0; flag[k]; k++)
            if (flag[k] == '-')
                flag[k] = '_';
        sb_printf(&par, "  '%s', %d%s\n", flag, (x->p.effects >> bit) & 1u,
                  bit < 9 ? ", ..." : "");
    }
    if (hdr.oom || par.oom) {
        free(hdr.s);
        free(par.s);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    if (hdr.n && hdr.s[hdr.n - 1] == '\n')
        hdr.s[--hdr.n] = '\0';
    if (par.n && par.s[par.n - 1] == '\n')
        par.s[--par.n] = '\0';
    to[0] = x->name;
    to[1] = x->uname;
    to[2] = x->ps->model->name;
    to[3] = hdr.s;
    to[4] = par.s;
    sb_put_replaced(&b, TXT(lf_embed_lugre_m_in), lf_embed_lugre_m_in_size, from, to, 5);
    rc = write_text(path, &b, err);
    free(b.s);
    free(hdr.s);
    free(par.s);
    return rc;
}

/* ---- FMU ---------------------------------------------------------------- */

static void fmu_unit(sb *b, const char *unit)
{
    int kg, m, s, A;
    if (si_exponents(unit, &kg, &m, &s, &A) != 0)
        return;
    sb_printf(b, "    <Unit name=\"%s\">", unit);
    xml_base_unit(b, "BaseUnit", kg, m, s, A);
    sb_puts(b, "</Unit>\n");
}

static void model_description(sb *b, const xp *x)
{
    const char *units[32];
    size_t nu = 0, k;
    int i, idx = 0;
    sb raw = {0}, lic = {0};
    header_lines(&raw, x, "");
    /* one XML attribute value: newlines as spaces, markup characters as
     * entities (a file named "R&D.json" must not break the XML) */
    for (k = 0; raw.s && k < raw.n; k++) {
        char c = raw.s[k];
        sb_puts(&lic, c == '\n' ? " " : c == '"' ? "&quot;" : c == '&' ? "&amp;"
                    : c == '<' ? "&lt;" : c == '>' ? "&gt;" : (char[2]){c, 0});
    }
    free(raw.s);
    sb_puts(b, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    sb_printf(b,
              "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"%s\" guid=\"%s\"\n"
              "  description=\"LuGre friction model (%s): input the relative velocity v held over "
              "each communication step, output the force F; lugrefit's exact zero-order-hold "
              "step\"\n"
              "  generationTool=\"lugrefit %s\" copyright=\"generated by lugrefit\"\n"
              "  license=\"%s\"\n"
              "  variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n",
              x->name, x->guid, x->ps->model->name, lf_version(), lic.s ? lic.s : "0BSD");
    free(lic.s);
    sb_printf(b,
              "  <CoSimulation modelIdentifier=\"%s\" canHandleVariableCommunicationStepSize=\"true\"\n"
              "    canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\"\n"
              "    canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\"\n"
              "    canNotUseMemoryManagementFunctions=\"false\" canGetAndSetFMUstate=\"true\"\n"
              "    canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\">\n"
              "    <SourceFiles><File name=\"fmu_runtime.c\"/></SourceFiles>\n"
              "  </CoSimulation>\n",
              x->name);
    /* units used */
    units[nu++] = "m/s";
    units[nu++] = "N";
    units[nu++] = "m";
    if (x->p.effects & LFX_THERMAL)
        units[nu++] = "J";
    for (i = 0; i < LFX_NPARAMS; i++) {
        const char *u = param_unit(x->ps, i);
        int dup = 0;
        if (!used(x, i) || strcmp(u, "1") == 0)
            continue;
        for (k = 0; k < nu; k++)
            dup |= strcmp(units[k], u) == 0;
        if (!dup && nu < 32)
            units[nu++] = u;
    }
    sb_puts(b, "  <UnitDefinitions>\n");
    for (k = 0; k < nu; k++)
        fmu_unit(b, units[k]);
    sb_puts(b, "  </UnitDefinitions>\n");
    sb_printf(b, "  <DefaultExperiment startTime=\"0\" stepSize=\"0.005\"/>\n");
    sb_puts(b, "  <ModelVariables>\n");
#define VAR(nm, vr, caus, var, init, desc, unit, start)                                         \
    do {                                                                                       \
        idx++;                                                                                 \
        sb_printf(b, "    <!-- %d --><ScalarVariable name=\"%s\" valueReference=\"%u\" "          \
                     "causality=\"%s\" variability=\"%s\"%s description=\"%s\">",               \
                  idx, nm, (unsigned)(vr), caus, var, init, desc);                              \
        sb_puts(b, "<Real");                                                                   \
        if (*(unit) && strcmp(unit, "1") != 0)                                                 \
            sb_printf(b, " unit=\"%s\"", unit);                                                 \
        if (!isnan(start))                                                                     \
            sb_printf(b, " start=\"%s\"", NUM(start));                                          \
        sb_puts(b, "/></ScalarVariable>\n");                                                   \
    } while (0)
    VAR("v", 0, "input", "continuous", "", "relative velocity across the device, held over "
        "each communication step", "m/s", 0.0);
    VAR("F", 1, "output", "continuous", " initial=\"calculated\"", "device force at the end of "
        "the step", "N", NAN);
    VAR("x", 2, "local", "continuous", " initial=\"calculated\"", "displacement (integral of v "
        "from x0)", "m", NAN);
    VAR("z", 3, "local", "continuous", " initial=\"calculated\"", "bristle deflection", "m", NAN);
    if (x->p.effects & LFX_THERMAL)
        VAR("Q", 4, "local", "continuous", " initial=\"calculated\"", "thermal: stored heat",
            "J", NAN);
    if (x->p.effects & LFX_FRICTIONAL_LAG)
        VAR("vl", 5, "local", "continuous", " initial=\"calculated\"",
            "frictional-lag: lagged velocity", "m/s", NAN);
    if (x->p.effects & LFX_BACKLASH) {
        VAR("engaged", 6, "local", "discrete", " initial=\"calculated\"",
            "backlash: 1 engaged, 0 slack", "1", NAN);
        VAR("slack_x", 7, "local", "discrete", " initial=\"calculated\"",
            "backlash: stroke where the connection went slack", "m", NAN);
        VAR("slack_dir", 8, "local", "discrete", " initial=\"calculated\"",
            "backlash: direction of motion then", "1", NAN);
        VAR("loaded", 9, "local", "discrete", " initial=\"calculated\"",
            "backlash: 1 once the bristles have been loaded (a zero crossing then goes slack)",
            "1", NAN);
    }
    VAR("x0", 99, "parameter", "fixed", " initial=\"exact\"", "initial displacement", "m", 0.0);
    for (i = 0; i < LFX_NPARAMS; i++) {
        int k2;
        const char *desc = "";
        if (!used(x, i))
            continue;
        k2 = lf_model_index(x->ps->model, lfx_param_name(i));
        if (k2 >= 0)
            desc = x->ps->model->param[k2].meaning ? x->ps->model->param[k2].meaning : "";
        {
            char d2[256];
            size_t q;
            snprintf(d2, sizeof d2, "%s", desc);
            for (q = 0; d2[q]; q++)
                if (d2[q] == '"' || d2[q] == '<' || d2[q] == '>' || d2[q] == '&')
                    d2[q] = ' ';
            VAR(lfx_param_name(i), 100 + i, "parameter", "fixed", " initial=\"exact\"", d2,
                param_unit(x->ps, i), *lfx_param_slot((lfx_params *)&x->p, i));
        }
    }
#undef VAR
    sb_puts(b, "  </ModelVariables>\n  <ModelStructure>\n    <Outputs><Unknown index=\"2\"/>"
               "</Outputs>\n    <InitialUnknowns><Unknown index=\"2\"/></InitialUnknowns>\n"
               "  </ModelStructure>\n</fmiModelDescription>\n");
}

static int export_fmu(const xp *x, const char *path, lf_error *err)
{
    sb md = {0}, res = {0};
    lf_zip *z;
    char so[200];
    int i, rc = LF_OK;
    model_description(&md, x);
    sb_printf(&res, "# lugrefit %s: the parameters of this FMU (SI), read by fmi2Instantiate\n",
              lf_version());
    sb_printf(&res, "guid %s\n", x->guid); /* fmi2Instantiate checks the host's */
    sb_printf(&res, "effects %u\n", x->p.effects);
    sb_puts(&res, "x0 0\n");
    for (i = 0; i < LFX_NPARAMS; i++)
        sb_printf(&res, "%s %s\n", lfx_param_name(i), NUM(*lfx_param_slot((lfx_params *)&x->p, i)));
    if (md.oom || res.oom) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    if (!(z = lf_zip_open(path, err))) {
        rc = err ? err->status : LF_ECANTCREAT;
        goto done;
    }
    snprintf(so, sizeof so, "binaries/linux64/%s.so", x->name);
    if ((rc = lf_zip_add(z, "modelDescription.xml", md.s, md.n, 0644, err)) != LF_OK ||
        (rc = lf_zip_add(z, so, lf_embed_lf_fmu_runtime_so, lf_embed_lf_fmu_runtime_so_size, 0755,
                         err)) != LF_OK ||
        (rc = lf_zip_add(z, "resources/lugrefit-params.txt", res.s, res.n, 0644, err)) != LF_OK ||
        (rc = lf_zip_add(z, "sources/fmu_runtime.c", lf_embed_fmu_runtime_c,
                         lf_embed_fmu_runtime_c_size, 0644, err)) != LF_OK ||
        (rc = lf_zip_add(z, "sources/lfx.h", lf_embed_lfx_h, lf_embed_lfx_h_size, 0644, err)) !=
            LF_OK ||
        (rc = lf_zip_add(z, "sources/lf_fmi2.h", lf_embed_lf_fmi2_h, lf_embed_lf_fmi2_h_size,
                         0644, err)) != LF_OK) {
        lf_zip_abort(z);
        goto done;
    }
    rc = lf_zip_close(z, err);
done:
    free(md.s);
    free(res.s);
    return rc;
}

/* ---- OpenSees ------------------------------------------------------------- */

static int mkdir_if_missing(const char *dir, lf_error *err)
{
    struct stat st;
    if (stat(dir, &st) == 0)
        return S_ISDIR(st.st_mode)
                   ? LF_OK
                   : lf_error_set(err, LF_ECANTCREAT,
                                  "%s: exists and is not a folder (opensees writes a folder)",
                                  dir);
    if (mkdir(dir, 0777) != 0)
        return lf_error_set(err, LF_ECANTCREAT, "%s: cannot create the folder: %s", dir,
                            strerror(errno));
    return LF_OK;
}

static const char opensees_build[] =
    "OpenSees v3.7.1 or later (checked against the headers of v3.7.1, v3.8.0 and\n"
    "the master branch), Linux, OpenSees built with CMake from its source tree SRC\n"
    "(the executable must export its symbols: configure OpenSees with\n"
    "-DCMAKE_ENABLE_EXPORTS=ON, i.e. link it with -rdynamic, or the plugin's calls\n"
    "into OpenSees - OPS_GetDoubleInput, ops_Dt, opserr ... - cannot be resolved):\n\n"
    "  g++ -std=c++17 -O2 -fPIC -shared LuGre.cpp -o LuGre.so \\\n"
    "      -I$SRC -I$SRC/api -I$SRC/material -I$SRC/material/uniaxial -I$SRC/matrix \\\n"
    "      -I$SRC/tagged -I$SRC/actor/actor -I$SRC/actor/channel -I$SRC/actor/objectBroker \\\n"
    "      -I$SRC/handler -I$SRC/element -I$SRC/recorder/response -I$SRC/domain/component \\\n"
    "      -I$SRC/domain/domain -I$SRC/classTags\n\n"
    "(SRC = the OpenSees checkout's SRC folder, e.g. SRC=$HOME/OpenSees/SRC.  C++17:\n"
    "OpenSees itself is compiled as C++17, and the master branch's elementAPI.h\n"
    "needs std::variant.)\n\n"
    "Where OpenSees finds it: a script's 'uniaxialMaterial LuGre ...' makes\n"
    "OpenSees dlopen(\"LuGre.so\") - the bare name - and call OPS_LuGre.  On Linux a\n"
    "bare name is searched on LD_LIBRARY_PATH and the system's library folders,\n"
    "never in the current folder, so run OpenSees with the folder that holds\n"
    "LuGre.so on LD_LIBRARY_PATH:\n\n"
    "  LD_LIBRARY_PATH=.${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH} OpenSees example.tcl\n\n"
    "(or copy LuGre.so into a folder that is on it).\n\n"
    "What users must know:\n"
    "- The plugin is bound to the OpenSees version whose headers it was compiled\n"
    "  with (the UniaxialMaterial class layout and vtable): rebuild it for another\n"
    "  version.  Compile it with the same compiler as OpenSees.\n"
    "- OpenSeesPy (the Python module) cannot load plugins: use the OpenSees Tcl\n"
    "  executable, or compile LuGre.cpp into OpenSees itself.\n"
    "- Sequential OpenSees only.  OpenSeesSP and OpenSeesMP send materials to\n"
    "  other processes, and 'database' + 'restore' rebuilds them from a file, by\n"
    "  their class tag through OpenSees's FEM_ObjectBroker, which knows only the\n"
    "  materials compiled into OpenSees (its registration of plugin class tags is\n"
    "  commented out): it cannot create a LuGre from its tag, so those runs fail.\n"
    "  To use them, compile LuGre.cpp into OpenSees and add its class tag to the\n"
    "  broker.\n"
    "- The velocity of a step is the deformation difference over ops_Dt (the\n"
    "  analysis time step; in a static analysis the pseudo-time step, i.e. the load\n"
    "  factor increment, so give the static analysis the time step of the record):\n"
    "  with -velocity difference (the default) static and average-acceleration\n"
    "  Newmark analyses reproduce `lugrefit replay` on the same displacements.\n"
    "- example.tcl imposes the displacement of node 2 with an sp constraint while\n"
    "  node 1 is fixed, so every degree of freedom is constrained: it needs\n"
    "  'constraints Penalty' (or Lagrange), which keep constrained degrees of\n"
    "  freedom as equations.  'constraints Transformation' and 'Plain' eliminate\n"
    "  them and would leave the solver no equation at all.\n";

static int export_opensees(const xp *x, const char *dir, lf_error *err)
{
    sb cpp = {0}, hdr = {0}, def = {0}, ddoc = {0}, bld = {0}, lfx = {0}, tcl = {0}, txt = {0};
    char path[4200];
    int i, rc;
    const char *from[6] = {"@HEADER@", "@DEFAULTS_DOC@", "@BUILD@", "@LFX@", "@DEFAULTS@", ""};
    const char *to[6];
    if ((rc = mkdir_if_missing(dir, err)) != LF_OK)
        return rc;
    header_lines(&hdr, x, " * ");
    for (i = 0; i < LFX_NPARAMS; i++)
        if (used(x, i)) {
            sb_printf(&def, "    p.%s = %s;\n", lfx_param_name(i),
                      NUM(*lfx_param_slot((lfx_params *)&x->p, i)));
            sb_printf(&ddoc, " *   %-8s %s %s\n", lfx_param_name(i),
                      NUM(*lfx_param_slot((lfx_params *)&x->p, i)), param_unit(x->ps, i));
        }
    sb_printf(&def, "    p.effects = 0x%03xu;", x->p.effects);
    {
        const char *b = opensees_build;
        sb_puts(&bld, " *   ");
        for (; *b; b++) {
            sb_putn(&bld, b, 1);
            if (*b == '\n' && b[1])
                sb_puts(&bld, " *   ");
        }
    }
    put_lfx(&lfx, 2, "", "");
    if (hdr.oom || def.oom || ddoc.oom || bld.oom || lfx.oom) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    /* drop the trailing newlines the templates already have */
    if (hdr.n)
        hdr.s[--hdr.n] = '\0';
    if (ddoc.n)
        ddoc.s[--ddoc.n] = '\0';
    if (bld.n && bld.s[bld.n - 1] == '\n')
        bld.s[--bld.n] = '\0';
    to[0] = hdr.s;
    to[1] = ddoc.s ? ddoc.s : " *   (none)";
    to[2] = bld.s;
    to[3] = lfx.s;
    to[4] = def.s;
    sb_put_replaced(&cpp, TXT(lf_embed_LuGre_cpp_in), lf_embed_LuGre_cpp_in_size, from, to, 5);
    snprintf(path, sizeof path, "%s/LuGre.cpp", dir);
    if ((rc = write_text(path, &cpp, err)) != LF_OK)
        goto done;
    /* the example: a zeroLength element driven by the shipped sine */
    sb_puts(&tcl, "# example.tcl - the exported LuGre material in a zeroLength element, driven\n"
                  "# by an imposed displacement history (a 0.5 Hz, 5 mm sine) with a static\n"
                  "# analysis whose pseudo-time is the record's time.  Run it in the folder\n"
                  "# that holds LuGre.so (OpenSees opens the plugin by its bare name, which\n"
                  "# Linux looks up on LD_LIBRARY_PATH, not in the current folder):\n"
                  "#   LD_LIBRARY_PATH=. OpenSees example.tcl      (see BUILD.txt)\n"
                  "# force.out: time [s] and force [N]; z.out: time and bristle deflection [m].\n");
    header_lines(&tcl, x, "# ");
    sb_puts(&tcl, "wipe\nmodel BasicBuilder -ndm 1 -ndf 1\nnode 1 0.0\nnode 2 0.0\nfix 1 1\n");
    sb_printf(&tcl, "uniaxialMaterial LuGre 1 %s %s %s %s %s %s -velocity difference",
              NUM(x->p.sigma0), NUM(x->p.sigma1), NUM(x->p.sigma2), NUM(x->p.Fc), NUM(x->p.Fs),
              NUM(x->p.vs));
    for (i = LF_P_NBASE; i < LFX_NPARAMS; i++)
        if (used(x, i))
            sb_printf(&tcl, " -%s %s", lfx_param_name(i), NUM(*lfx_param_slot((lfx_params *)&x->p, i)));
    sb_puts(&tcl,
            "\nelement zeroLength 1 1 2 -mat 1 -dir 1\n"
            "set dt 0.005\nset n 2000\n"
            "timeSeries Path 1 -dt $dt -values [set vals {}; for {set i 0} {$i <= $n} {incr i} "
            "{lappend vals [expr 0.005*sin(2*3.141592653589793*0.5*$i*$dt)]}; set vals]\n"
            "pattern Plain 1 1 { sp 2 1 1.0 }\n"
            "recorder Element -file force.out -time -ele 1 material 1 stress\n"
            "recorder Element -file z.out -time -ele 1 material 1 z\n"
            "# node 1 fixed and node 2 moved by sp: every degree of freedom is constrained.\n"
            "# Penalty (or Lagrange) keeps them as equations; Transformation and Plain\n"
            "# would eliminate both and leave the solver an empty system.\n"
            "constraints Penalty 1e20 1e20\nnumberer Plain\nsystem BandGeneral\n"
            "test NormDispIncr 1e-12 20\nalgorithm Newton\n"
            "integrator LoadControl $dt\nanalysis Static\nanalyze $n\nwipe\n");
    snprintf(path, sizeof path, "%s/example.tcl", dir);
    if ((rc = write_text(path, &tcl, err)) != LF_OK)
        goto done;
    sb_printf(&txt, "LuGre.so - build and use (exported by lugrefit %s)\n\n", lf_version());
    sb_puts(&txt, opensees_build);
    sb_puts(&txt, "\nTcl: uniaxialMaterial LuGre TAG sigma0 sigma1 sigma2 Fc Fs vs "
                  "[-velocity difference|rate] [-NAME VALUE ...]\n(see the comment at the top "
                  "of LuGre.cpp, and example.tcl)\n\nLicence of the generated files: 0BSD (see "
                  "LuGre.cpp).\n");
    snprintf(path, sizeof path, "%s/BUILD.txt", dir);
    rc = write_text(path, &txt, err);
done:
    free(cpp.s);
    free(hdr.s);
    free(def.s);
    free(ddoc.s);
    free(bld.s);
    free(lfx.s);
    free(tcl.s);
    free(txt.s);
    return rc;
}

/* ---- the entry points ------------------------------------------------------- */

int lf_export_format_parse(const char *name, lf_export_format *f, lf_error *err)
{
    static const char *const names[] = {"json", "csv", "ssv", "matlab", "c", "fmu", "opensees"};
    size_t i;
    for (i = 0; i < sizeof names / sizeof *names; i++)
        if (strcmp(name, names[i]) == 0) {
            *f = (lf_export_format)i;
            return LF_OK;
        }
    return lf_error_set(err, LF_EUSAGE,
                        "unknown export format '%s' (known: json csv ssv matlab c fmu opensees)",
                        name);
}

/* MATLAB's reserved words (iskeyword): a function cannot take one as name */
static int matlab_keyword(const char *n)
{
    static const char *const kw[] = {
        "break", "case", "catch", "classdef", "continue", "else", "elseif", "end", "for",
        "function", "global", "if", "otherwise", "parfor", "persistent", "return", "spmd",
        "switch", "try", "while"};
    size_t i;
    for (i = 0; i < sizeof kw / sizeof *kw; i++)
        if (strcmp(n, kw[i]) == 0)
            return 1;
    return 0;
}

/* NAME from a path: the file name without its extension, which must be the
 * format's (.h, .m, .fmu): a simulator finds the file by it */
static int export_name(const char *path, lf_export_format f, char *out, size_t cap, lf_error *err)
{
    const char *base = strrchr(path, '/'), *dot, *want;
    size_t n, i;
    if (f == LF_EXPORT_OPENSEES) {
        snprintf(out, cap, "LuGre");
        return LF_OK;
    }
    want = f == LF_EXPORT_C ? ".h" : f == LF_EXPORT_MATLAB ? ".m" : ".fmu";
    base = base ? base + 1 : path;
    dot = strrchr(base, '.');
    if (!dot || dot == base || strcmp(dot, want) != 0)
        return lf_error_set(err, LF_EUSAGE,
                            "%s: the %s export is a file NAME%s (%s); give -o NAME%s", path,
                            f == LF_EXPORT_C ? "c" : f == LF_EXPORT_MATLAB ? "matlab" : "fmu",
                            want,
                            f == LF_EXPORT_C     ? "a C header, included by that name"
                            : f == LF_EXPORT_MATLAB ? "MATLAB and Octave find a function by "
                                                      "its file name"
                                                    : "an FMU is a .fmu archive",
                            want);
    n = (size_t)(dot - base);
    if (n >= cap)
        return lf_error_set(err, LF_EUSAGE, "%s: the name is too long for the export", path);
    for (i = 0; i < n; i++) {
        char c = base[i];
        if (!(isalnum((unsigned char)c) || c == '_') || (i == 0 && isdigit((unsigned char)c)))
            return lf_error_set(err, LF_EUSAGE,
                                "%s: the export is named after the file ('%.*s'), which must be "
                                "a C identifier (letters, digits, '_', not starting with a digit)",
                                path, (int)n, base);
        out[i] = c;
    }
    out[n] = '\0';
    if (f == LF_EXPORT_MATLAB && (!isalpha((unsigned char)out[0]) || n > 63 ||
                                  matlab_keyword(out)))
        return lf_error_set(err, LF_EUSAGE,
                            "%s: the function is named after the file ('%s'), and a MATLAB "
                            "function name starts with a letter, has at most 63 characters "
                            "(namelengthmax) and is not a keyword",
                            path, out);
    return LF_OK;
}

int lf_export(const lf_device *d, lf_export_format f, const char *path, const char *source,
              lf_error *err)
{
    xp x;
    int rc;
    size_t i;
    char shown[1100];
    if (!d || !path)
        return lf_error_set(err, LF_EINTERNAL, "lf_export: NULL argument");
    if (source)
        source = comment_safe(shown, sizeof shown, source);
    if (f == LF_EXPORT_JSON)
        return lf_device_write(d, path, err);
    if (f == LF_EXPORT_CSV)
        return export_csv(d, path, source, err);
    if (f == LF_EXPORT_SSV)
        return export_ssv(d, path, source, err);
    if (d->kind != LF_DEVICE_PASSIVE)
        return lf_error_set(err, LF_EUSAGE,
                            "the code exports (matlab c fmu opensees) carry a fitted friction "
                            "element (lugre[+effects]); %s is a '%s' device: export its "
                            "parameters with --format json, csv or ssv",
                            source ? source : "this", lf_device_model(d));
    memset(&x, 0, sizeof x);
    x.d = d;
    x.ps = d->friction;
    x.source = source;
    if ((rc = to_lfx(x.ps, &x.p, err)) != LF_OK) {
        lf_error_prefix(err, f == LF_EXPORT_FMU ? "fmu" : f == LF_EXPORT_OPENSEES ? "opensees"
                                                 : f == LF_EXPORT_C               ? "c"
                                                                                  : "matlab");
        return rc;
    }
    if ((rc = export_name(path, f, x.name, sizeof x.name, err)) != LF_OK)
        return rc;
    for (i = 0; x.name[i]; i++)
        x.uname[i] = (char)toupper((unsigned char)x.name[i]);
    x.uname[i] = '\0';
    {
        /* a GUID from the parameters: the same set gives the same FMU */
        char hex[65];
        lf_sha256_ctx c;
        lf_sha256_init(&c);
        lf_sha256_update(&c, &x.p, sizeof x.p);
        lf_sha256_update(&c, x.name, strlen(x.name));
        lf_sha256_final_hex(&c, hex);
        snprintf(x.guid, sizeof x.guid, "{%.8s-%.4s-%.4s-%.4s-%.12s}", hex, hex + 8, hex + 12,
                 hex + 16, hex + 20);
    }
    switch (f) {
    case LF_EXPORT_C:
        return export_c(&x, path, err);
    case LF_EXPORT_MATLAB:
        return export_matlab(&x, path, err);
    case LF_EXPORT_FMU:
        return export_fmu(&x, path, err);
    case LF_EXPORT_OPENSEES:
        return export_opensees(&x, path, err);
    default:
        return lf_error_set(err, LF_EINTERNAL, "lf_export: unknown format");
    }
}
