/* lugrefit export — a parameter set for the simulators users already have
 * (flags and printing only; the writers are lf_export). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/export.h"

static void help(void)
{
    printf(
        "usage: lugrefit export P.json --format FORMAT [-o PATH]\n\n"
        "Writes the parameter set P.json (a fit: lugre or lugre+EFFECTS) in a form a\n"
        "simulator loads as it is. Every code export carries lugrefit's exact zero-order-\n"
        "hold step - the velocity of a step is the displacement increment over the step,\n"
        "the bristle state advances in closed form from the committed state - so each\n"
        "reproduces `lugrefit replay` on a sampled stroke to round-off (the test suite\n"
        "runs every one of them). SI units throughout.\n\n"
        "formats:\n"
        "  c         -o NAME.h: one self-contained C/C++ header (libm only). In one file\n"
        "            #define NAME_IMPLEMENTATION before including it; it provides\n"
        "            NAME_replay(t, x, n, F), NAME_init(&s, x0), NAME_step(&s, dx, h).\n"
        "  matlab    -o NAME.m: [F, z] = NAME(t, x) (column vectors; time [s], stroke [m]\n"
        "            -> force [N], bristle deflection [m]); p = NAME() gives the parameter\n"
        "            struct. Runs unchanged in MATLAB and GNU Octave.\n"
        "  fmu       -o NAME.fmu: an FMI 2.0 co-simulation FMU (Simulink, Modelica tools,\n"
        "            co-simulation masters): input v [m/s] (the relative velocity, held\n"
        "            over each communication step: a force element is driven by the\n"
        "            motion across it, and a held velocity is what makes the step exact),\n"
        "            output F [N], parameters with their SI units, effect states as\n"
        "            locals; binaries/linux64/NAME.so (needs only libc and libm) and\n"
        "            sources/ to rebuild it elsewhere.\n"
        "  opensees  -o DIR: DIR/LuGre.cpp (a uniaxialMaterial OpenSees loads at run time:\n"
        "            'uniaxialMaterial LuGre TAG sigma0 sigma1 sigma2 Fc Fs vs\n"
        "            [-velocity difference|rate] [-NAME VALUE ...]'), DIR/example.tcl (a\n"
        "            zeroLength element) and DIR/BUILD.txt (the compile line against an\n"
        "            OpenSees source tree, and what users must know).\n"
        "  ssv       -o NAME.ssv: SSP 1.0 System Structure Parameter Values (the names of\n"
        "            the FMU's parameters, units with their SI base-unit exponents).\n"
        "  json      -o P2.json: the parameter set (lugrefit-params/1).\n"
        "  csv       -o P.csv: name,value,unit.\n"
        "Without -o the output is named after P.json (P.h, P.m, P.fmu, P-opensees/, ...).\n"
        "The file names NAME (the C prefix, the MATLAB function, the FMU's model\n"
        "identifier) and must end in the format's .h, .m or .fmu; NAME must be a C\n"
        "identifier, and for matlab a MATLAB function name too (a letter first, at most\n"
        "63 characters, not a keyword). json, csv and ssv also take device files (mfd,\n"
        "mr-bouc-wen); the code exports take a fitted friction element.\n\n"
        "Refused, with the reason: sensor-delay (it shifts the whole force record in time:\n"
        "not a property of the device, and not computable inside one simulator step),\n"
        "inertia (its acceleration is a central difference that needs the next step), and\n"
        "effects from plugins (their code is not lugrefit's to export).\n\n"
        "Licence of the generated files: they are not covered by lugrefit's GPL; they are\n"
        "granted under the zero-clause BSD licence (0BSD), stated in each, so they can be\n"
        "compiled into OpenSees and into proprietary simulators.\n\n"
        "examples:\n"
        "  lugrefit export fits/friction-13kip.json --format fmu -o lugre13k.fmu\n"
        "  lugrefit export fits/friction-13kip.json --format opensees -o opensees-lugre\n"
        "  lugrefit export fits/friction-13kip.json --format matlab -o lugre13k.m\n\n"
        "exit codes: 0 ok, 64 usage (or a model the format cannot carry), 65 bad parameter\n"
        "file, 66 missing, 73 output cannot be created\n");
}

static const char *default_ext(lf_export_format f)
{
    switch (f) {
    case LF_EXPORT_JSON: return ".export.json";
    case LF_EXPORT_CSV: return ".csv";
    case LF_EXPORT_SSV: return ".ssv";
    case LF_EXPORT_MATLAB: return ".m";
    case LF_EXPORT_C: return ".h";
    case LF_EXPORT_FMU: return ".fmu";
    default: return "-opensees";
    }
}

int cmd_export(int argc, char **argv)
{
    const char *in = NULL, *fmt = NULL, *out = NULL, *v;
    char outbuf[4096];
    lf_export_format f;
    lf_error err = {0};
    lf_device *d;
    int i, r, rc;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (tool_is_help(a)) {
            help();
            return 0;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--format", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            fmt = v;
        } else if ((r = tool_flag_value(argc, argv, &i, "-o", &v)) != 0 ||
                   (r = tool_flag_value(argc, argv, &i, "--output", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            out = v;
        } else if (a[0] == '-' && a[1]) {
            return tool_usage_error("export", "unknown option '%s'", a);
        } else if (in) {
            return tool_usage_error("export", "one parameter file at a time");
        } else {
            in = a;
        }
    }
    if (!in)
        return tool_usage_error("export", "no parameter file given");
    if (!fmt)
        return tool_usage_error("export", "no --format (json csv ssv matlab c fmu opensees)");
    if (lf_export_format_parse(fmt, &f, &err) != LF_OK)
        return tool_usage_error("export", "%s", err.msg);
    if (!out) {
        const char *base = strrchr(in, '/'), *dot;
        size_t n;
        base = base ? base + 1 : in;
        dot = strrchr(base, '.');
        n = dot && dot != base ? (size_t)(dot - base) : strlen(base);
        snprintf(outbuf, sizeof outbuf, "%.*s%s", (int)n, base, default_ext(f));
        for (i = 0; outbuf[i] && outbuf[i] != '.' && f != LF_EXPORT_OPENSEES; i++)
            if (outbuf[i] == '-')
                outbuf[i] = '_';
        out = outbuf;
    }
    if (tool_same_file(in, out))
        return tool_usage_error("export", "the output %s is the input", out);
    if (f == LF_EXPORT_OPENSEES) {
        /* the folder's three files must not be the input either */
        static const char *const files[] = {"LuGre.cpp", "example.tcl", "BUILD.txt"};
        char path[4200];
        for (i = 0; i < 3; i++) {
            snprintf(path, sizeof path, "%s/%s", out, files[i]);
            if (tool_same_file(in, path))
                return tool_usage_error("export", "the output %s is the input", path);
        }
    }
    if (!(d = lf_device_read(in, tool_registry(), &err))) {
        /* a refused effect is a usage problem of this command, not bad data */
        return tool_fail(&err);
    }
    rc = lf_export(d, f, out, in, &err);
    if (rc != LF_OK)
        tool_fail(&err);
    else
        fprintf(stderr, "lugrefit: export: %s (%s) -> %s (%s)\n", in, lf_device_model(d), out,
                fmt);
    lf_device_free(d);
    return rc;
}
