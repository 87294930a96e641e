/* lugrefit scale — a fitted friction element scaled to another force rating
 * and built into a Modified Friction Device file (flags and printing only;
 * the law is lf_scale_params, the device lf_device_mfd_new). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/device.h"
#include "lugrefit/units.h"

/* Table 2 of the thesis, read as fits/README.md explains */
#define T2_SIGMA0 5.0e7
#define T2_SIGMA1 1.0e4
#define T2_SIGMA2 6500.0
#define T2_FC 1.6e5
#define T2_FS_RATIO 1.1697
#define T2_VS 0.025
#define T2_K 2.0e5
#define T2_C 1.0e5
#define T2_VMAX 12.0

static void help(void)
{
    printf(
        "usage: lugrefit scale FIT.json (--preset thesis-mfd200 | --force F | --force-scale X)\n"
        "                      [options] -o MFD.json\n\n"
        "Scales a fitted friction element (any lugrefit-params/1 set: lugre or\n"
        "lugre+EFFECTS) to a device of another force rating and writes the Modified\n"
        "Friction Device (SPEC 3, model \"mfd\"): the friction element at full voltage,\n"
        "a parallel spring k and dashpot c, the full voltage vmax, an optional actuator\n"
        "lag tau_v and residual drag at 0 V. FIT.json may be an MFD itself: its k, c,\n"
        "tau_v and drag0 are then scaled by the same law (k x lF/lx, c x lF/lv, tau_v\n"
        "x lt, drag0 x lF; vmax kept) unless a flag gives them. Every number in the\n"
        "output says where it came from (parameters.NAME.from, and a \"scaling\" block).\n\n"
        "The rating test: x = A sin(2 pi f t) from rest (the thesis's 0.0152 m, 0.66 Hz),\n"
        "the peak |F| of the settled cycle at full voltage and at 0 V - what 'lugrefit\n"
        "loops' prints at 100 %% and 0 %%. scale prints both for the device it writes\n"
        "(and records them in scaling.rating_test).\n\n"
        "The similarity law. A device scaled by a force factor lF, a length factor lx\n"
        "and a velocity factor lv (time lt = lx/lv) keeps its behaviour if every\n"
        "parameter of SI dimension N^a m^b s^c is multiplied by lF^a lx^b lt^c:\n"
        "  Fc, Fs     x lF          (force)\n"
        "  sigma0     x lF/lx       (force per displacement: the presliding\n"
        "                            displacement Fc/sigma0 scales by lx)\n"
        "  sigma1     x lF/lv       (force per velocity: the bristle damping time\n"
        "  sigma2     x lF/lv        sigma1/sigma0 scales by lt)\n"
        "  vs         x lv          (velocity)\n"
        "  effects    by their units: fade [1/J] x 1/(lF lx) (heat per cycle grows as\n"
        "             lF lx and the thermal mass with it), tau, tau_lag [s] x lt,\n"
        "             gap [m] x lx, F0 [N] x lF, k_par [N/m] x lF/lx, inv_vd [s/m] x 1/lv,\n"
        "             plain numbers (asym, delta, alpha) kept.\n"
        "By default lx = lv = 1: the device is stronger, not larger in stroke - the\n"
        "presliding displacement, the Stribeck velocity and every time constant are\n"
        "kept, and only forces (and so stiffnesses and damping coefficients) grow.\n"
        "With lF = lx = lv = 1 the law is the identity.\n\n"
        "The voltage law (\"linear\"): the drum brake's normal force follows the command,\n"
        "so Fc(V), Fs(V) = Fc, Fs x (r0 + (1 - r0) V/vmax), r0 = drag0/Fc; the device\n"
        "force is F = F_friction(V) + k x + c v.\n\n"
        "modes:\n"
        "  --preset thesis-mfd200   the thesis's 200 kN MFD (Table 2): Fc = 160 kN at\n"
        "                     12 V (lF = 160 kN/Fc), sigma0 = 5e7 N/m (fixes lx) and\n"
        "                     vs = 0.025 m/s (fixes lv); sigma1 = 1e4 and sigma2 =\n"
        "                     6500 N.s/m and Fs = 1.1697 Fc as printed (the law would\n"
        "                     give others: the output shows both); K = 200 kN/m,\n"
        "                     C = 100 kN.s/m, vmax = 12 V. From fits/thesis-table1-\n"
        "                     13kip.json it reproduces Table 2 (fits/README.md), which\n"
        "                     peaks at 170.6 kN, not 200 kN, in the rating test.\n"
        "  --force-scale X    the force factor lF itself (with --length-scale and\n"
        "                     --velocity-scale: the bare law; 1 1 1 is the identity)\n"
        "  --force F          the full-voltage rating, e.g. 200kN: lF is solved so that\n"
        "                     the device (friction element, spring, dashpot together)\n"
        "                     peaks at F in the rating test at full voltage.\n\n"
        "options:\n"
        "  --k K              parallel spring [N/m; kN/m, MN/m] (preset 200kN/m; an MFD's\n"
        "                     own, scaled; else 0)\n"
        "  --c C              parallel dashpot [N.s/m; kN.s/m] (preset 100kN.s/m; an MFD's\n"
        "                     own, scaled; else 0)\n"
        "  --vmax V           full voltage (default 12V, or an MFD's own)\n"
        "  --tau-v T          first-order actuator lag [s; ms] (default 0: none; an MFD's\n"
        "                     own, scaled by lt)\n"
        "  --drag0 F          Coulomb level left at 0 V [N; kN] (default 0; an MFD's own x lF)\n"
        "  --zero-volt-force F  the device's peak force at 0 V in the rating test, carried\n"
        "                     by the spring, the dashpot and the friction element's\n"
        "                     viscous sigma2*v (the levels vanish at 0 V, sigma2 stays):\n"
        "                     k and c are solved for it in the rating test (with --k: c;\n"
        "                     with --c: k; neither: both, K/C = 2 1/s as in Table 2).\n"
        "                     The thesis (2.1) designs 20 kN\n"
        "                     at 0 V: '--preset thesis-mfd200 --zero-volt-force 20kN' shows\n"
        "                     the K and C that would take.\n"
        "  --length-scale X   lx (default 1; not with --preset)\n"
        "  --velocity-scale X lv (default 1; not with --preset)\n"
        "  --amplitude A      the rating test's sine amplitude, > 0 (default 0.0152m)\n"
        "  --frequency HZ     its frequency (default 0.66)\n"
        "  -o MFD.json        the device file (written atomically)\n"
        "  --json             print the device file on stdout\n"
        "  --quiet            no table on stderr/stdout, only errors\n\n"
        "examples:\n"
        "  lugrefit scale fits/thesis-table1-13kip.json --preset thesis-mfd200 -o mfd200.json\n"
        "  lugrefit scale fits/friction-13kip.json --force 200kN --k 200kN/m --c 50kN.s/m \\\n"
        "      --tau-v 20ms -o mfd.json\n"
        "  lugrefit loops mfd200.json --plot loops.png\n\n"
        "exit codes: 0 ok, 64 usage, 65 bad parameters (or a scaled value out of bounds),\n"
        "66 FIT.json missing or unreadable, 73 output cannot be created\n");
}

/* "12", "12V", "200kN/m", "100 kN.s/m", "20ms": value and an SI factor from
 * a small table per kind; returns 0 or -1 */
static int parse_si(const char *text, const char *const *units, const double *factors,
                    size_t nu, double *out)
{
    char *end;
    double v = strtod(text, &end);
    size_t i;
    if (end == text || !isfinite(v))
        return -1;
    while (*end == ' ')
        end++;
    if (!*end) {
        *out = v;
        return 0;
    }
    for (i = 0; i < nu; i++)
        if (strcmp(end, units[i]) == 0) {
            *out = v * factors[i];
            return 0;
        }
    return -1;
}

static int flag_stiffness(const char *flag, const char *text, double *out)
{
    static const char *const u[] = {"N/m", "kN/m", "MN/m", "kN/mm", "N/mm"};
    static const double f[] = {1, 1e3, 1e6, 1e6, 1e3};
    if (parse_si(text, u, f, 5, out) == 0 && *out >= 0)
        return 0;
    return tool_usage_error("scale", "%s '%s': expected a stiffness >= 0 such as 2e5 (N/m) or "
                                     "200kN/m",
                            flag, text);
}

static int flag_damping(const char *flag, const char *text, double *out)
{
    static const char *const u[] = {"N.s/m", "Ns/m", "N*s/m", "kN.s/m", "kNs/m", "kN*s/m",
                                    "MN.s/m"};
    static const double f[] = {1, 1, 1, 1e3, 1e3, 1e3, 1e6};
    if (parse_si(text, u, f, 7, out) == 0 && *out >= 0)
        return 0;
    return tool_usage_error("scale", "%s '%s': expected a damping coefficient >= 0 such as 1e5 "
                                     "(N.s/m) or 100kN.s/m",
                            flag, text);
}

static int flag_quantity(const char *flag, const char *text, lf_dimension dim, double *out)
{
    char known[128];
    if (lf_quantity_parse(text, dim, out, NULL) == 0 && *out >= 0)
        return 0;
    lf_unit_names(dim, known, sizeof known);
    return tool_usage_error("scale", "%s '%s': expected a %s >= 0 such as 0.5 (SI) or with a "
                                     "unit (%s)",
                            flag, text, lf_dimension_name(dim), known);
}

static int flag_number(const char *flag, const char *text, double *out)
{
    char *end;
    *out = strtod(text, &end);
    if (end != text && !*end && isfinite(*out) && *out > 0)
        return 0;
    return tool_usage_error("scale", "%s '%s': expected a positive number", flag, text);
}

/* appends to a growing JSON text buffer */
static void jcat(char *buf, size_t cap, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
#include <stdarg.h>
static void jcat(char *buf, size_t cap, const char *fmt, ...)
{
    size_t n = strlen(buf);
    va_list ap;
    if (n >= cap)
        return;
    va_start(ap, fmt);
    vsnprintf(buf + n, cap - n, fmt, ap);
    va_end(ap);
}

/* a JSON string literal of s (no control characters expected) */
static void jstr(char *buf, size_t cap, const char *s)
{
    jcat(buf, cap, "\"");
    for (; *s; s++) {
        if (*s == '"' || *s == '\\')
            jcat(buf, cap, "\\%c", *s);
        else if ((unsigned char)*s >= 0x20)
            jcat(buf, cap, "%c", *s);
    }
    jcat(buf, cap, "\"");
}

/* "FIT's k (200000 N/m) scaled by the law (x 3.2)" and the like */
static void part_note(lf_device *dev, const char *name, const char *flag, int given,
                      const char *solved, const char *preset, const char *fit,
                      const lf_mfd_params *in, double in_value, double made, const char *unit)
{
    char note[512];
    if (given)
        snprintf(note, sizeof note, "%s", flag);
    else if (solved)
        snprintf(note, sizeof note, "%s", solved);
    else if (preset)
        snprintf(note, sizeof note, "%s", preset);
    else if (in && in_value != 0.0)
        snprintf(note, sizeof note, "%s's %s (%.6g %s) scaled by the similarity law (x %.6g)",
                 fit, name, in_value, unit, made / in_value);
    else if (in)
        snprintf(note, sizeof note, "%s's %s (%.6g %s)", fit, name, in_value, unit);
    else
        snprintf(note, sizeof note, "default (no %s)", flag);
    lf_device_set_note(dev, name, note, NULL);
}

int cmd_scale(int argc, char **argv)
{
    const char *fit = NULL, *preset = NULL, *out = NULL, *v;
    double force = NAN, k = NAN, c = NAN, vmax = NAN, tau_v = NAN, drag0 = NAN;
    double zvf = NAN, lx = NAN, lv = NAN, lf = NAN, amp = 0.0152, freq = 0.66;
    int json = 0, quiet = 0, i, r, rc = LF_OK;
    lf_error err = {0};
    lf_paramset *ps = NULL, *law = NULL;
    lf_device *dev = NULL;
    lf_mfd_params in_parts, mp;
    int from_mfd = 0;
    lf_mfd_design ds;
    char note[512], block[8192];
    size_t j;
    const char *kc_from = NULL;
    static const double t2_base[LF_P_NBASE] = {T2_SIGMA0, T2_SIGMA1, T2_SIGMA2,
                                               T2_FC,     T2_FS_RATIO * T2_FC, T2_VS};

    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (tool_is_help(a)) {
            help();
            return 0;
        }
#define FLAG(name) ((r = tool_flag_value(argc, argv, &i, name, &v)) != 0)
        if (FLAG("--preset")) {
            if (r < 0)
                return LF_EUSAGE;
            if (strcmp(v, "thesis-mfd200") != 0)
                return tool_usage_error("scale", "unknown preset '%s' (known: thesis-mfd200)", v);
            preset = v;
        } else if (FLAG("--force")) {
            if (r < 0 || flag_quantity("--force", v, LF_DIM_FORCE, &force) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--k")) {
            if (r < 0 || flag_stiffness("--k", v, &k) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--c")) {
            if (r < 0 || flag_damping("--c", v, &c) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--vmax")) {
            if (r < 0 || flag_quantity("--vmax", v, LF_DIM_VOLTAGE, &vmax) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--tau-v")) {
            if (r < 0 || flag_quantity("--tau-v", v, LF_DIM_TIME, &tau_v) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--drag0")) {
            if (r < 0 || flag_quantity("--drag0", v, LF_DIM_FORCE, &drag0) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--zero-volt-force")) {
            if (r < 0 || flag_quantity("--zero-volt-force", v, LF_DIM_FORCE, &zvf) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--force-scale")) {
            if (r < 0 || flag_number("--force-scale", v, &lf) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--length-scale")) {
            if (r < 0 || flag_number("--length-scale", v, &lx) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--velocity-scale")) {
            if (r < 0 || flag_number("--velocity-scale", v, &lv) != 0)
                return LF_EUSAGE;
        } else if (FLAG("--amplitude")) {
            if (r < 0 || flag_quantity("--amplitude", v, LF_DIM_LENGTH, &amp) != 0)
                return LF_EUSAGE;
            if (!(amp > 0.0))
                return tool_usage_error("scale", "--amplitude '%s': the rating test's sine needs "
                                                 "an amplitude > 0",
                                        v);
        } else if (FLAG("--frequency")) {
            if (r < 0 || flag_number("--frequency", v, &freq) != 0)
                return LF_EUSAGE;
        } else if (FLAG("-o") || FLAG("--output")) {
            if (r < 0)
                return LF_EUSAGE;
            out = v;
        } else if (tool_flag(argv, i, "--json")) {
            json = 1;
        } else if (tool_flag(argv, i, "--quiet")) {
            quiet = 1;
        } else if (a[0] == '-' && a[1]) {
            return tool_usage_error("scale", "unknown option '%s'", a);
        } else if (fit) {
            return tool_usage_error("scale", "one FIT.json at a time (got '%s' and '%s')", fit, a);
        } else {
            fit = a;
        }
#undef FLAG
    }
    if (!fit)
        return tool_usage_error("scale", "no FIT.json given");
    if ((preset != NULL) + !isnan(force) + !isnan(lf) != 1)
        return tool_usage_error("scale", "give exactly one of --preset thesis-mfd200, --force F "
                                         "and --force-scale X");
    if (preset && (!isnan(lx) || !isnan(lv)))
        return tool_usage_error("scale", "--length-scale and --velocity-scale do not go with "
                                         "--preset (it fixes them from Table 2)");
    if (!out && !json)
        return tool_usage_error("scale", "nothing to write: give -o MFD.json or --json");
    if (tool_same_file(fit, out))
        return tool_usage_error("scale", "the output %s is the input", out);
    if (!isnan(vmax) && !(vmax > 0.0))
        return tool_usage_error("scale", "--vmax must be > 0");
    if (!(freq * 2000.0 >= 8.0 && 2000.0 / freq <= 5e7))
        return tool_usage_error("scale", "--frequency %g Hz: the rating test steps at 2 kHz and "
                                         "needs 8 to 5e7 steps per cycle",
                                freq);
    if (!isnan(zvf) && !isnan(k) && !isnan(c))
        return tool_usage_error("scale", "--zero-volt-force with both --k and --c is "
                                         "overdetermined: drop one of them");
    {
        /* a fitted set, or the friction element of an MFD (to scale it again,
         * with its spring, dashpot and actuator) */
        lf_device *in = lf_device_read(fit, tool_registry(), &err);
        if (!in)
            return tool_fail(&err);
        if (lf_device_kind_of(in) == LF_DEVICE_MR) {
            lf_device_free(in);
            return tool_usage_error("scale", "%s is an MR damper: scale takes a fitted friction "
                                             "element (or an MFD's)",
                                    fit);
        }
        if (lf_device_kind_of(in) == LF_DEVICE_MFD) {
            in_parts = *lf_device_mfd(in);
            from_mfd = 1;
        }
        ps = lf_paramset_convert(lf_device_friction(in), lf_device_friction(in)->model, NULL,
                                 &err);
        lf_device_free(in);
        if (!ps)
            return tool_fail(&err);
    }

    /* the design: the law's factors, the parts, the targets */
    lf_mfd_design_init(&ds, ps);
    ds.from = from_mfd ? &in_parts : NULL;
    ds.test.amplitude = amp;
    ds.test.frequency = freq;
    ds.parts.k = k;
    ds.parts.c = c;
    ds.parts.vmax = vmax;
    ds.parts.tau_v = tau_v;
    ds.parts.drag0 = drag0;
    ds.zero_volt_force = zvf;
    ds.kc_ratio = T2_K / T2_C;
    if (preset) {
        ds.f.force = T2_FC / ps->value[LF_P_FC];
        ds.f.length = ps->value[LF_P_SIGMA0] * ds.f.force / T2_SIGMA0;
        ds.f.velocity = T2_VS / ps->value[LF_P_VS];
        ds.base = t2_base;
        if (isnan(zvf)) {
            ds.parts.k = isnan(k) ? T2_K : k;
            ds.parts.c = isnan(c) ? T2_C : c;
        }
        if (isnan(vmax))
            ds.parts.vmax = T2_VMAX;
    } else {
        ds.f.force = isnan(lf) ? 1.0 : lf;
        ds.f.length = isnan(lx) ? 1.0 : lx;
        ds.f.velocity = isnan(lv) ? 1.0 : lv;
        ds.rating = force;
    }
    if (!isnan(zvf))
        kc_from = !isnan(k)   ? "--zero-volt-force with --k: c solved in the rating test at 0 V"
                  : !isnan(c) ? "--zero-volt-force with --c: k solved in the rating test at 0 V"
                              : "--zero-volt-force: k and c solved in the rating test at 0 V, "
                                "K/C = 2 1/s as in Table 2";
    if (!(dev = lf_mfd_design_solve(&ds, &err))) {
        rc = err.status == LF_EUSAGE ? tool_usage_error("scale", "%s", err.msg) : tool_fail(&err);
        goto done;
    }
    mp = ds.parts_made;
    if (!(law = lf_scale_params(ps, &ds.f, &err))) {
        rc = tool_fail(&err);
        goto done;
    }
    /* provenance */
    for (j = 0; j < law->model->np; j++) {
        const char *name = law->model->param[j].name;
        double fac = law->value[j] / ps->value[j];
        if (preset && j < LF_P_NBASE && j != LF_P_FC && j != LF_P_SIGMA0 && j != LF_P_VS)
            snprintf(note, sizeof note,
                     "thesis Table 2 as printed (fits/README.md's reading); the similarity law "
                     "from %s (%.6g %s) would give %.6g",
                     fit, ps->value[j], law->model->param[j].unit, law->value[j]);
        else if (preset && j < LF_P_NBASE)
            snprintf(note, sizeof note,
                     "thesis Table 2 (fits/README.md's reading), which fixes the %s factor: "
                     "%s = %.6g from %s times %.6g",
                     j == LF_P_FC ? "force" : j == LF_P_SIGMA0 ? "length" : "velocity", name,
                     ps->value[j], fit, fac);
        else
            snprintf(note, sizeof note, "the similarity law: %.6g %s from %s times %.6g%s",
                     ps->value[j], law->model->param[j].unit, fit,
                     ps->value[j] != 0 ? fac : 1.0,
                     !isnan(force) && j == LF_P_FS ? " (the force factor that makes the device "
                                                     "peak at --force in the rating test)"
                                                   : "");
        lf_device_set_note(dev, name, note, NULL);
    }
    part_note(dev, "k", "--k", !isnan(k), isnan(k) ? kc_from : NULL,
              preset && isnan(zvf) ? "thesis Table 2: 'K 200000 N/m'" : NULL, fit,
              ds.from, from_mfd ? in_parts.k : 0, mp.k, "N/m");
    part_note(dev, "c", "--c", !isnan(c), isnan(c) ? kc_from : NULL,
              preset && isnan(zvf) ? "thesis Table 2: 'C 100000 N.s/m'" : NULL, fit,
              ds.from, from_mfd ? in_parts.c : 0, mp.c, "N.s/m");
    part_note(dev, "vmax", "--vmax", !isnan(vmax), NULL,
              preset ? "thesis: 12 V (the 12-volt battery of 2.1)" : NULL, fit, ds.from,
              from_mfd ? in_parts.vmax : 0, mp.vmax, "V");
    part_note(dev, "tau_v", "--tau-v", !isnan(tau_v), NULL, NULL, fit, ds.from,
              from_mfd ? in_parts.tau_v : 0, mp.tau_v, "s");
    part_note(dev, "drag0", "--drag0", !isnan(drag0), NULL, NULL, fit, ds.from,
              from_mfd ? in_parts.drag0 : 0, mp.drag0, "N");
    block[0] = '\0';
    jcat(block, sizeof block, "{\"law\": ");
    jstr(block, sizeof block,
         "each parameter of SI dimension N^a m^b s^c multiplied by lF^a lx^b lt^c (lt = lx/lv): "
         "Fc, Fs x lF; sigma0 x lF/lx; sigma1, sigma2 x lF/lv; vs x lv; effects by their units; "
         "an MFD's k x lF/lx, c x lF/lv, tau_v x lt, drag0 x lF, vmax kept");
    jcat(block, sizeof block, ", \"from\": ");
    jstr(block, sizeof block, fit);
    jcat(block, sizeof block,
         ", \"mode\": \"%s\", \"factors\": {\"force\": %.17g, \"length\": %.17g, "
         "\"velocity\": %.17g, \"time\": %.17g}",
         preset ? "preset thesis-mfd200" : isnan(lf) ? "force" : "force-scale", ds.f.force,
         ds.f.length, ds.f.velocity, ds.f.length / ds.f.velocity);
    if (!isnan(force))
        jcat(block, sizeof block, ", \"force\": %.17g", force);
    jcat(block, sizeof block,
         ", \"rating_test\": {\"what\": \"the peak |F| of the settled cycle of x = amplitude "
         "sin(2 pi frequency t) from rest, at full voltage and at 0 V (lugrefit loops)\", "
         "\"amplitude\": %.17g, \"frequency\": %.17g, \"full_voltage_peak\": %.17g, "
         "\"zero_volt_peak\": %.17g}",
         amp, freq, ds.peak_full, ds.peak_zero);
    if (!isnan(zvf))
        jcat(block, sizeof block, ", \"zero_volt_force\": %.17g", zvf);
    jcat(block, sizeof block, ", \"voltage_law\": ");
    jstr(block, sizeof block, "Fc(V), Fs(V) = Fc, Fs x (r0 + (1 - r0) V/vmax), r0 = drag0/Fc");
    jcat(block, sizeof block, "}");
    if (lf_device_set_block(dev, "scaling", block, &err) != LF_OK) {
        rc = tool_fail(&err);
        goto done;
    }

    if (!quiet) {
        FILE *o = json ? stderr : stdout;
        const lf_paramset *el = lf_device_friction(dev);
        double w = 2.0 * 3.14159265358979323846 * freq, s2 = el->value[LF_P_SIGMA2];
        fprintf(o, "scale %s -> %s%s\n", fit, out ? out : "(stdout)",
                preset ? " (preset thesis-mfd200)" : "");
        fprintf(o, "factors: force %.6g, length %.6g, velocity %.6g (time %.6g)\n", ds.f.force,
                ds.f.length, ds.f.velocity, ds.f.length / ds.f.velocity);
        fprintf(o, "  %-12s %14s %14s %14s  %s\n", "parameter", "fit", "law", "device", "unit");
        for (j = 0; j < el->model->np; j++)
            fprintf(o, "  %-12s %14.6g %14.6g %14.6g  %s%s\n", el->model->param[j].name,
                    ps->value[j], law->value[j], el->value[j], el->model->param[j].unit,
                    fabs(law->value[j] - el->value[j]) > 1e-12 * fabs(el->value[j])
                        ? "  (Table 2 as printed)"
                        : "");
        fprintf(o, "  %-12s %14s %14s %14.6g  N/m\n", "k", from_mfd ? "(mfd)" : "", "", mp.k);
        fprintf(o, "  %-12s %14s %14s %14.6g  N.s/m\n", "c", from_mfd ? "(mfd)" : "", "", mp.c);
        fprintf(o, "  %-12s %14s %14s %14.6g  V\n", "vmax", "", "", mp.vmax);
        fprintf(o, "  %-12s %14s %14s %14.6g  s\n", "tau_v", "", "", mp.tau_v);
        fprintf(o, "  %-12s %14s %14s %14.6g  N\n", "drag0", "", "", mp.drag0);
        if (from_mfd)
            fprintf(o, "  (k, c, tau_v, drag0 of %s scaled by the law where not given; see each "
                       "parameter's \"from\")\n",
                    fit);
        fprintf(o, "presliding displacement Fc/sigma0: %.3g m -> %.3g m\n",
                ps->value[LF_P_FC] / ps->value[LF_P_SIGMA0],
                el->value[LF_P_FC] / el->value[LF_P_SIGMA0]);
        fprintf(o,
                "rating test (x = %.4g m sin(2 pi %.3g Hz t) from rest, the settled cycle, as "
                "'lugrefit loops' runs it):\n"
                "  full voltage (%.3g V): peak %.4g kN%s\n"
                "  0 V: peak %.4g kN (k x %.3g kN, c v %.3g kN, sigma2 v %.3g kN%s, out of "
                "phase)%s\n",
                amp, freq, mp.vmax, ds.peak_full / 1e3,
                !isnan(force) ? " (as asked with --force)" : "", ds.peak_zero / 1e3,
                mp.k * amp / 1e3, mp.c * amp * w / 1e3, s2 * amp * w / 1e3,
                mp.drag0 > 0 ? ", and the drag" : "",
                !isnan(zvf) ? " (as asked with --zero-volt-force)" : "");
        if (preset)
            fprintf(o,
                    "  (the thesis rates its device 200 kN and designs 20 kN at 0 V, 2.1; Table 2 "
                    "as printed gives %.4g kN and %.3g kN in its own loop test%s)\n",
                    ds.peak_full / 1e3, ds.peak_zero / 1e3,
                    isnan(zvf) ? "; '--zero-volt-force 20kN' shows what K and C 20 kN would need"
                               : "");
        fprintf(o, "full voltage: Fc %.4g kN, Fs %.4g kN (+ spring and dashpot); "
                   "'lugrefit loops' draws it\n",
                el->value[LF_P_FC] / 1e3, el->value[LF_P_FS] / 1e3);
    }
    if (out && (rc = lf_device_write(dev, out, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if (json) {
        char *text = lf_device_dump(dev, &err);
        if (!text) {
            rc = tool_fail(&err);
            goto done;
        }
        printf("%s\n", text);
        free(text);
    }
done:
    lf_device_free(dev);
    lf_paramset_free(law);
    lf_paramset_free(ps);
    return rc;
}
