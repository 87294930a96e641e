/* lugrefit — outputs of the building simulation: text, JSON, CSV, and the
 * thesis study's table (building.h). */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/atomic.h"
#include "lugrefit/building.h"

double lf_building_reduction(double controlled, double uncontrolled)
{
    return uncontrolled != 0.0 ? 100.0 * (1.0 - controlled / uncontrolled) : NAN;
}

static int stream_ok(FILE *fp, lf_error *err)
{
    if (ferror(fp))
        return lf_error_set(err, LF_ECANTCREAT, "cannot write the output");
    return LF_OK;
}

static void pct(char *buf, size_t n, double v)
{
    if (isnan(v))
        snprintf(buf, n, "-");
    else
        snprintf(buf, n, "%.1f%%", v);
}

int lf_building_write_text(FILE *fp, const lf_building *b, const lf_building_result *r,
                           const lf_building_result *unc, lf_error *err)
{
    const lf_structure *s;
    size_t i, d;
    char p1[16], p2[16], p3[16];
    if (!fp || !b || !r)
        return lf_error_set(err, LF_EINTERNAL, "lf_building_write_text: NULL argument");
    s = lf_building_structure(b);
    fprintf(fp, "%s, %zu floor%s; control %s", s->name, s->n, s->n == 1 ? "" : "s",
            lf_control_name(r->control));
    if (r->control == LF_CONTROL_CLIPPED || r->control == LF_CONTROL_SLIDING)
        fprintf(fp, " (%s)", r->clipped_rule == LF_CLIPPED_DYKE ? "Dyke et al.'s clipped rule"
                                                                  : "the thesis's clipped rule");
    fprintf(fp, "; dt %g s", r->dt);
    if (r->control_dt > 0)
        fprintf(fp, ", the controller sampling every %g s", r->control_dt);
    fprintf(fp, "; %g s simulated\n", r->duration);
    if (unc) {
        fprintf(fp, "\n%-7s %28s   %28s   %28s\n", "", "peak inter-storey drift [mm]",
                "peak absolute accel. [m/s2]", "peak displacement [mm]");
        fprintf(fp, "%-7s %9s %9s %8s   %9s %9s %8s   %9s %9s %8s\n", "storey", "uncontr.", "this",
                "red.", "uncontr.", "this", "red.", "uncontr.", "this", "red.");
        for (i = 0; i < s->n; i++) {
            pct(p1, sizeof p1, lf_building_reduction(r->peak_drift[i], unc->peak_drift[i]));
            pct(p2, sizeof p2, lf_building_reduction(r->peak_accel[i], unc->peak_accel[i]));
            pct(p3, sizeof p3, lf_building_reduction(r->peak_disp[i], unc->peak_disp[i]));
            fprintf(fp, "%-7zu %9.3f %9.3f %8s   %9.3f %9.3f %8s   %9.3f %9.3f %8s\n", i + 1,
                    unc->peak_drift[i] * 1e3, r->peak_drift[i] * 1e3, p1, unc->peak_accel[i],
                    r->peak_accel[i], p2, unc->peak_disp[i] * 1e3, r->peak_disp[i] * 1e3, p3);
        }
    } else {
        fprintf(fp, "\n%-7s %12s %12s %12s\n", "storey", "drift [mm]", "accel [m/s2]", "disp [mm]");
        for (i = 0; i < s->n; i++)
            fprintf(fp, "%-7zu %12.3f %12.3f %12.3f\n", i + 1, r->peak_drift[i] * 1e3,
                    r->peak_accel[i], r->peak_disp[i] * 1e3);
    }
    if (r->nd) {
        fprintf(fp, "\n%-3s %-7s %-40s %10s %10s %9s %11s %7s\n", "dev", "floors", "model",
                "force [kN]", "stroke[mm]", "work [kJ]", "dissip.[kJ]", "mean V");
        for (d = 0; d < r->nd; d++) {
            size_t lo, up;
            const lf_bdevice *dv = lf_building_device(b, d, &lo, &up);
            const char *label = r->control == LF_CONTROL_ACTIVE ? "ideal actuator (LQR force)"
                                : dv                            ? dv->label
                                                                : "?";
            fprintf(fp, "%-3zu %zu-%-5zu %-40.40s %10.1f %10.3f %9.3f %11.3f %7.2f\n", d + 1, lo,
                    up, label, r->peak_force[d] * 1e-3, r->peak_stroke[d] * 1e3, r->work[d] * 1e-3,
                    r->dissipated[d] * 1e-3, r->mean_voltage[d]);
        }
    }
    fprintf(fp,
            "\nenergy [kJ]: input %.3f = kinetic %.3f + strain %.3f + structural damping %.3f"
            " + devices %.3f; the balance closes to %.1e of the input\n",
            r->e_input * 1e-3, r->e_kinetic * 1e-3, r->e_strain * 1e-3, r->e_damping * 1e-3,
            r->e_devices * 1e-3, r->balance);
    if (!isnan(r->riccati_residual))
        fprintf(fp, "LQR: Riccati residual %.1e (relative)\n", r->riccati_residual);
    if (r->nd && r->control != LF_CONTROL_ACTIVE)
        fprintf(fp,
                "device coupling: %.2f trial passes per step (largest last change %.1e "
                "of the force scale)\n",
                r->nsteps ? (double)r->coupling_passes / (double)r->nsteps : 0.0,
                r->coupling_worst);
    return stream_ok(fp, err);
}

/* ---- JSON ---------------------------------------------------------------- */

static json_t *jnum(double v) { return isfinite(v) ? json_real(v) : json_null(); }

static json_t *jarr(const double *v, size_t n)
{
    json_t *a = json_array();
    size_t i;
    for (i = 0; i < n; i++)
        json_array_append_new(a, jnum(v[i]));
    return a;
}

static json_t *peaks(const lf_building_result *r)
{
    json_t *o = json_object();
    json_object_set_new(o, "peak_drift", jarr(r->peak_drift, r->n));
    json_object_set_new(o, "peak_accel", jarr(r->peak_accel, r->n));
    json_object_set_new(o, "peak_disp", jarr(r->peak_disp, r->n));
    return o;
}

static json_t *red_arr(const double *a, const double *u, size_t n)
{
    json_t *j = json_array();
    size_t i;
    for (i = 0; i < n; i++)
        json_array_append_new(j, jnum(lf_building_reduction(a[i], u[i])));
    return j;
}

static int dump_line(FILE *fp, json_t *root, lf_error *err)
{
    int bad = json_dumpf(root, fp, JSON_REAL_PRECISION(12) | JSON_COMPACT) != 0;
    json_decref(root);
    if (bad || fputc('\n', fp) == EOF)
        return lf_error_set(err, LF_ECANTCREAT, "cannot write the JSON output");
    return stream_ok(fp, err);
}

int lf_building_write_json(FILE *fp, const lf_building *b, const lf_building_result *r,
                           const lf_building_result *unc, const lf_ground *g,
                           const lf_building_options *opt, lf_error *err)
{
    json_t *root, *devs, *en;
    size_t d;
    (void)opt; /* the run's own step and control step are in r */
    if (!fp || !b || !r)
        return lf_error_set(err, LF_EINTERNAL, "lf_building_write_json: NULL argument");
    if (!unc && r->control == LF_CONTROL_NONE)
        unc = r; /* the bare building is its own reference: reductions 0 */
    root = peaks(r);
    if (unc) {
        json_object_set_new(root, "uncontrolled", peaks(unc));
        json_object_set_new(root, "reduction_drift_pct",
                            red_arr(r->peak_drift, unc->peak_drift, r->n));
        json_object_set_new(root, "reduction_accel_pct",
                            red_arr(r->peak_accel, unc->peak_accel, r->n));
        json_object_set_new(root, "reduction_disp_pct",
                            red_arr(r->peak_disp, unc->peak_disp, r->n));
    }
    json_object_set_new(root, "peak_device_force", jarr(r->peak_force, r->nd));
    json_object_set_new(root, "peak_device_stroke", jarr(r->peak_stroke, r->nd));
    devs = json_array();
    for (d = 0; d < r->nd; d++) {
        size_t lo, up;
        const lf_bdevice *dv = lf_building_device(b, d, &lo, &up);
        json_t *o = json_object();
        json_object_set_new(o, "lower", json_integer((json_int_t)lo));
        json_object_set_new(o, "upper", json_integer((json_int_t)up));
        json_object_set_new(o, "model",
                            json_string(r->control == LF_CONTROL_ACTIVE ? "ideal actuator"
                                        : dv                            ? dv->label
                                                                        : "?"));
        json_object_set_new(o, "work", jnum(r->work[d]));
        json_object_set_new(o, "dissipated", jnum(r->dissipated[d]));
        json_object_set_new(o, "mean_voltage", jnum(r->mean_voltage[d]));
        json_array_append_new(devs, o);
    }
    json_object_set_new(root, "devices", devs);
    en = json_object();
    json_object_set_new(en, "input", jnum(r->e_input));
    json_object_set_new(en, "kinetic", jnum(r->e_kinetic));
    json_object_set_new(en, "strain", jnum(r->e_strain));
    json_object_set_new(en, "damping", jnum(r->e_damping));
    json_object_set_new(en, "devices", jnum(r->e_devices));
    json_object_set_new(en, "balance", jnum(r->balance));
    json_object_set_new(root, "energy", en);
    json_object_set_new(root, "control", json_string(lf_control_name(r->control)));
    if (r->control == LF_CONTROL_CLIPPED || r->control == LF_CONTROL_SLIDING)
        json_object_set_new(root, "clipped_rule",
                            json_string(lf_clipped_rule_name(r->clipped_rule)));
    json_object_set_new(root, "dt", jnum(r->dt));
    json_object_set_new(root, "control_dt", r->control_dt > 0 ? jnum(r->control_dt) : json_null());
    json_object_set_new(root, "duration", jnum(r->duration));
    json_object_set_new(root, "riccati_residual", jnum(r->riccati_residual));
    json_object_set_new(root, "structure", json_string(lf_building_structure(b)->name));
    if (g)
        json_object_set_new(root, "ground", json_string(g->description));
    json_object_set_new(root, "seconds", jnum(r->seconds));
    return dump_line(fp, root, err);
}

/* ---- CSV ----------------------------------------------------------------- */

int lf_building_write_csv(const char *path, const lf_building_result *r, const lf_ground *g,
                          lf_error *err)
{
    lf_atomic *a;
    FILE *fp;
    size_t k, i, d, n, nd;
    if (!path || !r)
        return lf_error_set(err, LF_EINTERNAL, "lf_building_write_csv: NULL argument");
    if (!r->t)
        return lf_error_set(err, LF_EUSAGE, "the run kept no time histories (record)");
    if (!(a = lf_atomic_open(path, err)))
        return LF_ECANTCREAT;
    fp = lf_atomic_stream(a);
    n = r->n, nd = r->nd;
    fprintf(fp, "time [s],ground accel [m/s2]");
    for (i = 0; i < n; i++)
        fprintf(fp, ",drift_%zu [m]", i + 1);
    for (i = 0; i < n; i++)
        fprintf(fp, ",accel_%zu [m/s2]", i + 1);
    for (i = 0; i < n; i++)
        fprintf(fp, ",disp_%zu [m]", i + 1);
    for (i = 0; i < n; i++)
        fprintf(fp, ",vel_%zu [m/s]", i + 1);
    for (d = 0; d < nd; d++)
        fprintf(fp, ",force_%zu [N],stroke_%zu [m],volt_%zu [V],freq_%zu [N]", d + 1, d + 1, d + 1,
                d + 1);
    fputc('\n', fp);
    for (k = 0; k <= r->nsteps; k++) {
        fprintf(fp, "%.10g,%.10g", r->t[k], g ? lf_ground_at(g, r->t[k]) : 0.0);
        for (i = 0; i < n; i++)
            fprintf(fp, ",%.10g", r->drift[k * n + i]);
        for (i = 0; i < n; i++)
            fprintf(fp, ",%.10g", r->accel[k * n + i]);
        for (i = 0; i < n; i++)
            fprintf(fp, ",%.10g", r->disp[k * n + i]);
        for (i = 0; i < n; i++)
            fprintf(fp, ",%.10g", r->vel[k * n + i]);
        for (d = 0; d < nd; d++) {
            double fq = r->freq[k * nd + d];
            fprintf(fp, ",%.10g,%.10g,%.6g,", r->force[k * nd + d], r->stroke[k * nd + d],
                    r->volt[k * nd + d]);
            if (isnan(fq))
                fputs("nan", fp);
            else
                fprintf(fp, "%.10g", fq);
        }
        fputc('\n', fp);
    }
    return lf_atomic_commit(a, err);
}

/* ---- the study ----------------------------------------------------------- */

static const char *control_long(lf_control c)
{
    switch (c) {
    case LF_CONTROL_PASSIVE:
        return "passive (full voltage)";
    case LF_CONTROL_CLIPPED:
        return "clipped (LQR)";
    case LF_CONTROL_SLIDING:
        return "clipped + sliding mode";
    default:
        return lf_control_name(c);
    }
}

static void num(char *buf, size_t n, double v, int prec)
{
    if (isnan(v))
        snprintf(buf, n, "-");
    else
        snprintf(buf, n, "%.*f", prec, v);
}

/* "passive > clipped ~ sliding": the three controls of a layout (rows
 * passive, clipped, sliding in that order) ranked by the reduction of
 * storey 1 (which = 0) or 3, ours (thesis = 0) or the thesis's; "~" when
 * two neighbours differ by less than 0.5 points */
static void rank3(const lf_study_row *rows, int which, int thesis, char *buf, size_t size)
{
    static const char *names[3] = {"passive", "clipped", "sliding"};
    double v[3];
    int o[3] = {0, 1, 2}, i, j;
    size_t len = 0;
    for (i = 0; i < 3; i++)
        v[i] = thesis ? rows[i].thesis[which] : rows[i].red_drift[which];
    for (i = 0; i < 3; i++)
        for (j = i + 1; j < 3; j++)
            if (v[o[j]] > v[o[i]]) {
                int tmp = o[i];
                o[i] = o[j], o[j] = tmp;
            }
    buf[0] = '\0';
    for (i = 0; i < 3 && len < size; i++)
        len += (size_t)snprintf(buf + len, size - len, "%s%s %.*f",
                                i == 0 ? "" : (v[o[i - 1]] - v[o[i]] < 0.5 ? " ~ " : " > "),
                                names[o[i]], thesis ? 2 : 1, v[o[i]]);
}

int lf_study_write_text(FILE *fp, const lf_study *st, const lf_ground *g, lf_error *err)
{
    size_t i;
    const lf_building_result *u;
    char a[16], b[16], c[16], d[16], e[16], f[16];
    if (!fp || !st || !st->uncontrolled)
        return lf_error_set(err, LF_EINTERNAL, "lf_study_write_text: NULL argument");
    u = st->uncontrolled;
    fprintf(fp, "The thesis's Table 14: reduction of the peak inter-storey drift against the "
                "uncontrolled building [%%]\n\n");
    fprintf(fp, "%-26s %-23s %14s %14s %15s %7s %6s\n", "", "", "storey 1", "storey 3",
            "ground-anchored", "peak", "mean");
    fprintf(fp, "%-26s %-23s %6s %7s %6s %7s %7s %7s %7s %6s\n", "devices", "control", "ours",
            "thesis", "ours", "thesis", "s1", "s3", "F [kN]", "V");
    for (i = 0; i < st->nrows; i++) {
        const lf_study_row *r = &st->rows[i];
        char where[40];
        if (strcmp(r->layout, "1") == 0)
            snprintf(where, sizeof where, "one %s at storey 1",
                     strcmp(r->damper, "mr") == 0 ? "MR damper" : "MFD");
        else
            snprintf(where, sizeof where, "two MFDs, storeys %c and %c", r->layout[0],
                     r->layout[2]);
        num(a, sizeof a, r->red_drift[0], 1);
        num(b, sizeof b, r->thesis[0], 2);
        num(c, sizeof c, r->red_drift[1], 1);
        num(d, sizeof d, r->thesis[1], 2);
        num(e, sizeof e, r->ground_red[0], 1);
        num(f, sizeof f, r->ground_red[1], 1);
        fprintf(fp, "%-26s %-23s %6s %7s %6s %7s %7s %7s %7.1f %6.2f\n", where,
                control_long(r->control), a, b, c, d, e, f, r->peak_force * 1e-3, r->mean_voltage);
    }
    {
        double hc = st->rows[1].res->dt, hm = st->rows[st->nrows - 1].res->dt;
        fprintf(fp,
                "\nuncontrolled: peak drift of storeys 1, 2, 3 %.3f, %.3f, %.3f mm; integration "
                "step %g s",
                u->peak_drift[0] * 1e3, u->peak_drift[1] * 1e3, u->peak_drift[2] * 1e3, st->dt);
        if (hc == hm)
            fprintf(fp, " (%g s under clipped and sliding control and with the MR damper)", hc);
        else
            fprintf(fp, " (%g s under clipped and sliding control, %g s with the MR damper)", hc,
                    hm);
        fprintf(fp, ", controllers sampled every %g s\n", st->control_dt);
    }
    num(a, sizeof a, st->mfd_vs_mr[0], 1);
    num(b, sizeof b, st->mfd_vs_mr[1], 1);
    fprintf(fp,
            "MFD against the MR damper at storey 1 (the thesis's 1 - d_MFD/d_MR of the "
            "storey-1 drift): passive %s%% (thesis: \"negligible\", below 1%%), clipped "
            "%s%% (thesis: 5.33%%)\n",
            a, b);
    num(a, sizeof a, st->passive_vs_sliding, 1);
    fprintf(fp,
            "passive MFD against the sliding-controlled one at storey 1 (1 - "
            "d_passive/d_sliding): %s%% (thesis, Table 11 and its text: 13.65%%)\n",
            a);
    fprintf(fp,
            "ideal LQR actuators at the same places (drift weight 1/(%g mm)^2): storeys 1 / 3 "
            "reduced by %.1f / %.1f %% (one, peak %.0f kN), %.1f / %.1f %% (storeys 1-2, %.0f "
            "kN), %.1f / %.1f %% (storeys 1-3, %.0f kN); one held to the %.0f kN rating "
            "(drift weight %.2f mm, peak %.0f kN): %.1f / %.1f %%\n",
            st->drift_ref * 1e3, st->active[0][0], st->active[0][1], st->active_force[0] * 1e-3,
            st->active[1][0], st->active[1][1], st->active_force[1] * 1e-3, st->active[2][0],
            st->active[2][1], st->active_force[2] * 1e-3, st->force_ref * 1e-3,
            st->rated_drift_ref * 1e3, st->rated_force * 1e-3, st->rated[0], st->rated[1]);
    /* the orderings of the controls per layout, ours beside the thesis's */
    fprintf(fp, "\nThe controls ranked per layout (\"~\": within 0.5 points), storey 1 | storey 3:\n");
    for (i = 0; i < 3; i++) {
        const lf_study_row *rr = &st->rows[3 * i];
        char o1[64], o3[64], t1[64], t3[64];
        rank3(rr, 0, 0, o1, sizeof o1);
        rank3(rr, 1, 0, o3, sizeof o3);
        rank3(rr, 0, 1, t1, sizeof t1);
        rank3(rr, 1, 1, t3, sizeof t3);
        fprintf(fp, "  %-26s ours   %-33s | %s\n", i == 0 ? "one MFD at storey 1"
                                                    : i == 1 ? "two MFDs, storeys 1 and 2"
                                                             : "two MFDs, storeys 1 and 3",
                o1, o3);
        fprintf(fp, "  %-26s thesis %-33s | %s\n", "", t1, t3);
    }
    fprintf(fp, "\nWhy ours differs from the thesis\n");
    {
        const lf_study_row *p1 = &st->rows[0], *c1 = &st->rows[1];
        const lf_study_row *p12 = &st->rows[3], *p13 = &st->rows[6];
        double top = 0, dmax = 0;
        size_t ftop = 0, dtop = 0;
        for (i = 0; i < u->n; i++) {
            if (u->peak_disp[i] > top)
                top = u->peak_disp[i], ftop = i;
            if (u->peak_drift[i] > dmax)
                dmax = u->peak_drift[i], dtop = i;
        }
        fprintf(fp,
                "1. The record and the scaling. Ours: %s, simulated for %g s (free vibration "
                "after its end). The thesis used El Centro NS from vibrationdata.com (its Figure "
                "37) without giving the version or length; catalogues list 31 to 54 s versions "
                "with PGA 0.32-0.35 g. The thesis scaled its building \"to obtain a maximum "
                "deflection of 0.005m when submitted to El Centro\"; our uncontrolled floors "
                "peak at %.2f, %.2f and %.2f mm (floors 1-3): the largest, floor %zu, is %.1f "
                "times that target, and the largest drift (storey %zu, %.2f mm) %.1f times it; "
                "only floor 1 is near the thesis's Figure 39 (about 6 mm). Scaled to the target "
                "(x%.3f, PGA %.3f g) a friction device of the same strength weighs more: the "
                "passive one-MFD case reduces storeys 1 and 3 by %.1f and %.1f %% (ours %.1f "
                "and %.1f) - closer to the thesis's 26.98 and 18.67, still short.\n",
                g ? g->description : "(record)", u->duration, u->peak_disp[0] * 1e3,
                u->peak_disp[1] * 1e3, u->peak_disp[2] * 1e3, ftop + 1, top / 0.005, dtop + 1,
                dmax * 1e3, dmax / 0.005, st->target_scale, st->target_pga / 9.80665,
                st->target[0], st->target[1], p1->red_drift[0], p1->red_drift[1]);
        fprintf(fp,
                "2. The device's strength and Table 2's units. Our MFD (Table 2 read in SI: "
                "sigma0 = 5e7 N/m, Fc = 160 kN, Fs = 187 kN) peaks at %.0f kN, and its "
                "presliding range Fc/sigma0 = 3.2 mm is half of the %.1f mm drift, so it "
                "works largely as a spring. Read literally (\"50,000,000 kN/m\" = 5e10 N/m, "
                "3.2 um presliding) the passive one-MFD case reduces storeys 1 and 3 by %.1f "
                "and %.1f %% (ours %.1f and %.1f): the reading moves the result by about a "
                "point. Either way, %.0f kN is only %.0f %% of the storey-1 elastic force of "
                "the uncontrolled building (k1*d1 = %.2f MN), so a reduction near 27 %% "
                "(thesis) would need several times the force; the units inside the thesis's "
                "MATLAB model are not known.\n",
                p1->peak_force * 1e-3, u->peak_drift[0] * 1e3, st->sigma0_literal[0],
                st->sigma0_literal[1], p1->red_drift[0], p1->red_drift[1], p1->peak_force * 1e-3,
                100.0 * p1->peak_force / (st->k1 * u->peak_drift[0]),
                st->k1 * u->peak_drift[0] * 1e-6);
        fprintf(fp,
                "3. Where the devices act. Ours: a device at storey s acts between floors "
                "s-1 and s. If each device acted between its floor and the ground instead (the "
                "thesis's E_f with a 1 at each device's floor), the thesis's pattern appears "
                "(\"ground-anchored\" columns): for storey 1 the passive layouts rank 1-2 > "
                "1-3 > 1 (%.1f > %.1f > %.1f %%; thesis 44.62 > 29.61 > 26.98), storeys 1-2 "
                "become the best layout for storey 3 (%.1f %% against %.1f %% with storeys "
                "1-3), and storeys 1-3 reduce storey 3 less than one MFD does (%.1f against "
                "%.1f %%), as in the thesis (16.41 against 18.67). With devices between "
                "floors, a device in storey 3 helps storey 3 most (%.1f %% against %.1f %% for "
                "storeys 1-2). The pattern fits; the magnitudes stay about half the "
                "thesis's.\n",
                p12->ground_red[0], p13->ground_red[0], p1->red_drift[0], p12->ground_red[1],
                p13->ground_red[1], p13->ground_red[1], p1->red_drift[1], p13->red_drift[1],
                p12->red_drift[1]);
        fprintf(fp,
                "4. Q and R are not given (section 5.3.1: \"chosen by the designer\"). Ours: "
                "Bryson's rule with drifts weighted 1/(%g mm)^2 and device forces 1/(%.0f "
                "kN)^2; with it the ideal LQR force peaks at %.0f kN with one device (%.1f times "
                "the rating). The clipped one-MFD case reduces storeys 1 and 3 by %.1f and "
                "%.1f %% with 5 mm, %.1f and %.1f %% with %g mm, %.1f and %.1f %% with 1 mm: "
                "the weight moves the controlled rows by points, but weighting the drift harder "
                "than 2 mm gains little, since the rule can only switch a device of ~%.0f kN "
                "on and off (mean %.1f V). The ideal actuators are the "
                "optimum of the LQR's quadratic cost, not a bound on the peak drift: held to "
                "the rating they reduce storey 1 by %.1f %%, no more than the passive MFD's "
                "%.1f %% at %.0f kN.\n",
                st->drift_ref * 1e3, st->force_ref * 1e-3, st->active_force[0] * 1e-3,
                st->active_force[0] / st->force_ref, st->q_soft[0], st->q_soft[1],
                c1->red_drift[0], c1->red_drift[1], st->drift_ref * 1e3, st->q_hard[0],
                st->q_hard[1], c1->peak_force * 1e-3, c1->mean_voltage, st->rated[0],
                p1->red_drift[0], p1->peak_force * 1e-3);
        fprintf(fp,
                "5. The sliding controller's voltage lag eta and gain epsilon are not "
                "given (section 5.3.3); for an MFD without lag (Table 2 has none) ours uses "
                "eta = the control step (%g ms), epsilon = 50 1/s, and the clipped rule below "
                "the Stribeck velocity. The law assumes settled bristles; with Table 2's "
                "sigma0 they need g/(sigma0 |v|) = 60 ms at 0.05 m/s, and on a test stroke "
                "the law then misses the required force by about 20 %% of Fc (1 %% once "
                "sigma0 >= 5e9 N/m; tests/test_building.c). Our controllers sample the state "
                "every %g ms and hold the voltage (zero-order hold); the thesis's MATLAB "
                "sampling is not stated.\n",
                st->control_dt * 1e3, st->control_dt * 1e3);
        if (!isnan(st->beta) && !isnan(st->light[0]))
            fprintf(fp,
                    "6. The building is heavily damped. C = %.4g s * K (to the printed digits) "
                    "is stiffness-proportional damping with ratios %.1f, %.1f and %.1f %% in "
                    "modes 1-3 (zeta = %.4g s * omega): the structure dissipates most of the "
                    "input itself, which leaves a 200 kN device little to add. Perhaps 2 %% "
                    "damping was meant; with a tenth of C (zeta1 = %.1f %%) the uncontrolled "
                    "storey-1 drift becomes %.1f mm and the passive one-MFD case reduces "
                    "storeys 1 and 3 by %.1f and %.1f %%: still not the thesis's 26.98 and "
                    "18.67.\n",
                    st->beta, 100 * st->zeta[0], 100 * st->zeta[1], 100 * st->zeta[2],
                    0.5 * st->beta, 10 * st->zeta[0], st->light_unc_drift1 * 1e3, st->light[0],
                    st->light[1]);
        num(a, sizeof a, st->mfd_vs_mr[0], 1);
        num(b, sizeof b, st->mfd_vs_mr[1], 1);
        fprintf(fp,
                "7. The MR damper's parameters are not printed; ours is Spencer et al. (1997) "
                "scaled to 200 kN (fits/README.md), and it peaks at %.0f kN against the MFD's "
                "%.0f: it does slightly better (the thesis's 1 - d_MFD/d_MR: %s %% passive, "
                "%s %% clipped, where the thesis has \"less than 1 %%\" and +5.33 %%).\n",
                st->rows[9].peak_force * 1e-3, p1->peak_force * 1e-3, a, b);
        fprintf(fp,
                "8. The thesis disagrees with itself: section 6.1.1 says the first-floor "
                "peak is \"reduced by almost 37%%\" where Table 4 gives 26.98 %%; Table 11 "
                "prints \"-13.65%%\" where the text says the passive MFD \"performs a reduction "
                "of 13.65%% in comparison with the controlled MFD\", and from Table 14's own "
                "26.98 and 13.33 %% that ratio would be 15.8 %% (ours %.1f %%). (Table 14's "
                "rows are read as labelled in sections 6.1-6.3: the OCR splits the labels "
                "\"MFD controlled with clipped rule and a sliding controller\" over two lines, "
                "so their \"...and a sliding controller\" tails stand apart.)\n",
                st->passive_vs_sliding);
    }
    fprintf(fp,
            "\n(%zu runs in %.2f s: the uncontrolled building, %zu cases, 6 "
            "ground-anchored, 3 active and %zu sensitivity runs)\n",
            st->nruns, st->seconds, st->nrows, st->nruns - st->nrows - 10);
    return stream_ok(fp, err);
}

int lf_study_write_json(FILE *fp, const lf_study *st, lf_error *err)
{
    json_t *root, *cases, *o, *sens;
    size_t i;
    if (!fp || !st)
        return lf_error_set(err, LF_EINTERNAL, "lf_study_write_json: NULL argument");
    root = json_object();
    cases = json_array();
    for (i = 0; i < st->nrows; i++) {
        const lf_study_row *r = &st->rows[i];
        o = json_object();
        json_object_set_new(o, "layout", json_string(r->layout));
        json_object_set_new(o, "damper", json_string(r->damper));
        json_object_set_new(o, "control", json_string(lf_control_name(r->control)));
        json_object_set_new(o, "reduction_drift_pct", jarr(r->red_drift, 2));
        json_object_set_new(o, "thesis_pct", jarr(r->thesis, 2));
        json_object_set_new(o, "ground_anchored_pct", jarr(r->ground_red, 2));
        json_object_set_new(o, "peak_device_force", jnum(r->peak_force));
        json_object_set_new(o, "mean_voltage", jnum(r->mean_voltage));
        json_object_set_new(o, "peak_drift", jarr(r->res->peak_drift, r->res->n));
        json_array_append_new(cases, o);
    }
    json_object_set_new(root, "cases", cases);
    json_object_set_new(root, "uncontrolled", peaks(st->uncontrolled));
    o = json_object();
    json_object_set_new(o, "passive", jnum(st->mfd_vs_mr[0]));
    json_object_set_new(o, "clipped", jnum(st->mfd_vs_mr[1]));
    json_object_set_new(o, "thesis_passive", json_string("negligible (< 1 %)"));
    json_object_set_new(o, "thesis_clipped", jnum(st->thesis_mfd_vs_mr[1]));
    json_object_set_new(root, "mfd_vs_mr_pct", o);
    o = json_object();
    json_object_set_new(o, "ours", jnum(st->passive_vs_sliding));
    json_object_set_new(o, "thesis", jnum(st->thesis_passive_vs_sliding));
    json_object_set_new(root, "passive_vs_sliding_pct", o);
    sens = json_object();
    json_object_set_new(sens, "passive_sigma0_5e10_pct", jarr(st->sigma0_literal, 2));
    json_object_set_new(sens, "clipped_drift_ref_5mm_pct", jarr(st->q_soft, 2));
    json_object_set_new(sens, "clipped_drift_ref_1mm_pct", jarr(st->q_hard, 2));
    json_object_set_new(sens, "modal_damping_ratios", jarr(st->zeta, 3));
    json_object_set_new(sens, "passive_tenth_damping_pct", jarr(st->light, 2));
    json_object_set_new(sens, "uncontrolled_tenth_damping_drift1", jnum(st->light_unc_drift1));
    json_object_set_new(sens, "record_scale_to_5mm", jnum(st->target_scale));
    json_object_set_new(sens, "record_pga_at_5mm", jnum(st->target_pga));
    json_object_set_new(sens, "passive_record_at_5mm_pct", jarr(st->target, 2));
    {
        static const char *lays[3] = {"1", "1,2", "1,3"};
        json_t *act = json_array();
        for (i = 0; i < 3; i++) {
            o = json_object();
            json_object_set_new(o, "layout", json_string(lays[i]));
            json_object_set_new(o, "reduction_drift_pct", jarr(st->active[i], 2));
            json_object_set_new(o, "peak_force", jnum(st->active_force[i]));
            json_array_append_new(act, o);
        }
        json_object_set_new(root, "active", act);
        o = json_object();
        json_object_set_new(o, "drift_ref", jnum(st->rated_drift_ref));
        json_object_set_new(o, "peak_force", jnum(st->rated_force));
        json_object_set_new(o, "reduction_drift_pct", jarr(st->rated, 2));
        json_object_set_new(root, "active_at_rating", o);
    }
    json_object_set_new(root, "sensitivity", sens);
    json_object_set_new(root, "dt", jnum(st->dt));
    json_object_set_new(root, "seconds", jnum(st->seconds));
    return dump_line(fp, root, err);
}
