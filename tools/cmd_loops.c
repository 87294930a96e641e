/* lugrefit loops — a device's force–displacement and force–velocity loops
 * under a sine at several voltages (flags and printing only; the loops are
 * lf_device_loop, the figure lf_plot_loops). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "common.h"
#include "lugrefit/atomic.h"
#include "lugrefit/device.h"
#include "lugrefit/units.h"

#define MAXV 64

static void help(void)
{
    printf(
        "usage: lugrefit loops [DEVICE.json] [--damper mfd|mr] [--voltages LIST]\n"
        "                      [--amplitude A] [--frequency HZ] [-o OUT.csv] [--plot OUT.png]\n"
        "                      [--json]\n\n"
        "Drives a device with x(t) = A sin(2 pi f t) from rest at constant command\n"
        "voltages until the cycle has settled (--cycles) and draws that cycle: force\n"
        "against displacement and force against velocity side by side, like the\n"
        "thesis's Figures 35-36 (the MFD) and 11-12 (the MR damper). Prints, per\n"
        "voltage, the peak force, the largest and smallest force, the energy\n"
        "dissipated per cycle (the loop's area) and the cycles it took.\n\n"
        "DEVICE.json is a device file (SPEC 3): model mfd (from 'lugrefit scale'),\n"
        "mr-bouc-wen, or any fitted parameter set (a passive device: one loop). Without\n"
        "it, --damper picks a shipped device: mfd (default) fits/thesis-table2-mfd200.json,\n"
        "the thesis's Table 2; mr fits/mr-bouc-wen-200kN.json, the 200 kN MR damper.\n\n"
        "options:\n"
        "  --voltages LIST    command voltages, e.g. 0,3,6,9,12 (V) or 0,25,50,75,100%%\n"
        "                     (of vmax); default 0,25,50,75,100%%\n"
        "  --amplitude A      default 0.0152m (the thesis's loops)\n"
        "  --frequency HZ     default 0.66\n"
        "  --rate HZ          steps per second (default 2000; at least 8 per cycle)\n"
        "  --cycles auto|N    auto (default): from rest until the cycle has settled - its\n"
        "                     peak force and its energy change by less than --settle from\n"
        "                     one cycle to the next (from the third cycle on; at most 500\n"
        "                     cycles, else it says so) - and draw that cycle; N: exactly\n"
        "                     N cycles, the last one drawn (the table says if it settled)\n"
        "  --settle X         the relative change that counts as settled (default 1e-5)\n"
        "  -o OUT.csv         the loops: volt [V],time [s],displacement [m],velocity [m/s],\n"
        "                     force [N] (time from the start of the drawn cycle)\n"
        "  --plot OUT.png     the figure (PLplot; PNG only)\n"
        "  --json             {\"device\", \"model\", \"amplitude\", \"frequency\", \"vmax\",\n"
        "                     \"loops\": [{\"volt\", \"percent\", \"peak\", \"fmax\", \"fmin\",\n"
        "                     \"energy\", \"cycles\", \"change\", \"settled\"}]} (SI: N, J)\n\n"
        "examples:\n"
        "  lugrefit scale fits/thesis-table1-13kip.json --preset thesis-mfd200 -o mfd200.json\n"
        "  lugrefit loops mfd200.json --plot mfd200-loops.png -o mfd200-loops.csv\n"
        "  lugrefit loops --damper mr --plot mr-loops.png\n\n"
        "exit codes: 0 ok, 64 usage, 65 bad device file, 66 missing, 73 output cannot be\n"
        "created\n");
}

/* x as the shortest decimal that reads back (a temporary of the enclosing block) */
#define NUM(x) lf_format_double((char[32]){0}, 32, (x))

/* a JSON string literal on stdout */
static void json_string(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            printf("\\%c", c);
        else if (c < 0x20)
            printf("\\u%04x", c);
        else
            putchar(c);
    }
    putchar('"');
}

/* 1 when the figure's name is a PNG's (or has no extension: a device, a FIFO) */
static int png_name(const char *path)
{
    const char *base = strrchr(path, '/'), *dot;
    base = base ? base + 1 : path;
    dot = strrchr(base, '.');
    return !dot || dot == base || strcasecmp(dot, ".png") == 0;
}

/* 1 when two output paths name one file: the same existing file, or the
 * same name in the same folder */
static int same_output(const char *a, const char *b)
{
    char da[4096], db[4096], ra[4096], rb[4096];
    const char *ba, *bb;
    if (tool_same_file(a, b) || strcmp(a, b) == 0)
        return 1;
    ba = strrchr(a, '/');
    bb = strrchr(b, '/');
    snprintf(da, sizeof da, "%.*s", ba ? (int)(ba - a) + 1 : 1, ba ? a : ".");
    snprintf(db, sizeof db, "%.*s", bb ? (int)(bb - b) + 1 : 1, bb ? b : ".");
    if (!realpath(da, ra) || !realpath(db, rb))
        return 0;
    return strcmp(ra, rb) == 0 && strcmp(ba ? ba + 1 : a, bb ? bb + 1 : b) == 0;
}

int cmd_loops(int argc, char **argv)
{
    const char *file = NULL, *damper = NULL, *vlist = NULL, *csv = NULL, *png = NULL, *v;
    lf_loops_options o;
    lf_loop loops[MAXV];
    double volts[MAXV], vmax;
    size_t nv = 0, k, i;
    int json = 0, quiet = 0, r, rc = LF_OK, a;
    char pathbuf[4096];
    lf_error err = {0};
    lf_device *dev = NULL;

    lf_loops_default_options(&o);
    memset(loops, 0, sizeof loops);
    for (a = 1; a < argc; a++) {
        const char *arg = argv[a];
        if (tool_is_help(arg)) {
            help();
            return 0;
        }
#define FLAG(name) ((r = tool_flag_value(argc, argv, &a, name, &v)) != 0)
        if (FLAG("--damper")) {
            if (r < 0)
                return LF_EUSAGE;
            if (strcmp(v, "mfd") != 0 && strcmp(v, "mr") != 0)
                return tool_usage_error("loops", "--damper '%s': mfd or mr", v);
            damper = v;
        } else if (FLAG("--voltages")) {
            if (r < 0)
                return LF_EUSAGE;
            vlist = v;
        } else if (FLAG("--amplitude")) {
            if (r < 0 || lf_quantity_parse(v, LF_DIM_LENGTH, &o.amplitude, NULL) != 0 ||
                !(o.amplitude > 0))
                return tool_usage_error("loops", "--amplitude '%s': a length > 0, e.g. 0.0152m "
                                                 "or 15.2mm",
                                        v);
        } else if (FLAG("--frequency")) {
            char *end;
            if (r < 0)
                return LF_EUSAGE;
            o.frequency = strtod(v, &end);
            if (end == v || (*end && strcmp(end, "Hz") != 0) || !(o.frequency > 0))
                return tool_usage_error("loops", "--frequency '%s': a frequency > 0 [Hz]", v);
        } else if (FLAG("--rate")) {
            char *end;
            if (r < 0)
                return LF_EUSAGE;
            o.rate = strtod(v, &end);
            if (end == v || *end || !(o.rate > 0))
                return tool_usage_error("loops", "--rate '%s': steps per second > 0", v);
        } else if (FLAG("--cycles")) {
            char *end;
            long c;
            if (r < 0)
                return LF_EUSAGE;
            c = strcmp(v, "auto") == 0 ? 0 : strtol(v, &end, 10);
            if (c == 0 && strcmp(v, "auto") != 0)
                c = -1;
            else if (c != 0 && (end == v || *end))
                c = -1;
            if (c < 0 || c > 1000)
                return tool_usage_error("loops", "--cycles '%s': auto, or 1 to 1000", v);
            o.cycles = (size_t)c;
        } else if (FLAG("--settle")) {
            char *end;
            if (r < 0)
                return LF_EUSAGE;
            o.settle = strtod(v, &end);
            if (end == v || *end || !(o.settle > 0) || !(o.settle < 1))
                return tool_usage_error("loops", "--settle '%s': a relative change, 0 < X < 1 "
                                                 "(e.g. 1e-5)",
                                        v);
        } else if (FLAG("-o") || FLAG("--output")) {
            if (r < 0)
                return LF_EUSAGE;
            csv = v;
        } else if (FLAG("--plot")) {
            if (r < 0)
                return LF_EUSAGE;
            png = v;
        } else if (tool_flag(argv, a, "--json")) {
            json = 1;
        } else if (tool_flag(argv, a, "--quiet")) {
            quiet = 1;
        } else if (arg[0] == '-' && arg[1]) {
            return tool_usage_error("loops", "unknown option '%s'", arg);
        } else if (file) {
            return tool_usage_error("loops", "one device file at a time");
        } else {
            file = arg;
        }
#undef FLAG
    }
    if (!file)
        file = tool_shipped_fit(damper && strcmp(damper, "mr") == 0 ? "mr-bouc-wen-200kN.json"
                                                                    : "thesis-table2-mfd200.json",
                                pathbuf, sizeof pathbuf);
    {
        double per = o.rate / o.frequency;
        if (!(per >= 8.0) || per > 5e7)
            return tool_usage_error("loops", "--frequency %g Hz at --rate %g Hz is %.3g steps per "
                                             "cycle: the loops need 8 to 5e7 (change --rate)",
                                    o.frequency, o.rate, per);
    }
    if (png && !png_name(png))
        return tool_usage_error("loops", "--plot %s: the figure is a PNG (name it .png); other "
                                         "formats are not drawn",
                                png);
    if (csv && png && same_output(csv, png))
        return tool_usage_error("loops", "-o and --plot name the same file %s", csv);
    if (tool_same_file(file, csv) || tool_same_file(file, png))
        return tool_usage_error("loops", "an output is the device file %s", file);
    if (!(dev = lf_device_read(file, tool_registry(), &err)))
        return tool_fail(&err);
    if (damper && (strcmp(damper, "mr") == 0) != (lf_device_kind_of(dev) == LF_DEVICE_MR)) {
        rc = tool_usage_error("loops", "--damper %s, but %s is a '%s' device", damper, file,
                              lf_device_model(dev));
        goto done;
    }
    vmax = lf_device_vmax(dev);
    if (vmax <= 0.0) {
        volts[nv++] = 0.0; /* passive: one loop */
    } else if (!vlist) {
        for (k = 0; k <= 4; k++)
            volts[nv++] = vmax * 0.25 * (double)k;
    } else {
        const char *p = vlist;
        int pct = strchr(vlist, '%') != NULL;
        if (!*p) {
            rc = tool_usage_error("loops", "--voltages '': give at least one voltage, e.g. "
                                           "0,6,12 or 0,50,100%%");
            goto done;
        }
        while (*p) {
            char *end;
            double x = strtod(p, &end);
            if (end == p || nv == MAXV || !isfinite(x) || x < 0) {
                rc = tool_usage_error("loops", "--voltages '%s': a list such as 0,3,6,9,12 or "
                                               "0,25,50,75,100%% (at most %d)",
                                      vlist, MAXV);
                goto done;
            }
            volts[nv++] = pct ? x * vmax / 100.0 : x;
            p = end;
            while (*p == '%' || *p == 'V' || *p == ' ')
                p++;
            if (*p == ',')
                p++;
        }
        for (k = 0; k < nv; k++)
            if (volts[k] > vmax * (1 + 1e-12)) {
                rc = tool_usage_error("loops", "--voltages: %g V is above the device's vmax %g V",
                                      volts[k], vmax);
                goto done;
            }
    }
    for (k = 0; k < nv; k++)
        if ((rc = lf_device_loop(dev, volts[k], &o, &loops[k], &err)) != LF_OK) {
            tool_fail(&err);
            goto done;
        }
    if (!quiet) {
        FILE *out = json ? stderr : stdout;
        size_t unsettled = 0;
        fprintf(out, "loops of %s (%s) under %.4g m at %.4g Hz, %s:\n", file,
                lf_device_model(dev), o.amplitude, o.frequency,
                o.cycles ? "the last of a fixed number of cycles" : "the settled cycle");
        fprintf(out, "  %8s %7s %11s %11s %11s %13s %7s %9s\n", "volt [V]", "% vmax",
                "peak [kN]", "max [kN]", "min [kN]", "energy [kJ]", "cycles", "change");
        for (k = 0; k < nv; k++) {
            fprintf(out, "  %8.4g %7.4g %11.4g %11.4g %11.4g %13.4g %7zu %9.2g%s\n",
                    loops[k].volt, vmax > 0 ? 100.0 * loops[k].volt / vmax : 0.0,
                    loops[k].peak / 1e3, loops[k].fmax / 1e3, loops[k].fmin / 1e3,
                    loops[k].energy / 1e3, loops[k].cycles, loops[k].change,
                    loops[k].settled ? "" : "  (not settled)");
            unsettled += !loops[k].settled;
        }
        fprintf(out, "  (energy: dissipated per cycle, the loop's area; change: of the peak and "
                     "the energy from the cycle before, settled below %g%s)\n",
                o.settle, vmax > 0 ? "" : "; a passive device: no voltage");
        if (lf_device_mr(dev) && lf_device_mr(dev)->x0 != 0.0)
            fprintf(out, "  (the MR damper's force carries its accumulator preload -k1 x0 = %.3g "
                         "kN: the loops sit that much %s, max and min are not symmetric)\n",
                    -lf_device_mr(dev)->k1 * lf_device_mr(dev)->x0 / 1e3,
                    lf_device_mr(dev)->x0 > 0 ? "low" : "high");
        if (unsettled)
            fprintf(out, "  %zu loop%s had not settled: %s\n", unsettled,
                    unsettled == 1 ? "" : "s",
                    o.cycles ? "run more --cycles, or --cycles auto"
                             : "a slow state (heat, a long time constant) still drifts after "
                               "500 cycles");
    }
    if (csv) {
        lf_atomic *at = lf_atomic_open(csv, &err);
        FILE *fp;
        if (!at) {
            rc = tool_fail(&err);
            goto done;
        }
        fp = lf_atomic_stream(at);
        fprintf(fp, "# lugrefit loops %s (%s): x = %s m sin(2 pi %s Hz t) from rest, %s Hz "
                    "steps\n",
                file, lf_device_model(dev), NUM(o.amplitude), NUM(o.frequency), NUM(o.rate));
        for (k = 0; k < nv; k++)
            fprintf(fp, "# %s V: cycle %zu, %s (peak and energy changed by %.2g from the cycle "
                        "before)\n",
                    NUM(loops[k].volt), loops[k].cycles,
                    loops[k].settled ? "settled" : "NOT settled", loops[k].change);
        fprintf(fp, "volt [V],time [s],displacement [m],velocity [m/s],force [N]\n");
        for (k = 0; k < nv; k++)
            for (i = 0; i < loops[k].n; i++)
                fprintf(fp, "%s,%s,%s,%s,%s\n", NUM(loops[k].volt), NUM(loops[k].t[i]),
                        NUM(loops[k].x[i]), NUM(loops[k].v[i]), NUM(loops[k].F[i]));
        if ((rc = lf_atomic_commit(at, &err)) != LF_OK) {
            tool_fail(&err);
            goto done;
        }
    }
    if (png) {
        char title[4200];
        const char *base = strrchr(file, '/');
        snprintf(title, sizeof title, "%s (%s): %.4g m, %.3g Hz sine", base ? base + 1 : file,
                 lf_device_model(dev), o.amplitude, o.frequency);
        if ((rc = lf_plot_loops(png, loops, nv, vmax, title, &err)) != LF_OK) {
            tool_fail(&err);
            goto done;
        }
    }
    if (json) {
        fputs("{\"device\": ", stdout);
        json_string(file);
        printf(", \"model\": \"%s\", \"amplitude\": %s, \"frequency\": %s, \"vmax\": %s, "
               "\"settle\": %s, \"loops\": [",
               lf_device_model(dev), NUM(o.amplitude), NUM(o.frequency), NUM(vmax),
               NUM(o.settle));
        for (k = 0; k < nv; k++)
            printf("%s{\"volt\": %s, \"percent\": %s, \"peak\": %s, \"fmax\": %s, "
                   "\"fmin\": %s, \"energy\": %s, \"cycles\": %zu, \"change\": %s, "
                   "\"settled\": %s}",
                   k ? ", " : "", NUM(loops[k].volt),
                   NUM(vmax > 0 ? 100 * loops[k].volt / vmax : 0.0), NUM(loops[k].peak),
                   NUM(loops[k].fmax), NUM(loops[k].fmin), NUM(loops[k].energy), loops[k].cycles,
                   isnan(loops[k].change) ? "null" : NUM(loops[k].change),
                   loops[k].settled ? "true" : "false");
        printf("]}\n");
    }
done:
    for (k = 0; k < nv; k++)
        lf_loop_free(&loops[k]);
    lf_device_free(dev);
    return rc;
}
