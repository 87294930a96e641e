/* lugrefit — the thesis's study: every case of Table 14, the MFD against
 * the MR damper, and the sensitivities that explain the differences. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "building/priv.h"
#include "lugrefit/building.h"
#include "lugrefit/device.h"
#include "lugrefit/model.h"
#include "lugrefit/params.h"

void lf_study_free(lf_study *st)
{
    size_t i;
    if (!st)
        return;
    for (i = 0; i < st->nrows; i++)
        lf_building_result_free(st->rows[i].res);
    free(st->rows);
    lf_building_result_free(st->uncontrolled);
    free(st);
}

/* One run: devices of dev at the storeys listed (0-terminated), each
 * between its storey's floors or (ground) between its floor and the
 * ground. */
static int run_case(const lf_structure *s, const lf_ground *g, const size_t *storeys, int ground,
                    const lf_device *dev, lf_control control, const lf_building_options *base,
                    lf_building_result **res, size_t *counter, lf_error *err)
{
    lf_building *b = lf_building_alloc(s, err);
    lf_building_options o = *base;
    size_t k;
    int rc = LF_OK;
    if (!b)
        return err ? err->status : LF_EINTERNAL;
    for (k = 0; storeys[k] && rc == LF_OK; k++) {
        lf_bdevice *bd = lf_bdevice_from_device(dev, NULL, err);
        if (!bd) {
            rc = err ? err->status : LF_EINTERNAL;
            break;
        }
        rc = lf_building_add_device_between(b, ground ? 0 : storeys[k] - 1, storeys[k], bd, err);
    }
    o.control = control;
    o.record = 0;
    if (rc == LF_OK)
        rc = lf_building_run(b, g, &o, res, err);
    if (rc == LF_OK && counter)
        (*counter)++;
    lf_building_free(b);
    return rc;
}

static void reductions(const lf_building_result *r, const lf_building_result *u, double *out)
{
    out[0] = lf_building_reduction(r->peak_drift[0], u->peak_drift[0]);
    out[1] = lf_building_reduction(r->peak_drift[2], u->peak_drift[2]);
}

/* A copy of an MFD with its friction element's sigma0 replaced. */
static lf_device *mfd_with_sigma0(const lf_device *mfd, double sigma0, lf_error *err)
{
    const lf_paramset *fr = lf_device_friction(mfd);
    lf_paramset *cp;
    lf_device *d = NULL;
    if (!fr || lf_device_kind_of(mfd) != LF_DEVICE_MFD) {
        lf_error_set(err, LF_EUSAGE, "not an MFD");
        return NULL;
    }
    if (!(cp = lf_paramset_convert(fr, fr->model, NULL, err)))
        return NULL;
    if (lf_paramset_set(cp, "sigma0", sigma0, err) == LF_OK)
        d = lf_device_mfd_new(cp, lf_device_mfd(mfd), err);
    lf_paramset_free(cp);
    return d;
}

int lf_study_thesis(const lf_structure *s, const lf_ground *g, const lf_device *mfd,
                    const lf_device *mr, const lf_building_options *opt, lf_study **out,
                    lf_error *err)
{
    /* Table 14 (storey 1, storey 3) in the order of its rows */
    static const struct {
        size_t storeys[3];
        const char *layout;
        lf_control control;
        double thesis[2];
    } cases[9] = {
        {{1, 0, 0}, "1", LF_CONTROL_PASSIVE, {26.98, 18.67}},
        {{1, 0, 0}, "1", LF_CONTROL_CLIPPED, {13.76, 17.18}},
        {{1, 0, 0}, "1", LF_CONTROL_SLIDING, {13.33, 17.83}},
        {{1, 2, 0}, "1,2", LF_CONTROL_PASSIVE, {44.62, 55.03}},
        {{1, 2, 0}, "1,2", LF_CONTROL_CLIPPED, {48.95, 58.15}},
        {{1, 2, 0}, "1,2", LF_CONTROL_SLIDING, {39.08, 39.90}},
        {{1, 3, 0}, "1,3", LF_CONTROL_PASSIVE, {29.61, 16.41}},
        {{1, 3, 0}, "1,3", LF_CONTROL_CLIPPED, {31.95, 17.09}},
        {{1, 3, 0}, "1,3", LF_CONTROL_SLIDING, {26.87, 19.01}},
    };
    static const size_t one[2] = {1, 0};
    lf_building_options base;
    lf_study *st;
    lf_building_result *tmp = NULL;
    lf_device *lit = NULL;
    size_t i;
    int rc = LF_OK;
    double t0 = lfb_now();
    if (!out)
        return lf_error_set(err, LF_EINTERNAL, "lf_study_thesis: NULL out");
    *out = NULL;
    if (!s || !g || !mfd || !mr)
        return lf_error_set(err, LF_EINTERNAL, "lf_study_thesis: NULL argument");
    if (s->n < 3)
        return lf_error_set(err, LF_EUSAGE,
                            "the thesis's study needs at least 3 floors (the "
                            "structure has %zu)",
                            s->n);
    if (lf_device_kind_of(mfd) != LF_DEVICE_MFD)
        return lf_error_set(err, LF_EUSAGE,
                            "the study's device must be an MFD (model mfd), "
                            "not '%s'",
                            lf_device_model(mfd));
    if (lf_device_kind_of(mr) != LF_DEVICE_MR)
        return lf_error_set(err, LF_EUSAGE,
                            "the study's MR damper must be model mr-bouc-wen, "
                            "not '%s'",
                            lf_device_model(mr));
    if (opt)
        base = *opt;
    else
        lf_building_default_options(&base);
    base.voltage = -1.0;
    if (!(st = calloc(1, sizeof *st)) || !(st->rows = calloc(11, sizeof *st->rows))) {
        free(st);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    if ((rc = run_case(s, g, one, 0, mfd, LF_CONTROL_NONE, &base, &st->uncontrolled, &st->nruns,
                       err)) != LF_OK)
        goto fail;
    for (i = 0; i < 9; i++) {
        lf_study_row *r = &st->rows[st->nrows];
        snprintf(r->layout, sizeof r->layout, "%s", cases[i].layout);
        snprintf(r->damper, sizeof r->damper, "mfd");
        r->control = cases[i].control;
        r->thesis[0] = cases[i].thesis[0];
        r->thesis[1] = cases[i].thesis[1];
        if ((rc = run_case(s, g, cases[i].storeys, 0, mfd, cases[i].control, &base, &r->res,
                           &st->nruns, err)) != LF_OK)
            goto fail;
        st->nrows++;
        reductions(r->res, st->uncontrolled, r->red_drift);
        if (cases[i].storeys[1] == 0) {
            /* one device at storey 1 is anchored to the ground either way */
            r->ground_red[0] = r->red_drift[0];
            r->ground_red[1] = r->red_drift[1];
        } else {
            if ((rc = run_case(s, g, cases[i].storeys, 1, mfd, cases[i].control, &base, &tmp,
                               &st->nruns, err)) != LF_OK)
                goto fail;
            reductions(tmp, st->uncontrolled, r->ground_red);
            lf_building_result_free(tmp);
            tmp = NULL;
        }
    }
    for (i = 0; i < 2; i++) {
        lf_study_row *r = &st->rows[st->nrows];
        snprintf(r->layout, sizeof r->layout, "1");
        snprintf(r->damper, sizeof r->damper, "mr");
        r->control = i ? LF_CONTROL_CLIPPED : LF_CONTROL_PASSIVE;
        r->thesis[0] = r->thesis[1] = NAN;
        r->ground_red[0] = r->ground_red[1] = NAN;
        if ((rc = run_case(s, g, one, 0, mr, r->control, &base, &r->res, &st->nruns, err)) != LF_OK)
            goto fail;
        st->nrows++;
        reductions(r->res, st->uncontrolled, r->red_drift);
    }
    for (i = 0; i < st->nrows; i++) {
        lf_study_row *r = &st->rows[i];
        size_t d;
        for (d = 0; d < r->res->nd; d++)
            if (r->res->peak_force[d] > r->peak_force)
                r->peak_force = r->res->peak_force[d];
        r->mean_voltage = r->res->nd ? r->res->mean_voltage[0] : 0.0;
    }
    /* MFD against MR at storey 1 (rows 0, 9: passive; 1, 10: clipped) */
    for (i = 0; i < 2; i++)
        st->mfd_vs_mr[i] = lf_building_reduction(st->rows[i].res->peak_drift[0],
                                                 st->rows[9 + i].res->peak_drift[0]);
    st->thesis_mfd_vs_mr[0] = NAN; /* "negligible": below 1 % */
    st->thesis_mfd_vs_mr[1] = 5.33;
    st->passive_vs_sliding =
        lf_building_reduction(st->rows[0].res->peak_drift[0], st->rows[2].res->peak_drift[0]);
    st->thesis_passive_vs_sliding = 13.65; /* the text; Table 11 prints -13.65 % */
    /* sensitivities */
    if (!(lit = mfd_with_sigma0(mfd, 5e10, err))) {
        rc = err ? err->status : LF_EINTERNAL;
        goto fail;
    }
    if ((rc = run_case(s, g, one, 0, lit, LF_CONTROL_PASSIVE, &base, &tmp, &st->nruns, err)) !=
        LF_OK)
        goto fail;
    reductions(tmp, st->uncontrolled, st->sigma0_literal);
    lf_building_result_free(tmp);
    tmp = NULL;
    for (i = 0; i < 2; i++) {
        lf_building_options o = base;
        o.lqr.drift_ref = i ? 0.001 : 0.005;
        if ((rc = run_case(s, g, one, 0, mfd, LF_CONTROL_CLIPPED, &o, &tmp, &st->nruns, err)) !=
            LF_OK)
            goto fail;
        reductions(tmp, st->uncontrolled, i ? st->q_hard : st->q_soft);
        lf_building_result_free(tmp);
        tmp = NULL;
    }
    /* the ideal LQR actuators: the three layouts, then one at storey 1 at
     * the rating (secant on log drift_ref against log peak force) */
    {
        static const size_t lay[3][3] = {{1, 0, 0}, {1, 2, 0}, {1, 3, 0}};
        double lq[2] = {0, 0}, lf[2] = {0, 0}, target = base.lqr.force_ref;
        size_t it;
        for (i = 0; i < 3; i++) {
            size_t d;
            if ((rc = run_case(s, g, lay[i], 0, mfd, LF_CONTROL_ACTIVE, &base, &tmp, &st->nruns,
                               err)) != LF_OK)
                goto fail;
            reductions(tmp, st->uncontrolled, st->active[i]);
            st->active_force[i] = 0;
            for (d = 0; d < tmp->nd; d++)
                st->active_force[i] = fmax(st->active_force[i], tmp->peak_force[d]);
            if (i == 0) {
                st->rated_drift_ref = base.lqr.drift_ref;
                st->rated_force = st->active_force[0];
                st->rated[0] = st->active[0][0];
                st->rated[1] = st->active[0][1];
            }
            lf_building_result_free(tmp);
            tmp = NULL;
        }
        /* the force falls about as drift_ref^-1.5: the first guess, then secant */
        lq[1] = log(base.lqr.drift_ref);
        lf[1] = log(st->active_force[0]);
        for (it = 0; it < 8 && fabs(st->rated_force / target - 1.0) > 0.005; it++) {
            lf_building_options o = base;
            double q = it == 0 ? lq[1] - (log(target) - lf[1]) / 1.5
                               : lq[1] + (log(target) - lf[1]) * (lq[1] - lq[0]) / (lf[1] - lf[0]);
            o.lqr.drift_ref = exp(q);
            if ((rc = run_case(s, g, one, 0, mfd, LF_CONTROL_ACTIVE, &o, &tmp, &st->nruns,
                               err)) != LF_OK)
                goto fail;
            lq[0] = lq[1], lf[0] = lf[1];
            lq[1] = q, lf[1] = log(tmp->peak_force[0]);
            st->rated_drift_ref = o.lqr.drift_ref;
            st->rated_force = tmp->peak_force[0];
            reductions(tmp, st->uncontrolled, st->rated);
            lf_building_result_free(tmp);
            tmp = NULL;
            if (!(lf[1] != lf[0]))
                break;
        }
    }
    /* the record scaled to the thesis's 5 mm largest floor displacement */
    {
        double top = 0;
        lf_ground gs = *g;
        lf_building_result *us = NULL;
        for (i = 0; i < s->n; i++)
            top = fmax(top, st->uncontrolled->peak_disp[i]);
        st->target_scale = top > 0 ? 0.005 / top : NAN;
        st->target[0] = st->target[1] = st->target_pga = NAN;
        if (top > 0 && (gs.a = malloc(g->n * sizeof *gs.a)) != NULL) {
            memcpy(gs.a, g->a, g->n * sizeof *gs.a);
            lf_ground_scale(&gs, st->target_scale);
            st->target_pga = gs.pga;
            if ((rc = run_case(s, &gs, one, 0, mfd, LF_CONTROL_NONE, &base, &us, &st->nruns,
                               err)) == LF_OK &&
                (rc = run_case(s, &gs, one, 0, mfd, LF_CONTROL_PASSIVE, &base, &tmp, &st->nruns,
                               err)) == LF_OK)
                reductions(tmp, us, st->target);
            lf_building_result_free(us);
            lf_building_result_free(tmp);
            tmp = NULL;
            free(gs.a);
            if (rc != LF_OK)
                goto fail;
        }
    }
    /* the damping: modal ratios, and the passive case with a tenth of C */
    {
        lf_modes *md = NULL;
        lf_structure *light = NULL;
        lf_building_result *lu = NULL;
        st->zeta[0] = st->zeta[1] = st->zeta[2] = NAN;
        st->light[0] = st->light[1] = st->light_unc_drift1 = NAN;
        double ck = 0, kk = 0, beta, worst = 0, top = 0;
        int prop;
        /* stiffness-proportional to the printed digits? C ≈ β K */
        for (i = 0; i < s->n * s->n; i++)
            ck += s->C[i] * s->K[i], kk += s->K[i] * s->K[i];
        beta = kk > 0 ? ck / kk : 0.0;
        for (i = 0; i < s->n * s->n; i++) {
            worst = fmax(worst, fabs(s->C[i] - beta * s->K[i]));
            top = fmax(top, fabs(s->C[i]));
        }
        prop = top > 0 && worst <= 1e-3 * top;
        st->beta = prop ? beta : NAN;
        if (lf_structure_modes(s, &md, err) == LF_OK)
            for (i = 0; i < 3; i++)
                st->zeta[i] = prop ? 0.5 * beta * md->omega[i] : md->zeta[i];
        if (md && (prop || md->classical) && (light = lf_structure_alloc(s->n, err)) != NULL) {
            memcpy(light->M, s->M, s->n * s->n * sizeof *s->M);
            memcpy(light->K, s->K, s->n * s->n * sizeof *s->K);
            for (i = 0; i < s->n * s->n; i++)
                light->C[i] = 0.1 * s->C[i];
            if ((rc = run_case(light, g, one, 0, mfd, LF_CONTROL_NONE, &base, &lu, &st->nruns,
                               err)) == LF_OK &&
                (rc = run_case(light, g, one, 0, mfd, LF_CONTROL_PASSIVE, &base, &tmp,
                               &st->nruns, err)) == LF_OK) {
                reductions(tmp, lu, st->light);
                st->light_unc_drift1 = lu->peak_drift[0];
            }
            lf_building_result_free(lu);
            lf_building_result_free(tmp);
            tmp = NULL;
        }
        lf_structure_free(light);
        lf_modes_free(md);
        if (rc != LF_OK)
            goto fail;
    }
    st->dt = st->rows[0].res->dt;
    st->control_dt = st->rows[1].res->control_dt; /* a clipped row's */
    st->drift_ref = base.lqr.drift_ref;
    st->force_ref = base.lqr.force_ref;
    for (i = 0; i < s->n; i++)
        st->k1 += s->K[i];
    st->seconds = lfb_now() - t0;
    lf_device_free(lit);
    *out = st;
    return LF_OK;
fail:
    lf_building_result_free(tmp);
    lf_device_free(lit);
    lf_study_free(st);
    return rc;
}
