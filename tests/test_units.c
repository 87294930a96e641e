/* Tests of lugrefit/units.h: every unit of every dimension, the matching
 * rules, quantity parsing and the unit lists used in messages. */
#include "testutil.h"

#include <math.h>
#include <string.h>

#include "lugrefit/units.h"

typedef struct {
    const char *name;
    lf_dimension dim;
    double factor;
} unit_case;

/* Certified factors (exact definitions: 1 in = 0.0254 m, 1 lbf =
 * 4.4482216152605 N, g = 9.80665 m/s²). */
static const unit_case cases[] = {
    {"s", LF_DIM_TIME, 1.0},
    {"ms", LF_DIM_TIME, 1e-3},
    {"sec", LF_DIM_TIME, 1.0},
    {"m", LF_DIM_LENGTH, 1.0},
    {"mm", LF_DIM_LENGTH, 1e-3},
    {"cm", LF_DIM_LENGTH, 1e-2},
    {"in", LF_DIM_LENGTH, 0.0254},
    {"inch", LF_DIM_LENGTH, 0.0254},
    {"um", LF_DIM_LENGTH, 1e-6},
    {"\xc2\xb5m", LF_DIM_LENGTH, 1e-6},
    {"N", LF_DIM_FORCE, 1.0},
    {"kN", LF_DIM_FORCE, 1000.0},
    {"lbf", LF_DIM_FORCE, 4.4482216152605},
    {"lb", LF_DIM_FORCE, 4.4482216152605},
    {"kip", LF_DIM_FORCE, 4448.2216152605},
    {"kips", LF_DIM_FORCE, 4448.2216152605},
    {"V", LF_DIM_VOLTAGE, 1.0},
    {"mV", LF_DIM_VOLTAGE, 1e-3},
    {"m/s", LF_DIM_VELOCITY, 1.0},
    {"mm/s", LF_DIM_VELOCITY, 1e-3},
    {"cm/s", LF_DIM_VELOCITY, 1e-2},
    {"in/s", LF_DIM_VELOCITY, 0.0254},
    {"g", LF_DIM_ACCEL, 9.80665},
    {"m/s2", LF_DIM_ACCEL, 1.0},
    {"m/s^2", LF_DIM_ACCEL, 1.0},
    {"cm/s2", LF_DIM_ACCEL, 1e-2},
    {"gal", LF_DIM_ACCEL, 1e-2},
};

static void test_every_unit(void **state)
{
    size_t i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        lf_dimension dim = LF_DIM_NONE;
        double f = 0.0;
        if (lf_unit_lookup(cases[i].name, &dim, &f) != 0)
            fail_msg("unit '%s' not known", cases[i].name);
        assert_int_equal(dim, cases[i].dim);
        if (!tu_close_rel(f, cases[i].factor, 1e-15))
            fail_msg("unit '%s': factor %.17g, expected %.17g", cases[i].name, f,
                     cases[i].factor);
    }
}

static void test_exact_constants(void **state)
{
    double f;
    (void)state;
    assert_int_equal(lf_unit_lookup("kip", NULL, &f), 0);
    assert_true(f == 4448.2216152605); /* the closest double, not a product */
    assert_int_equal(lf_unit_lookup("in", NULL, &f), 0);
    assert_true(f == 0.0254);
    assert_true(f == LF_INCH_M);
    assert_int_equal(lf_unit_lookup("lbf", NULL, &f), 0);
    assert_true(f == LF_LBF_N);
    assert_int_equal(lf_unit_lookup("g", NULL, &f), 0);
    assert_true(f == LF_G_MS2);
    /* 1 kip = 4448.2216152605 N, 1 in/s = 0.0254 m/s, 250 ms = 0.25 s */
    assert_true(tu_close_rel(1000.0 * LF_LBF_N, 4448.2216152605, 1e-15));
}

static void test_case_rules(void **state)
{
    lf_dimension dim;
    double f;
    (void)state;
    /* SI prefixes are case-sensitive: Mm is not mm, MS not ms */
    assert_int_equal(lf_unit_lookup("Mm", NULL, NULL), -1);
    assert_int_equal(lf_unit_lookup("MS", NULL, NULL), -1);
    assert_int_equal(lf_unit_lookup("M", NULL, NULL), -1);
    /* accepted spreadsheet spellings */
    assert_int_equal(lf_unit_lookup("n", &dim, &f), 0);
    assert_int_equal(dim, LF_DIM_FORCE);
    assert_true(f == 1.0);
    assert_int_equal(lf_unit_lookup("kn", &dim, &f), 0);
    assert_true(f == 1000.0);
    assert_int_equal(lf_unit_lookup("KN", &dim, &f), 0);
    assert_true(f == 1000.0);
    assert_int_equal(lf_unit_lookup("v", &dim, &f), 0);
    assert_int_equal(dim, LF_DIM_VOLTAGE);
    /* imperial names ignore case */
    assert_int_equal(lf_unit_lookup("KIPS", &dim, &f), 0);
    assert_true(f == 4448.2216152605);
    assert_int_equal(lf_unit_lookup("Kip", NULL, NULL), 0);
    assert_int_equal(lf_unit_lookup("LBF", NULL, NULL), 0);
    assert_int_equal(lf_unit_lookup("IN", &dim, NULL), 0);
    assert_int_equal(dim, LF_DIM_LENGTH);
    assert_int_equal(lf_unit_lookup("Inch", NULL, NULL), 0);
    assert_int_equal(lf_unit_lookup("IN/S", &dim, NULL), 0);
    assert_int_equal(dim, LF_DIM_VELOCITY);
    /* unknown */
    assert_int_equal(lf_unit_lookup("furlong", NULL, NULL), -1);
    assert_int_equal(lf_unit_lookup("", NULL, NULL), -1);
    assert_int_equal(lf_unit_lookup(" in", NULL, NULL), -1);
    assert_int_equal(lf_unit_lookup(NULL, NULL, NULL), -1);
}

static void test_quantity_parse(void **state)
{
    double si = 0.0;
    int has = -1;
    (void)state;
    assert_int_equal(lf_quantity_parse("0.2in", LF_DIM_LENGTH, &si, &has), 0);
    assert_true(tu_close_rel(si, 0.2 * 0.0254, 1e-15));
    assert_int_equal(has, 1);
    assert_int_equal(lf_quantity_parse("5 mm", LF_DIM_LENGTH, &si, &has), 0);
    assert_true(tu_close_rel(si, 5e-3, 1e-15));
    assert_int_equal(lf_quantity_parse("  0.01  ", LF_DIM_LENGTH, &si, &has), 0);
    assert_true(si == 0.01);
    assert_int_equal(has, 0);
    assert_int_equal(lf_quantity_parse("250ms", LF_DIM_TIME, &si, &has), 0);
    assert_true(tu_close_rel(si, 0.25, 1e-15));
    assert_int_equal(lf_quantity_parse("200kN", LF_DIM_FORCE, &si, NULL), 0);
    assert_true(si == 2e5);
    assert_int_equal(lf_quantity_parse("1 kip", LF_DIM_FORCE, &si, NULL), 0);
    assert_true(tu_close_rel(si, 4448.2216152605, 1e-15));
    assert_int_equal(lf_quantity_parse("-3e-2 m", LF_DIM_LENGTH, &si, NULL), 0);
    assert_true(tu_close_rel(si, -0.03, 1e-15));
    assert_int_equal(lf_quantity_parse("0.3g", LF_DIM_ACCEL, &si, NULL), 0);
    assert_true(tu_close_rel(si, 0.3 * 9.80665, 1e-15));
    assert_int_equal(lf_quantity_parse("2 in/s", LF_DIM_VELOCITY, &si, NULL), 0);
    assert_true(tu_close_rel(si, 0.0508, 1e-15));
    /* finite as written, infinite in SI (fuzz_model, issue 13): refused */
    assert_int_equal(lf_quantity_parse("1e308kip", LF_DIM_FORCE, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("1.7e308 lbf", LF_DIM_NONE, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("1e308 in", LF_DIM_LENGTH, &si, NULL), 0);
    /* any dimension when LF_DIM_NONE */
    assert_int_equal(lf_quantity_parse("3 mm", LF_DIM_NONE, &si, &has), 0);
    assert_true(tu_close_rel(si, 3e-3, 1e-15));
    /* errors */
    assert_int_equal(lf_quantity_parse("0.2kip", LF_DIM_LENGTH, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("0.2 furlong", LF_DIM_LENGTH, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("in", LF_DIM_LENGTH, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("", LF_DIM_LENGTH, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("   ", LF_DIM_LENGTH, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("nan", LF_DIM_LENGTH, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("inf mm", LF_DIM_LENGTH, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("1e999", LF_DIM_LENGTH, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse("1.2.3mm", LF_DIM_LENGTH, &si, NULL), -1);
    assert_int_equal(lf_quantity_parse(NULL, LF_DIM_LENGTH, &si, NULL), -1);
}

static void test_names(void **state)
{
    char buf[128];
    size_t need;
    (void)state;
    assert_string_equal(lf_dimension_name(LF_DIM_TIME), "time");
    assert_string_equal(lf_dimension_name(LF_DIM_LENGTH), "length");
    assert_string_equal(lf_dimension_name(LF_DIM_FORCE), "force");
    assert_string_equal(lf_dimension_name(LF_DIM_VOLTAGE), "voltage");
    assert_string_equal(lf_dimension_name(LF_DIM_VELOCITY), "velocity");
    assert_string_equal(lf_dimension_name(LF_DIM_ACCEL), "acceleration");
    assert_non_null(lf_dimension_name((lf_dimension)99));

    need = lf_unit_names(LF_DIM_LENGTH, buf, sizeof buf);
    assert_string_equal(buf, "m, mm, cm, in");
    assert_int_equal(need, strlen("m, mm, cm, in"));
    lf_unit_names(LF_DIM_FORCE, buf, sizeof buf);
    assert_string_equal(buf, "N, kN, lbf, kip");
    lf_unit_names(LF_DIM_TIME, buf, sizeof buf);
    assert_string_equal(buf, "s, ms");
    /* cut after a whole name; size reported like snprintf */
    need = lf_unit_names(LF_DIM_LENGTH, buf, 8);
    assert_string_equal(buf, "m, mm");
    assert_int_equal(need, strlen("m, mm, cm, in"));
    assert_int_equal(lf_unit_names(LF_DIM_LENGTH, NULL, 0), strlen("m, mm, cm, in"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_unit),   cmocka_unit_test(test_exact_constants),
        cmocka_unit_test(test_case_rules),   cmocka_unit_test(test_quantity_parse),
        cmocka_unit_test(test_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
