/* lugrefit building — the thesis's building simulation (SPEC §4).
 * Flags and printing only; the work is in lib/building. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common.h"
#include "lugrefit/atomic.h"
#include "lugrefit/building.h"
#include "lugrefit/device.h"
#include "lugrefit/ground.h"
#include "lugrefit/units.h"

#define MAXDEV 64

static void help(void)
{
    printf(
        "usage: lugrefit building [--ground FILE] [--structure S.json] [--device DEV.json ...]\n"
        "                         [--storeys 1,2] [--control none|passive|clipped|sliding|active]\n"
        "                         [--damper mfd|mr] [--voltage V] [--duration S] [--dt S]\n"
        "                         [--clipped-rule thesis|dyke] [--control-dt S]\n"
        "                         [--json] [--plots DIR] [-o HISTORY.csv] [--convergence]\n"
        "       lugrefit building --study thesis [--ground FILE] [--json]\n\n"
        "A shear building shaken at its base, with friction devices (the 200 kN MFD of\n"
        "`lugrefit scale`), MR dampers or fitted parameter sets acting between its floors,\n"
        "run passive or under the thesis's control rules, beside the uncontrolled building.\n"
        "Prints per storey the peak inter-storey drift, absolute acceleration and floor\n"
        "displacement with the reductions, per device its peak force and stroke, the\n"
        "energy it absorbed and dissipated, and the energy balance of the run.\n\n"
        "The structure (default: the thesis's 3-storey building, section 5.2):\n"
        "  --structure S.json  {\"format\": \"lugrefit-structure/1\", \"storeys\": [{\"mass\": kg,\n"
        "                     \"stiffness\": N/m, \"damping\": N.s/m}, ...]} bottom first, or\n"
        "                     full matrices {\"M\", \"K\", \"C\"}; \"damping\": {\"ratio\": 0.02}\n"
        "                     (Rayleigh on modes 1 and 2) or {\"stiffness_proportional\": b}\n\n"
        "The ground motion (default: a synthetic record, the same on every machine):\n"
        "  --ground FILE      a PEER .AT2 record (units from its header, g by default) or a\n"
        "                     CSV \"time [s],accel [g]\" (g, m/s2, cm/s2, gal); resampled to\n"
        "                     the step (the mean of the record over each step is held)\n"
        "  --pga A            scale the record to this peak, e.g. 0.4g or 3.5 (m/s2)\n"
        "  --seed N           the synthetic record's seed (default 1940): Kanai-Tajimi\n"
        "                     (15.6 rad/s, 0.6) and Clough-Penzien (1.5 rad/s) filtered\n"
        "                     noise, 30 s, envelope 2 s rise / 12 s strong / exp(-0.26 t)\n"
        "                     decay, PGA 0.32 g\n\n"
        "The devices:\n"
        "  --device DEV.json  an MFD (model mfd, from `lugrefit scale`), an MR damper\n"
        "                     (mr-bouc-wen) or any fitted lugrefit-params/1 set (a passive\n"
        "                     device); give it once for all storeys or once per storey\n"
        "  --damper mfd|mr    without --device, the shipped device: mfd\n"
        "                     fits/thesis-table2-mfd200.json (Table 2), mr\n"
        "                     fits/mr-bouc-wen-200kN.json (Spencer et al. 1997 at 200 kN)\n"
        "  --storeys LIST     where the devices act, e.g. 1 (default), 1,2, 1,3 or 1,1,2 (two\n"
        "                     at storey 1); a device at storey s acts between floors s-1, s\n"
        "  --anchor ground    each device between its floor and the ground instead\n\n"
        "Control (default passive):\n"
        "  none               the bare building (no device)\n"
        "  passive            every device at a constant voltage: --voltage V (default its\n"
        "                     full voltage)\n"
        "  clipped            thesis 5.3.2: full voltage when the LQR force is larger than\n"
        "                     the device's and has the sign of its stroke velocity, else 0\n"
        "                     (the thesis's rule: not Dyke et al.'s, see --clipped-rule)\n"
        "  sliding            thesis 5.3.3: clipped below the Stribeck velocity, outside it\n"
        "                     the sliding-mode voltage law (MFDs only)\n"
        "  active             ideal actuators at the devices' places applying the LQR force\n"
        "  LQR (Riccati by the ordered Schur method, the residual is printed): Bryson's\n"
        "  rule, Q = every drift / D^2, R = every device force / F^2:\n"
        "  --lqr-drift D      default 2mm    --lqr-force F   default 200kN\n"
        "  --lqr-velocity V   also weight the drift velocities 1/V^2 (default: not)\n"
        "  --control-dt S     the controller's sampling step, a whole multiple of --dt\n"
        "                     (default: the multiple of --dt nearest to 5 ms, 200 Hz); the\n"
        "                     voltage (or force) is held in between\n"
        "  --clipped-rule R   thesis (default): Vmax when |F_req| > |F| and sign(stroke\n"
        "                     velocity) = sign(F_req); dyke: Dyke, Spencer, Sain & Carlson\n"
        "                     (1996), Vmax when (F_req - F)*F > 0 (the device force's sign)\n"
        "  --sliding-eps E    the sliding law's gain (default 50 1/s)\n"
        "  --sliding-vhyst V  below it the clipped rule (default the device's vs)\n\n"
        "Integration: the structure is advanced exactly (matrix exponential) with the\n"
        "device forces and the ground acceleration held over each step; the devices by\n"
        "their own exact step (the replay's for the friction element).\n"
        "  --dt S             default auto: 0.0025 s; 0.00125 s under clipped and sliding\n"
        "                     control (their on/off decisions) and with an MR damper\n"
        "  --duration S       default 40 (free vibration after the record)\n"
        "  --convergence      run at dt and dt/2 and print how much every peak changes\n"
        "                     (the target: below 0.5 %%)\n\n"
        "Outputs:\n"
        "  --json             one line, SPEC 4: {\"peak_drift\", \"peak_accel\", \"peak_disp\",\n"
        "                     \"uncontrolled\": {...}, \"reduction_drift_pct\",\n"
        "                     \"peak_device_force\", ...} (SI)\n"
        "  --plots DIR        drift.png, accel.png, displacement.png, devices.png, energy.png\n"
        "  -o HISTORY.csv     the time histories (every step)\n"
        "  --study thesis     every case of the thesis's Table 14 (one MFD at storey 1, two\n"
        "                     at storeys 1-2, two at storeys 1-3; passive, clipped,\n"
        "                     sliding), the MFD against the MR damper and the uncontrolled\n"
        "                     building, beside the thesis's numbers; the ideal LQR\n"
        "                     actuators at the same places; the controls ranked per layout\n"
        "                     beside the thesis's ranking; and why they differ (with the\n"
        "                     sensitivity runs that support each reason)\n"
        "  --quiet            no notes on stderr\n\n"
        "examples (elCentro.AT2: El Centro 1940 NS as a PEER .AT2 file, e.g. the one the\n"
        "OpenSees examples ship; without --ground, the synthetic record):\n"
        "  lugrefit building\n"
        "  lugrefit building --ground elCentro.AT2 --plots out/building\n"
        "  lugrefit scale fits/thesis-table1-13kip.json --preset thesis-mfd200 -o mfd.json\n"
        "  lugrefit building --ground elCentro.AT2 --device mfd.json --storeys 1,2 \\\n"
        "      --control clipped --plots out/building\n"
        "  lugrefit building --ground elCentro.AT2 --damper mr --control clipped --json\n"
        "  lugrefit building --study thesis --ground elCentro.AT2\n\n"
        "exit codes: 0 ok, 64 usage, 65 bad input data, 66 missing input, 70 solver failure,\n"
        "73 output cannot be created\n");
}

/* "1,2" or "1,1,3": storeys, 1-based */
static int parse_storeys(const char *s, size_t *out, size_t *n)
{
    *n = 0;
    while (*s) {
        char *end;
        long v = strtol(s, &end, 10);
        if (end == s || v < 1 || *n == MAXDEV)
            return -1;
        out[(*n)++] = (size_t)v;
        s = end;
        if (*s == ',')
            s++;
        else if (*s)
            return -1;
    }
    return *n ? 0 : -1;
}

/* An output must not be an input, nor replace a device, FIFO or symlink. */
static int quantity(const char *cmd, const char *flag, const char *v, lf_dimension dim, double *out)
{
    if (lf_quantity_parse(v, dim, out, NULL) != 0 || !isfinite(*out)) {
        char units[128];
        lf_unit_names(dim, units, sizeof units);
        return tool_usage_error(cmd, "%s '%s': a %s, e.g. with a unit (%s)", flag, v,
                                lf_dimension_name(dim), units);
    }
    return LF_OK;
}

static void print_convergence(const lf_convergence *c, const lf_building_result *unc, int json)
{
    const lf_building_result *a = c->coarse, *f = c->fine;
    size_t i;
    (void)unc;
    if (json) {
        printf("{\"dt\":%.10g,\"dt_fine\":%.10g,\"worst_change\":%.6g,\"worst\":\"%s\","
               "\"checked\":%zu,\"converged\":%s}\n",
               c->dt, c->dt / 2, c->worst, c->worst_what, c->nchecked,
               c->worst < 0.005 ? "true" : "false");
        return;
    }
    printf("--dt convergence: dt %g s against dt/2 = %g s (control step unchanged)\n\n", c->dt,
           c->dt / 2);
    printf("%-22s %14s %14s %10s\n", "peak", "dt", "dt/2", "change");
    for (i = 0; i < a->n; i++) {
        printf("drift %-16zu %11.5f mm %11.5f mm %9.4f%%\n", i + 1, a->peak_drift[i] * 1e3,
               f->peak_drift[i] * 1e3,
               100 * fabs(a->peak_drift[i] - f->peak_drift[i]) / f->peak_drift[i]);
        printf("accel %-16zu %9.5f m/s2 %9.5f m/s2 %9.4f%%\n", i + 1, a->peak_accel[i],
               f->peak_accel[i],
               100 * fabs(a->peak_accel[i] - f->peak_accel[i]) / f->peak_accel[i]);
        printf("disp %-17zu %11.5f mm %11.5f mm %9.4f%%\n", i + 1, a->peak_disp[i] * 1e3,
               f->peak_disp[i] * 1e3,
               100 * fabs(a->peak_disp[i] - f->peak_disp[i]) / f->peak_disp[i]);
    }
    for (i = 0; i < a->nd; i++) {
        printf("device %zu force %9s %11.4f kN %11.4f kN %9.4f%%\n", i + 1, "",
               a->peak_force[i] * 1e-3, f->peak_force[i] * 1e-3,
               100 * fabs(a->peak_force[i] - f->peak_force[i]) / f->peak_force[i]);
        printf("device %zu stroke %8s %11.5f mm %11.5f mm %9.4f%%\n", i + 1, "",
               a->peak_stroke[i] * 1e3, f->peak_stroke[i] * 1e3,
               100 * fabs(a->peak_stroke[i] - f->peak_stroke[i]) / f->peak_stroke[i]);
    }
    printf("\nlargest change %.4f%% (%s) over %zu peaks: %s the 0.5%% target\n", 100 * c->worst,
           c->worst_what, c->nchecked, c->worst < 0.005 ? "within" : "ABOVE");
}

int cmd_building(int argc, char **argv)
{
    const char *ground = NULL, *structure = NULL, *devfile[MAXDEV], *storeys_s = "1";
    const char *control_s = "passive", *damper = NULL, *plots = NULL, *csv = NULL, *study = NULL;
    const char *anchor = "storey", *v;
    size_t ndevfile = 0, storeys[MAXDEV], nst = 0, i;
    lf_building_options opt;
    lf_ground_synthetic_options so;
    lf_ground *g = NULL;
    lf_structure *s = NULL;
    lf_device *dev[MAXDEV] = {NULL}, *mr = NULL;
    lf_building *b = NULL;
    lf_building_result *r = NULL, *unc = NULL;
    lf_convergence *conv = NULL;
    lf_study *st = NULL;
    lf_error err = {0};
    double pga = -1.0;
    int json = 0, quiet = 0, convergence = 0, rc = LF_OK, k, rule_given = 0;
    int control_given = 0, storeys_given = 0, anchor_given = 0;
    char shipbuf[4096];
    lf_building_default_options(&opt);
    lf_ground_synthetic_default_options(&so);
    for (k = 1; k < argc; k++) {
        int f;
        if (tool_is_help(argv[k])) {
            help();
            return 0;
        }
        if (tool_flag(argv, k, "--json")) {
            json = 1;
            continue;
        }
        if (tool_flag(argv, k, "--quiet")) {
            quiet = 1;
            continue;
        }
        if (tool_flag(argv, k, "--convergence")) {
            convergence = 1;
            continue;
        }
#define FLAG(name) ((f = tool_flag_value(argc, argv, &k, name, &v)) != 0)
        if (FLAG("--ground")) {
            if (f < 0)
                return LF_EUSAGE;
            ground = v;
        } else if (FLAG("--structure")) {
            if (f < 0)
                return LF_EUSAGE;
            structure = v;
        } else if (FLAG("--device")) {
            if (f < 0)
                return LF_EUSAGE;
            if (ndevfile == MAXDEV)
                return tool_usage_error("building", "at most %d --device files", MAXDEV);
            devfile[ndevfile++] = v;
        } else if (FLAG("--storeys") || (f == 0 && FLAG("--storey"))) {
            if (f < 0)
                return LF_EUSAGE;
            storeys_s = v;
            storeys_given = 1;
        } else if (FLAG("--anchor")) {
            if (f < 0)
                return LF_EUSAGE;
            if (strcmp(v, "storey") != 0 && strcmp(v, "ground") != 0)
                return tool_usage_error("building", "--anchor '%s': storey or ground", v);
            anchor = v;
            anchor_given = 1;
        } else if (FLAG("--control")) {
            if (f < 0)
                return LF_EUSAGE;
            control_s = v;
            control_given = 1;
        } else if (FLAG("--damper")) {
            if (f < 0)
                return LF_EUSAGE;
            if (strcmp(v, "mfd") != 0 && strcmp(v, "mr") != 0)
                return tool_usage_error("building", "--damper '%s': mfd or mr", v);
            damper = v;
        } else if (FLAG("--voltage")) {
            if (f < 0 || quantity("building", "--voltage", v, LF_DIM_VOLTAGE, &opt.voltage))
                return LF_EUSAGE;
            if (opt.voltage < 0)
                return tool_usage_error("building", "--voltage must not be negative");
        } else if (FLAG("--duration")) {
            if (f < 0 || quantity("building", "--duration", v, LF_DIM_TIME, &opt.duration))
                return LF_EUSAGE;
            if (!(opt.duration > 0))
                return tool_usage_error("building", "--duration must be positive");
        } else if (FLAG("--dt")) {
            if (f < 0 || quantity("building", "--dt", v, LF_DIM_TIME, &opt.dt))
                return LF_EUSAGE;
            if (!(opt.dt > 0))
                return tool_usage_error("building", "--dt must be positive");
        } else if (FLAG("--control-dt")) {
            if (f < 0 || quantity("building", "--control-dt", v, LF_DIM_TIME, &opt.control_dt))
                return LF_EUSAGE;
            if (!(opt.control_dt > 0))
                return tool_usage_error("building",
                                        "--control-dt must be positive (to sample every "
                                        "integration step, give the --dt value)");
        } else if (FLAG("--lqr-drift")) {
            if (f < 0 || quantity("building", "--lqr-drift", v, LF_DIM_LENGTH, &opt.lqr.drift_ref))
                return LF_EUSAGE;
        } else if (FLAG("--lqr-velocity")) {
            if (f < 0 ||
                quantity("building", "--lqr-velocity", v, LF_DIM_VELOCITY, &opt.lqr.vel_ref))
                return LF_EUSAGE;
        } else if (FLAG("--lqr-force")) {
            if (f < 0 || quantity("building", "--lqr-force", v, LF_DIM_FORCE, &opt.lqr.force_ref))
                return LF_EUSAGE;
        } else if (FLAG("--clipped-rule")) {
            if (f < 0)
                return LF_EUSAGE;
            if (lf_clipped_rule_parse(v, &opt.clipped_rule, &err) != LF_OK)
                return tool_usage_error("building", "--clipped-rule: %s", err.msg);
            rule_given = 1;
        } else if (FLAG("--sliding-eps")) {
            char *end;
            if (f < 0)
                return LF_EUSAGE;
            opt.sliding.eps = strtod(v, &end);
            if (*end || !(opt.sliding.eps > 0))
                return tool_usage_error("building", "--sliding-eps '%s': a positive rate [1/s]", v);
        } else if (FLAG("--sliding-vhyst")) {
            if (f < 0 ||
                quantity("building", "--sliding-vhyst", v, LF_DIM_VELOCITY, &opt.sliding.v_hyst))
                return LF_EUSAGE;
        } else if (FLAG("--pga")) {
            if (f < 0 || quantity("building", "--pga", v, LF_DIM_ACCEL, &pga))
                return LF_EUSAGE;
            if (!(pga > 0) || pga > LF_GROUND_MAX_ACCEL)
                return tool_usage_error("building", "--pga must be positive and at most 100 g "
                                                    "(no earthquake comes near it)");
        } else if (FLAG("--seed")) {
            char *end;
            unsigned long long sd;
            if (f < 0)
                return LF_EUSAGE;
            errno = 0;
            sd = strtoull(v, &end, 10);
            if (*end || end == v || !(*v >= '0' && *v <= '9') || errno == ERANGE)
                return tool_usage_error("building", "--seed '%s': a whole number from 0 to %llu",
                                        v, (unsigned long long)UINT64_MAX);
            so.seed = (uint64_t)sd;
        } else if (FLAG("--plots")) {
            if (f < 0)
                return LF_EUSAGE;
            plots = v;
        } else if (FLAG("-o")) {
            if (f < 0)
                return LF_EUSAGE;
            csv = v;
        } else if (FLAG("--study")) {
            if (f < 0)
                return LF_EUSAGE;
            if (strcmp(v, "thesis") != 0)
                return tool_usage_error("building", "--study '%s': the study is 'thesis'", v);
            study = v;
        } else {
            return tool_usage_error("building", "unknown option '%s'", argv[k]);
        }
#undef FLAG
    }
    if (lf_control_parse(control_s, &opt.control, &err) != LF_OK)
        return tool_usage_error("building", "%s", err.msg);
    if (opt.control_dt > 0 && !study && opt.control != LF_CONTROL_CLIPPED &&
        opt.control != LF_CONTROL_SLIDING && opt.control != LF_CONTROL_ACTIVE)
        return tool_usage_error("building",
                                "--control-dt is the sampling step of clipped, sliding and "
                                "active control; --control %s samples nothing",
                                control_s);
    if (rule_given && !study && opt.control != LF_CONTROL_CLIPPED &&
        opt.control != LF_CONTROL_SLIDING)
        return tool_usage_error("building",
                                "--clipped-rule applies to --control clipped and sliding");
    if (opt.voltage >= 0 && opt.control != LF_CONTROL_PASSIVE)
        return tool_usage_error("building",
                                "--voltage sets the passive devices' voltage; under --control "
                                "%s %s",
                                control_s,
                                opt.control == LF_CONTROL_NONE ? "no device is installed"
                                                               : "the controller sets it");
    if (parse_storeys(storeys_s, storeys, &nst) != 0)
        return tool_usage_error("building", "--storeys '%s': storey numbers from 1, e.g. 1,2",
                                storeys_s);
    if (ndevfile > 1 && ndevfile != nst)
        return tool_usage_error("building",
                                "%zu --device files for %zu storeys: give one for "
                                "all or one per storey",
                                ndevfile, nst);
    if (damper && ndevfile)
        return tool_usage_error("building", "--damper picks a shipped device; with --device "
                                            "give the file only");
    if (study && (plots || csv || convergence))
        return tool_usage_error("building", "--study runs many cases: --plots, -o and "
                                            "--convergence apply to single runs");
    if (study && (control_given || storeys_given || anchor_given || damper || opt.voltage >= 0))
        return tool_usage_error("building",
                                "--study thesis runs Table 14's own layouts and controls "
                                "(storeys 1, 1-2, 1-3; passive at full voltage, clipped, "
                                "sliding; the MFD and the MR damper): --control, --storeys, "
                                "--anchor, --damper and --voltage apply to single runs");
    if (study && ndevfile > 1)
        return tool_usage_error("building", "--study takes one --device (the MFD)");
    /* inputs */
    if (ground) {
        if (!(g = tool_ground_read(ground, &err))) {
            rc = tool_fail(&err);
            goto done;
        }
    } else if (!(g = lf_ground_synthetic(&so, &err))) {
        rc = tool_fail(&err);
        goto done;
    }
    if (pga > 0 && g->pga > 0)
        lf_ground_scale(g, pga / g->pga);
    if (!quiet)
        fprintf(stderr, "ground: %s%s\n", g->description,
                pga > 0 ? " (scaled to the --pga given)" : "");
    if (!quiet && !ground)
        fprintf(stderr, "ground: no --ground given, so the documented synthetic record "
                        "(--help); give --ground FILE for a real one\n");
    if (structure) {
        if (!(s = tool_structure_read(structure, &err))) {
            rc = tool_fail(&err);
            goto done;
        }
    } else if (!(s = lf_structure_thesis(&err))) {
        rc = tool_fail(&err);
        goto done;
    }
    /* the device files are protected as inputs before -o is checked, so
     * that -o cannot name one of them either */
    for (i = 0; i < ndevfile; i++)
        (void)lf_atomic_protect(devfile[i], NULL);
    if ((rc = tool_output_check(csv)) != LF_OK)
        goto done;
    if (study) {
        const char *mfdf = ndevfile
                               ? devfile[0]
                               : tool_shipped_fit("thesis-table2-mfd200.json", shipbuf, sizeof shipbuf);
        char mrbuf[4096];
        const char *mrf = tool_shipped_fit("mr-bouc-wen-200kN.json", mrbuf, sizeof mrbuf);
        if (!(dev[0] = tool_device_read(mfdf, &err)) || !(mr = tool_device_read(mrf, &err))) {
            rc = tool_fail(&err);
            goto done;
        }
        if (!quiet)
            fprintf(stderr, "study: MFD %s, MR damper %s, structure: %s\n", tool_esc(mfdf),
                    tool_esc(mrf), s->name);
        if ((rc = lf_study_thesis(s, g, dev[0], mr, &opt, &st, &err)) != LF_OK ||
            (rc = json ? lf_study_write_json(stdout, st, &err)
                       : lf_study_write_text(stdout, st, g, &err)) != LF_OK)
            tool_fail(&err);
        goto done;
    }
    /* the devices */
    if (!ndevfile) {
        devfile[0] = tool_shipped_fit(damper && strcmp(damper, "mr") == 0 ? "mr-bouc-wen-200kN.json"
                                                                     : "thesis-table2-mfd200.json",
                                 shipbuf, sizeof shipbuf);
        ndevfile = 1;
    }
    for (i = 0; i < ndevfile; i++) {
        size_t j;
        for (j = 0; j < i && strcmp(devfile[j], devfile[i]) != 0; j++)
            ;
        if (j < i)
            continue; /* the same file: shared below */
        if (!(dev[i] = tool_device_read(devfile[i], &err))) {
            rc = tool_fail(&err);
            goto done;
        }
    }
    if (!(b = lf_building_alloc(s, &err))) {
        rc = tool_fail(&err);
        goto done;
    }
    for (i = 0; i < nst; i++) {
        size_t fi = ndevfile == 1 ? 0 : i, j;
        const lf_device *dv;
        lf_bdevice *bd;
        for (j = 0; j < fi && strcmp(devfile[j], devfile[fi]) != 0; j++)
            ;
        dv = dev[j < fi ? j : fi];
        {
            const char *shown = tool_esc(devfile[fi]), *base = strrchr(shown, '/');
            bd = lf_bdevice_from_device(dv, base ? base + 1 : shown, &err);
        }
        if (!bd || (rc = lf_building_add_device_between(
                        b, strcmp(anchor, "ground") == 0 ? 0 : storeys[i] - 1, storeys[i], bd,
                        &err)) != LF_OK) {
            rc = tool_fail(&err);
            goto done;
        }
    }
    if (!quiet && opt.control != LF_CONTROL_NONE) {
        for (i = 0; i < lf_building_ndevices(b); i++) {
            size_t lo, up;
            const lf_bdevice *bd = lf_building_device(b, i, &lo, &up);
            char from[32];
            if (lo)
                snprintf(from, sizeof from, "floor %zu", lo);
            else
                snprintf(from, sizeof from, "the ground");
            fprintf(stderr, "device %zu: %s between %s and floor %zu\n", i + 1,
                    opt.control == LF_CONTROL_ACTIVE ? "an ideal actuator" : bd->label, from, up);
        }
    }
    if (convergence) {
        if ((rc = lf_building_convergence(b, g, &opt, &conv, &err)) != LF_OK) {
            tool_fail(&err);
            goto done;
        }
        print_convergence(conv, NULL, json);
        goto done;
    }
    opt.record = plots || csv;
    if ((rc = lf_building_run(b, g, &opt, &r, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if (opt.control != LF_CONTROL_NONE) {
        lf_building_options u = opt;
        u.control = LF_CONTROL_NONE;
        u.dt = r->dt;
        if ((rc = lf_building_run(b, g, &u, &unc, &err)) != LF_OK) {
            tool_fail(&err);
            goto done;
        }
    }
    if (json)
        rc = lf_building_write_json(stdout, b, r, unc, g, &opt, &err);
    else
        rc = lf_building_write_text(stdout, b, r, unc, &err);
    if (rc != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if (csv) {
        if ((rc = lf_building_write_csv(csv, r, g, &err)) != LF_OK) {
            tool_fail(&err);
            goto done;
        }
        if (!quiet)
            fprintf(stderr, "wrote %s\n", csv);
    }
    if (plots) {
        char title[160];
        if (tool_mkdir_p(plots) != 0) {
            fprintf(stderr, "lugrefit: building: cannot create the folder '%s': %s\n",
                    tool_esc(plots), strerror(errno));
            rc = LF_ECANTCREAT;
            goto done;
        }
        {
            const char *base = ground ? strrchr(ground, '/') : NULL;
            if (ground)
                snprintf(title, sizeof title, "%s, PGA %.3g g", base ? base + 1 : ground,
                         g->pga / LF_G_MS2);
            else
                snprintf(title, sizeof title, "the synthetic record (seed %llu), PGA %.3g g",
                         (unsigned long long)so.seed, g->pga / LF_G_MS2);
        }
        if ((rc = lf_building_plots(plots, b, r, unc, title, &err)) != LF_OK) {
            tool_fail(&err);
            goto done;
        }
        if (!quiet)
            fprintf(stderr, "wrote the figures to %s/\n", plots);
    }
done:
    lf_study_free(st);
    lf_convergence_free(conv);
    lf_building_result_free(r);
    lf_building_result_free(unc);
    lf_building_free(b);
    for (i = 0; i < MAXDEV; i++)
        lf_device_free(dev[i]);
    lf_device_free(mr);
    lf_structure_free(s);
    lf_ground_free(g);
    return rc;
}
