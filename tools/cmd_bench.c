/* lugrefit bench — speed figures. */
#include <stdio.h>
#include <stdlib.h>

#include "common.h"
#include "lugrefit/bench.h"

static void help(void)
{
    printf("usage: lugrefit bench [--json] [--repeats N] [--samples N] [--sets N]\n"
           "                      [--program NAME]\n\n"
           "Measures the speed of the replay on a synthetic 12,000-sample history\n"
           "(the thesis-like stroke at 200 Hz, 13-kip parameters). Every figure is the\n"
           "median of repeated runs, so a busy machine moves it less than a mean.\n"
           "--program takes another stroke program of lugrefit synth (thesis, sine,\n"
           "chirp, steps, random): the smooth model costs more where its criterion\n"
           "sub-steps more intervals (see lugrefit replay --help).\n\n"
           "figures:\n"
           "  replay_ns_per_sample           one replay storing the model force\n"
           "  ssr_ns_per_sample              one sum of squared residuals (no storage)\n"
           "  batched_ns_per_sample_per_set  a batch of parameter sets (a grid scan),\n"
           "                                 wall time per sample per set, all threads\n"
           "  jacobian_ns_per_sample         force and its six parameter sensitivities\n"
           "  linear_*                       the same four with --between linear (the\n"
           "                                 figures above use the default, smooth)\n"
           "  fit_seconds                    lf_fit with no start file (grid + Ceres),\n"
           "                                 in-process; the whole-process figure comes\n"
           "                                 from tools/bench-fit-process.sh\n"
           "  threads                        OpenMP threads (set OMP_NUM_THREADS)\n\n"
           "--json prints {\"replay_ns_per_sample\":…, \"ssr_ns_per_sample\":…,\n"
           "\"batched_ns_per_sample_per_set\":…, \"threads\":…, …}.\n\n"
           "limits: --samples 10..1000000, --repeats 1..10001, --sets 1..4096, and about\n"
           "a minute of work in all (samples x repeats <= 1e9; exit 64 beyond).\n");
}

int cmd_bench(int argc, char **argv)
{
    lf_bench_options opt;
    lf_bench_result r;
    lf_error err = {0};
    int json = 0, i, rc;
    lf_bench_default_options(&opt);
    for (i = 1; i < argc; i++) {
        const char *v;
        int k;
        if (tool_is_help(argv[i])) {
            help();
            return 0;
        }
        if (tool_flag(argv, i, "--json")) {
            json = 1;
            continue;
        }
        if ((k = tool_flag_value(argc, argv, &i, "--program", &v)) != 0) {
            if (k < 0)
                return LF_EUSAGE;
            opt.program = v;
            continue;
        }
        {
            static const char *names[] = {"--repeats", "--samples", "--sets"};
            size_t *dest[] = {&opt.repeats, &opt.samples, &opt.sets};
            size_t f;
            for (f = 0; f < 3; f++)
                if ((k = tool_flag_value(argc, argv, &i, names[f], &v)) != 0)
                    break;
            if (f < 3) {
                char *end;
                long x;
                if (k < 0)
                    return LF_EUSAGE;
                x = strtol(v, &end, 10);
                if (*end || x < 1)
                    return tool_usage_error("bench", "%s '%s': expected a positive whole number",
                                            names[f], v);
                *dest[f] = (size_t)x;
                continue;
            }
        }
        return tool_usage_error("bench", "unknown option '%s'", argv[i]);
    }
    if ((rc = lf_bench_run(&opt, &r, &err)) != LF_OK)
        return tool_fail(&err);
    if (json) {
        printf("{\"replay_ns_per_sample\": %.4g, \"replay_ns_per_sample_iqr\": [%.4g, %.4g], "
               "\"ssr_ns_per_sample\": %.4g, \"jacobian_ns_per_sample\": %.4g, "
               "\"linear_replay_ns_per_sample\": %.4g, \"linear_ssr_ns_per_sample\": %.4g, "
               "\"linear_jacobian_ns_per_sample\": %.4g, "
               "\"batched_ns_per_sample_per_set\": %.4g, "
               "\"linear_batched_ns_per_sample_per_set\": %.4g, \"fit_seconds\": %.4g, "
               "\"threads\": %d, \"samples\": %zu, \"repeats\": %zu, \"sets\": %zu, "
               "\"program\": \"%s\"}\n",
               r.replay_ns_per_sample, r.replay_ns_per_sample_q1, r.replay_ns_per_sample_q3,
               r.ssr_ns_per_sample, r.jacobian_ns_per_sample, r.linear_replay_ns_per_sample,
               r.linear_ssr_ns_per_sample, r.linear_jacobian_ns_per_sample,
               r.batched_ns_per_sample_per_set, r.linear_batched_ns_per_sample_per_set,
               r.fit_seconds, r.threads, r.samples, r.repeats, r.sets,
               opt.program ? opt.program : "thesis");
    } else {
        printf("lugrefit bench: %zu-sample synthetic history (program %s), medians of %zu runs\n",
               r.samples, opt.program ? opt.program : "thesis", r.repeats);
        printf("                 --between smooth  --between linear\n");
        printf("  replay        %8.2f ns/sample  %8.2f ns/sample  (smooth quartiles %.2f .. "
               "%.2f)\n",
               r.replay_ns_per_sample, r.linear_replay_ns_per_sample, r.replay_ns_per_sample_q1,
               r.replay_ns_per_sample_q3);
        printf("  ssr           %8.2f ns/sample  %8.2f ns/sample\n", r.ssr_ns_per_sample,
               r.linear_ssr_ns_per_sample);
        printf("  jacobian      %8.2f ns/sample  %8.2f ns/sample  (force + 6 sensitivities)\n",
               r.jacobian_ns_per_sample, r.linear_jacobian_ns_per_sample);
        printf("  batched ssr   %8.2f ns/s/set   %8.2f ns/s/set   (per sample and set; %zu sets, %d "
               "threads)\n",
               r.batched_ns_per_sample_per_set, r.linear_batched_ns_per_sample_per_set, r.sets,
               r.threads);
        if (r.fit_repeats)
            printf("  fit           %8.4f s  (no start file, grid + ceres; median of %zu, "
                   "in-process)\n",
                   r.fit_seconds, r.fit_repeats);
        printf("  one replay of %zu samples: %.1f us\n", r.samples,
               r.replay_ns_per_sample * (double)r.samples * 1e-3);
    }
    return 0;
}
