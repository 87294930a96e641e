/* lugrefit — private: the device description shared by the files of lib/device. */
#ifndef LF_DEVICE_PRIV_H
#define LF_DEVICE_PRIV_H

#include <jansson.h>

#include "lugrefit/device.h"
#include "lugrefit/effect.h"

struct lf_device {
    lf_device_kind kind;
    char model[300];       /* model string as written in files */
    lf_paramset *friction; /* PASSIVE, MFD: the friction element (full voltage) */
    lf_mfd_params mfd;
    lf_mr_params mr;
    json_t *doc;           /* the document read (unknown keys), or NULL */
    json_t *notes;         /* {name: "from" text} */
    json_t *blocks;        /* {key: object} */
};

/* LF_OK when the model can be stepped inside one simulator step; otherwise
 * LF_EUSAGE naming the effect and why (sensor-delay, inertia, any effect
 * with a whole-record post hook).  Shared with the exports. */
int lf_device_check_causal(const lf_model *m, lf_error *err);

/* Checks the MR parameters (finite, signs, n >= 1, eta > 0, vmax > 0). */
int lf_mr_check(const lf_mr_params *mr, lf_error *err);

/* MR parameter i of mr (lf_mr_param_names order), as an lvalue pointer. */
double *lf_mr_slot(lf_mr_params *mr, size_t i);

/* The SI unit of MR parameter i, as written (n used for gamma and beta). */
const char *lf_mr_unit(size_t i, double n, char *buf, size_t cap);

#endif
