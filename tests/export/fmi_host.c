/* The test suite's FMI 2.0 co-simulation host: loads an FMU exported by
 * `lugrefit export --format fmu` (unpacked into DIR), instantiates it,
 * sets it up and steps it over a shipped test with the input v held over
 * each communication step (v = stroke increment / step), and compares the
 * output F with `lugrefit replay` to 1e-9 of the peak.  Also: a rejected
 * step rolled back with fmi2GetFMUstate/fmi2SetFMUstate, parameters read
 * back, the calls refused out of order, and an fmuGUID other than the
 * modelDescription's refused with a logged message.
 * usage: fmi_host DIR MODEL_IDENTIFIER DATA.csv REPLAY.csv */
#include <dlfcn.h>
#include <stdarg.h>

#include "drvutil.h"
#include "lf_fmi2.h"

static char last_log[1024]; /* the last message logged, for the checks */

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status st, fmi2String cat,
                   fmi2String msg, ...)
{
    va_list ap;
    (void)env;
    va_start(ap, msg);
    vsnprintf(last_log, sizeof last_log, msg, ap);
    va_end(ap);
    fprintf(stderr, "fmu %s [%s, status %d]: %s\n", name, cat, (int)st, last_log);
}

#define LOAD(T, name)                                                                          \
    T name = (T)dlsym(lib, #name);                                                             \
    if (!name) {                                                                               \
        fprintf(stderr, "fmi_host: %s not exported by the FMU\n", #name);                      \
        return 2;                                                                              \
    }

typedef fmi2Component (*inst_t)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*setup_t)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                              fmi2Real);
typedef fmi2Status (*comp_t)(fmi2Component);
typedef void (*free_t)(fmi2Component);
typedef fmi2Status (*rw_t)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*set_t)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*step_t)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*gst_t)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*sst_t)(fmi2Component, fmi2FMUstate);
typedef const char *(*ver_t)(void);

static int check_guid(const char *dir, char *guid, size_t cap)
{
    char path[4200], buf[1 << 16], *g, *e;
    FILE *fp;
    size_t n;
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    if (!(fp = fopen(path, "r")))
        return -1;
    n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    if (!(g = strstr(buf, "guid=\"")) || !(e = strchr(g + 6, '"')) || (size_t)(e - g - 6) >= cap)
        return -1;
    memcpy(guid, g + 6, (size_t)(e - g - 6));
    guid[e - g - 6] = '\0';
    return 0;
}

int main(int argc, char **argv)
{
    char so[4200], uri[4300], guid[128];
    void *lib;
    drv_data d;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    fmi2ValueReference vr_v = 0, vr_F = 1, vr_s0 = 100, vr_x = 2;
    double *F, e, s0;
    size_t i, k_roll;
    int bad = 0;
    if (argc != 5) {
        fprintf(stderr, "usage: fmi_host DIR MODEL_IDENTIFIER DATA.csv REPLAY.csv\n");
        return 2;
    }
    if (drv_read(argv[3], argv[4], &d) != 0 || check_guid(argv[1], guid, sizeof guid) != 0) {
        fprintf(stderr, "fmi_host: cannot read the data or modelDescription.xml\n");
        return 2;
    }
    snprintf(so, sizeof so, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    if (!(lib = dlopen(so, RTLD_NOW | RTLD_LOCAL))) {
        fprintf(stderr, "fmi_host: %s\n", dlerror());
        return 2;
    }
    {
        LOAD(ver_t, fmi2GetVersion)
        LOAD(inst_t, fmi2Instantiate)
        LOAD(setup_t, fmi2SetupExperiment)
        LOAD(comp_t, fmi2EnterInitializationMode)
        LOAD(comp_t, fmi2ExitInitializationMode)
        LOAD(comp_t, fmi2Terminate)
        LOAD(free_t, fmi2FreeInstance)
        LOAD(rw_t, fmi2GetReal)
        LOAD(set_t, fmi2SetReal)
        LOAD(step_t, fmi2DoStep)
        LOAD(gst_t, fmi2GetFMUstate)
        LOAD(sst_t, fmi2SetFMUstate)
        LOAD(gst_t, fmi2FreeFMUstate)
        if (strcmp(fmi2GetVersion(), "2.0") != 0)
            bad |= 1;
        snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
        c = fmi2Instantiate("host", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2False);
        if (!c) {
            fprintf(stderr, "fmi_host: fmi2Instantiate failed\n");
            return 1;
        }
        if (fmi2Instantiate("me", fmi2ModelExchange, guid, uri, &cb, fmi2False, fmi2False))
            bad |= 2; /* model exchange is not offered */
        last_log[0] = '\0';
        if (fmi2Instantiate("wrong", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}",
                            uri, &cb, fmi2False, fmi2False) ||
            !strstr(last_log, "fmuGUID"))
            bad |= 128; /* another FMU's GUID is refused, with a logged reason */
        last_log[0] = '\0';
        if (fmi2Instantiate("noguid", fmi2CoSimulation, NULL, uri, &cb, fmi2False, fmi2False) ||
            !strstr(last_log, "fmuGUID"))
            bad |= 128;
        if (fmi2DoStep(c, 0.0, 0.005, fmi2True) == fmi2OK)
            bad |= 4; /* before initialization */
        if (fmi2SetupExperiment(c, fmi2False, 0.0, d.t[0], fmi2False, 0.0) != fmi2OK ||
            fmi2EnterInitializationMode(c) != fmi2OK || fmi2ExitInitializationMode(c) != fmi2OK)
            return 1;
        if (fmi2GetReal(c, &vr_s0, 1, &s0) != fmi2OK || !(s0 > 0.0))
            bad |= 8;
        if (fmi2SetReal(c, &vr_s0, 1, &s0) == fmi2OK)
            bad |= 16; /* parameters are fixed after initialization */
        F = (double *)malloc(d.n * sizeof(double));
        if (fmi2GetReal(c, &vr_F, 1, &F[0]) != fmi2OK)
            return 1;
        k_roll = d.n / 3;
        for (i = 1; i < d.n; i++) {
            double h = d.t[i] - d.t[i - 1], v = (d.x[i] - d.x[i - 1]) / h;
            if (i == k_roll) {
                /* an iterating master: try a step, reject it, roll back */
                fmi2FMUstate st = NULL;
                double wrong = v + 0.01;
                if (fmi2GetFMUstate(c, &st) != fmi2OK ||
                    fmi2SetReal(c, &vr_v, 1, &wrong) != fmi2OK ||
                    fmi2DoStep(c, d.t[i - 1], h, fmi2False) != fmi2OK ||
                    fmi2SetFMUstate(c, st) != fmi2OK || fmi2FreeFMUstate(c, &st) != fmi2OK)
                    bad |= 32;
            }
            if (fmi2SetReal(c, &vr_v, 1, &v) != fmi2OK ||
                fmi2DoStep(c, d.t[i - 1], h, fmi2True) != fmi2OK ||
                fmi2GetReal(c, &vr_F, 1, &F[i]) != fmi2OK) {
                fprintf(stderr, "fmi_host: step %zu failed\n", i);
                return 1;
            }
        }
        {
            double x;
            fmi2GetReal(c, &vr_x, 1, &x);
            if (fabs(x - d.x[d.n - 1]) > 1e-12)
                bad |= 64; /* the FMU's displacement is the integral of v */
        }
        fmi2Terminate(c);
        fmi2FreeInstance(c);
        e = drv_error(&d, F);
        printf("FMU %s through the FMI host: max |F - replay| / peak = %.3g over %zu steps%s\n",
               argv[2], e, d.n - 1, bad ? " (protocol checks FAILED)" : "");
        if (bad)
            fprintf(stderr, "fmi_host: protocol checks failed: mask %d\n", bad);
        dlclose(lib);
        free(F);
        drv_free(&d);
        return e <= 1e-9 && !bad ? 0 : 1;
    }
}
