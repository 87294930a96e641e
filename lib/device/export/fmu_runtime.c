/* fmu_runtime.c — the binary of lugrefit's FMI 2.0 co-simulation FMUs.
 *
 * One FMU = this code (the same for every exported parameter set) + its
 * parameters, read at instantiation from resources/lugrefit-params.txt
 * (lines "NAME VALUE", "effects MASK" for the effects used, and "guid G":
 * fmi2Instantiate refuses an fmuGUID other than G, with a logged reason).
 *
 * Interface: input v [m/s], the relative velocity across the device, held
 * over each communication step (so the displacement increment of a step is
 * v*h, and the step is lugrefit's exact zero-order-hold update: the same as
 * `lugrefit replay` on the sampled stroke); output F [N], the device force at
 * the end of the step; locals x [m] (displacement, from x0), z [m] (bristle
 * deflection) and the effects' states.  Parameters are fixed (set them, if at
 * all, before fmi2ExitInitializationMode).  Value references: v 0, F 1, x 2,
 * z 3, Q 4, vl 5, backlash 6-8; parameters 100 + their index in lfx.h, x0 99.
 * The FMU state can be got, set and freed (rollback for iterating masters).
 *
 * Build (the toolkit builds it so; sources/ of the FMU hold these files):
 *   cc -std=c99 -O2 -shared -fPIC fmu_runtime.c -o MODEL.so -lm
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lf_fmi2.h"
#include "lfx.h"

/* glibc 2.29 gave exp, log and pow new symbol versions (the same functions
 * without the old error-handling wrapper).  Bound to those, the binary would
 * not load on an older glibc (RHEL 8 has 2.28); bound to the x86-64 base
 * versions it needs glibc 2.7 at most, and computes the same values. */
#if defined(__GLIBC__) && defined(__x86_64__)
__asm__(".symver exp,exp@GLIBC_2.2.5");
__asm__(".symver log,log@GLIBC_2.2.5");
__asm__(".symver pow,pow@GLIBC_2.2.5");
#endif

#if defined(__GNUC__)
#define LF_FMI_EXPORT __attribute__((visibility("default")))
#else
#define LF_FMI_EXPORT
#endif

#define VR_V 0u
#define VR_F 1u
#define VR_X 2u
#define VR_Z 3u
#define VR_Q 4u
#define VR_VL 5u
#define VR_BL_ON 6u
#define VR_BL_X 7u
#define VR_BL_DIR 8u
#define VR_BL_LOAD 9u
#define VR_X0 99u
#define VR_PARAM 100u

typedef enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED, ST_ERROR } phase;

typedef struct comp {
    fmi2CallbackFunctions cb;
    char name[128];
    int logging;
    phase ph;
    lfx_params p, p0; /* current, and as read (for fmi2Reset) */
    double x0;
    double v;         /* the input */
    double t;         /* current communication point */
    lfx_state s;
} comp;

static void logf_(comp *c, fmi2Status st, const char *cat, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    if (!c || !c->cb.logger || (!c->logging && st == fmi2OK))
        return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, st, cat, "%s", msg);
}

/* "file:///a/b", "file:/a/b", "file://localhost/a/b" -> "/a/b" (%xx decoded) */
static int uri_to_path(const char *uri, char *out, size_t cap)
{
    const char *p = uri;
    size_t j = 0;
    if (strncmp(p, "file://localhost/", 17) == 0)
        p += 16;
    else if (strncmp(p, "file:///", 8) == 0)
        p += 7;
    else if (strncmp(p, "file:/", 6) == 0)
        p += 5;
    else
        return -1;
    for (; *p && j + 1 < cap; p++) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hx[3] = {p[1], p[2], 0};
            out[j++] = (char)strtol(hx, NULL, 16);
            p += 2;
        } else {
            out[j++] = *p;
        }
    }
    out[j] = '\0';
    return 0;
}

/* reads the parameters; the file's guid (if any) must be the host's */
static int read_params(comp *c, const char *dir, const char *guid)
{
    char path[4200], line[256];
    FILE *fp;
    size_t n = strlen(dir);
    snprintf(path, sizeof path, "%s%slugrefit-params.txt", dir,
             n && dir[n - 1] == '/' ? "" : "/");
    if (!(fp = fopen(path, "r"))) {
        logf_(c, fmi2Error, "logStatusError", "cannot read %s", path);
        return -1;
    }
    memset(&c->p, 0, sizeof c->p);
    c->p.delta = 2.0;
    c->p.alpha = 1.0;
    c->p.tau = 60.0;
    while (fgets(line, sizeof line, fp)) {
        char key[64];
        double val;
        int i;
        char word[128];
        if (line[0] == '#' || sscanf(line, "%63s %127s", key, word) != 2)
            continue;
        if (strcmp(key, "guid") == 0) {
            if (!guid || strcmp(guid, word) != 0) {
                logf_(c, fmi2Error, "logStatusError",
                      "fmuGUID %s is not this FMU's %s: the modelDescription.xml the host "
                      "read belongs to another FMU (or another version of this one)",
                      guid ? guid : "NULL", word);
                fclose(fp);
                return -1;
            }
            continue;
        }
        if (sscanf(line, "%63s %lf", key, &val) != 2)
            continue;
        if (strcmp(key, "effects") == 0) {
            c->p.effects = (unsigned)val;
            continue;
        }
        if (strcmp(key, "x0") == 0) {
            c->x0 = val;
            continue;
        }
        for (i = 0; i < LFX_NPARAMS; i++)
            if (strcmp(key, lfx_param_name(i)) == 0)
                *lfx_param_slot(&c->p, i) = val;
    }
    fclose(fp);
    c->p0 = c->p;
    return 0;
}

LF_FMI_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
LF_FMI_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

LF_FMI_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                             size_t nCategories, const fmi2String categories[])
{
    (void)nCategories;
    (void)categories;
    if (!c)
        return fmi2Error;
    ((comp *)c)->logging = loggingOn != 0;
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                            fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                            const fmi2CallbackFunctions *functions,
                                            fmi2Boolean visible, fmi2Boolean loggingOn)
{
    comp *c;
    char dir[4096];
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory)
        return NULL;
    c = (comp *)functions->allocateMemory(1, sizeof *c);
    if (!c)
        return NULL;
    memset(c, 0, sizeof *c);
    c->cb = *functions;
    snprintf(c->name, sizeof c->name, "%s", instanceName ? instanceName : "lugrefit");
    c->logging = loggingOn != 0;
    if (fmuType != fmi2CoSimulation) {
        logf_(c, fmi2Error, "logStatusError",
              "this FMU is for co-simulation only (model exchange is not provided)");
        functions->freeMemory(c);
        return NULL;
    }
    if (!fmuResourceLocation || uri_to_path(fmuResourceLocation, dir, sizeof dir) != 0) {
        logf_(c, fmi2Error, "logStatusError",
              "fmuResourceLocation must be a file: URI of the FMU's resources folder (got %s)",
              fmuResourceLocation ? fmuResourceLocation : "NULL");
        functions->freeMemory(c);
        return NULL;
    }
    if (read_params(c, dir, fmuGUID) != 0) {
        functions->freeMemory(c);
        return NULL;
    }
    c->ph = ST_INSTANTIATED;
    lfx_init(&c->p, &c->s, c->x0);
    return c;
}

LF_FMI_EXPORT void fmi2FreeInstance(fmi2Component c)
{
    comp *k = (comp *)c;
    if (k)
        k->cb.freeMemory(k);
}

LF_FMI_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                             fmi2Real tolerance, fmi2Real startTime,
                                             fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    comp *k = (comp *)c;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!k || k->ph != ST_INSTANTIATED)
        return fmi2Error;
    k->t = startTime;
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    comp *k = (comp *)c;
    if (!k || k->ph != ST_INSTANTIATED)
        return fmi2Error;
    k->ph = ST_INIT;
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    comp *k = (comp *)c;
    if (!k || k->ph != ST_INIT)
        return fmi2Error;
    if (!(k->p.sigma0 > 0.0) || !(k->p.vs > 0.0) || !(k->p.Fc > 0.0) || k->p.Fs < k->p.Fc ||
        ((k->p.effects & LFX_THERMAL) && !(k->p.tau > 0.0))) {
        logf_(k, fmi2Error, "logStatusError",
              "parameters out of range: sigma0, vs, Fc must be > 0, Fs >= Fc, tau > 0");
        k->ph = ST_ERROR;
        return fmi2Error;
    }
    lfx_init(&k->p, &k->s, k->x0);
    k->ph = ST_STEP;
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Status fmi2Terminate(fmi2Component c)
{
    comp *k = (comp *)c;
    if (!k)
        return fmi2Error;
    k->ph = ST_TERMINATED;
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    comp *k = (comp *)c;
    if (!k)
        return fmi2Error;
    k->p = k->p0;
    k->v = 0.0;
    k->t = 0.0;
    lfx_init(&k->p, &k->s, k->x0);
    k->ph = ST_INSTANTIATED;
    return fmi2OK;
}

static int get_one(comp *k, fmi2ValueReference r, double *out)
{
    switch (r) {
    case VR_V: *out = k->v; return 0;
    case VR_F: *out = k->s.F; return 0;
    case VR_X: *out = k->s.x; return 0;
    case VR_Z: *out = k->s.z; return 0;
    case VR_Q: *out = k->s.Q; return 0;
    case VR_VL: *out = k->s.vl; return 0;
    case VR_BL_ON: *out = k->s.bl_on; return 0;
    case VR_BL_X: *out = k->s.bl_x; return 0;
    case VR_BL_DIR: *out = k->s.bl_dir; return 0;
    case VR_BL_LOAD: *out = k->s.bl_load; return 0;
    case VR_X0: *out = k->x0; return 0;
    default:
        if (r >= VR_PARAM && r < VR_PARAM + LFX_NPARAMS) {
            *out = *lfx_param_slot(&k->p, (int)(r - VR_PARAM));
            return 0;
        }
        return -1;
    }
}

LF_FMI_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     fmi2Real value[])
{
    comp *k = (comp *)c;
    size_t i;
    if (!k || (nvr && (!vr || !value)))
        return fmi2Error;
    for (i = 0; i < nvr; i++)
        if (get_one(k, vr[i], &value[i]) != 0) {
            logf_(k, fmi2Error, "logStatusError", "no Real variable with value reference %u",
                  vr[i]);
            return fmi2Error;
        }
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2Real value[])
{
    comp *k = (comp *)c;
    size_t i;
    if (!k || (nvr && (!vr || !value)))
        return fmi2Error;
    for (i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r == VR_V) {
            k->v = value[i];
        } else if ((r == VR_X0 || (r >= VR_PARAM && r < VR_PARAM + LFX_NPARAMS)) &&
                   (k->ph == ST_INSTANTIATED || k->ph == ST_INIT)) {
            if (r == VR_X0)
                k->x0 = value[i];
            else
                *lfx_param_slot(&k->p, (int)(r - VR_PARAM)) = value[i];
        } else {
            logf_(k, fmi2Error, "logStatusError",
                  "value reference %u cannot be set now (parameters are fixed after "
                  "initialization; only the input v can be set)",
                  r);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                    fmi2Real communicationStepSize,
                                    fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    comp *k = (comp *)c;
    double h = communicationStepSize;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!k || k->ph != ST_STEP)
        return fmi2Error;
    if (!(h > 0.0) || !isfinite(h) || !isfinite(k->v)) {
        logf_(k, fmi2Error, "logStatusError", "doStep needs a step > 0 and a finite input v");
        return fmi2Error;
    }
    lfx_step(&k->p, &k->s, k->v * h, h);
    k->t = currentCommunicationPoint + h;
    if (!isfinite(k->s.F)) {
        k->ph = ST_ERROR;
        return fmi2Error;
    }
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    comp *k = (comp *)c, *copy;
    if (!k || !FMUstate)
        return fmi2Error;
    copy = (comp *)(*FMUstate ? *FMUstate : k->cb.allocateMemory(1, sizeof *k));
    if (!copy)
        return fmi2Error;
    *copy = *k;
    *FMUstate = copy;
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    comp *k = (comp *)c;
    if (!k || !FMUstate)
        return fmi2Error;
    *k = *(comp *)FMUstate;
    return fmi2OK;
}

LF_FMI_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    comp *k = (comp *)c;
    if (!k || !FMUstate)
        return fmi2Error;
    if (*FMUstate)
        k->cb.freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

/* ---- what this FMU does not provide (modelDescription.xml says so) ---- */

#define LF_UNSUPPORTED(what)                                                                   \
    do {                                                                                       \
        logf_((comp *)c, fmi2Error, "logStatusError", "%s is not provided by this FMU", what); \
        return fmi2Error;                                                                      \
    } while (0)

LF_FMI_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, fmi2Integer value[])
{
    (void)vr;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    LF_UNSUPPORTED("an Integer variable");
}
LF_FMI_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, fmi2Boolean value[])
{
    (void)vr;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    LF_UNSUPPORTED("a Boolean variable");
}
LF_FMI_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, fmi2String value[])
{
    (void)vr;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    LF_UNSUPPORTED("a String variable");
}
LF_FMI_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer value[])
{
    (void)vr;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    LF_UNSUPPORTED("an Integer variable");
}
LF_FMI_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Boolean value[])
{
    (void)vr;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    LF_UNSUPPORTED("a Boolean variable");
}
LF_FMI_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2String value[])
{
    (void)vr;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    LF_UNSUPPORTED("a String variable");
}
LF_FMI_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate,
                                                    size_t *size)
{
    (void)FMUstate;
    (void)size;
    LF_UNSUPPORTED("serializing the FMU state");
}
LF_FMI_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                               fmi2Byte serializedState[], size_t size)
{
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    LF_UNSUPPORTED("serializing the FMU state");
}
LF_FMI_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                                 size_t size, fmi2FMUstate *FMUstate)
{
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    LF_UNSUPPORTED("serializing the FMU state");
}
LF_FMI_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                      const fmi2ValueReference vUnknown_ref[],
                                                      size_t nUnknown,
                                                      const fmi2ValueReference vKnown_ref[],
                                                      size_t nKnown, const fmi2Real dvKnown[],
                                                      fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    LF_UNSUPPORTED("fmi2GetDirectionalDerivative");
}
LF_FMI_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                     size_t nvr, const fmi2Integer order[],
                                                     const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    LF_UNSUPPORTED("input derivatives (the input v is held over each step)");
}
LF_FMI_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c,
                                                      const fmi2ValueReference vr[], size_t nvr,
                                                      const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    LF_UNSUPPORTED("output derivatives");
}
LF_FMI_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { LF_UNSUPPORTED("fmi2CancelStep"); }
LF_FMI_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    if (!c || !value)
        return fmi2Error;
    if (s == fmi2DoStepStatus) {
        *value = fmi2OK;
        return fmi2OK;
    }
    return fmi2Discard;
}
LF_FMI_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    if (!c || !value)
        return fmi2Error;
    if (s == fmi2LastSuccessfulTime) {
        *value = ((comp *)c)->t;
        return fmi2OK;
    }
    return fmi2Discard;
}
LF_FMI_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                              fmi2Integer *value)
{
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}
LF_FMI_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                              fmi2Boolean *value)
{
    if (!c || !value)
        return fmi2Error;
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}
LF_FMI_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                             fmi2String *value)
{
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}
