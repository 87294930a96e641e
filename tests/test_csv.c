/* Tests of lugrefit/csv.h (the CSV reader) and the private SHA-256.
 *
 * Good files: every separator, quoting, CRLF, CR, BOM, comments, irregular
 * sampling, extra columns, unit spellings, the --units flag.  Bad files:
 * one test per failure of csv.h, each checking the status and that the
 * message starts with "PATH:LINE:COL: " (or "PATH:LINE: " / "PATH: ") and
 * says what is wrong.  Real exports from ../shared when present. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "io/sha256.h"
#include "lugrefit/csv.h"

#define KIP 4448.2216152605
#define INCH 0.0254

/* ---- helpers ----------------------------------------------------------- */

static lf_history *read_text(const char *name, const char *text, size_t len,
                             const lf_csv_options *opt, char **path_out)
{
    lf_error err;
    char *path = tu_write_file(tu_tmpdir(), name, text, len);
    lf_history *h;
    lf_error_clear(&err);
    h = lf_csv_read(path, opt, &err);
    if (!h)
        fail_msg("reading %s failed: %s", name, err.msg);
    assert_int_equal(err.status, LF_OK);
    if (path_out)
        *path_out = path;
    else
        free(path);
    return h;
}

/* Reads a file that must fail: status, and the message must start with
 * "PATH:LINE:COL: " (line/col 0 = not expected) and contain each needle. */
static void expect_error_at(const char *path, const lf_csv_options *opt, int status,
                            long line, long col, const char *needle1, const char *needle2)
{
    lf_error err;
    lf_history *h;
    char prefix[4200];
    lf_error_clear(&err);
    h = lf_csv_read(path, opt, &err);
    if (h) {
        lf_history_free(h);
        fail_msg("%s: read succeeded, expected status %d", path, status);
    }
    if (err.status != status)
        fail_msg("status %d, expected %d; message: %s", err.status, status, err.msg);
    if (line > 0 && col > 0)
        snprintf(prefix, sizeof prefix, "%s:%ld:%ld: ", path, line, col);
    else if (line > 0)
        snprintf(prefix, sizeof prefix, "%s:%ld: ", path, line);
    else
        snprintf(prefix, sizeof prefix, "%s: ", path);
    if (strncmp(err.msg, prefix, strlen(prefix)) != 0)
        fail_msg("message\n  %s\ndoes not start with\n  %s", err.msg, prefix);
    if (needle1 && !strstr(err.msg, needle1))
        fail_msg("message\n  %s\ndoes not contain '%s'", err.msg, needle1);
    if (needle2 && !strstr(err.msg, needle2))
        fail_msg("message\n  %s\ndoes not contain '%s'", err.msg, needle2);
    assert_null(strchr(err.msg, '\n'));
    if (getenv("LF_TEST_VERBOSE"))
        print_message("%s\n", err.msg);
}

static void expect_error(const char *name, const char *text, size_t len,
                         const lf_csv_options *opt, int status, long line, long col,
                         const char *needle1, const char *needle2)
{
    char *path = tu_write_file(tu_tmpdir(), name, text, len);
    expect_error_at(path, opt, status, line, col, needle1, needle2);
    free(path);
}

static const char *HDR = "time [s],stroke [in],force [kip]\n";

static char *with_header(const char *rows)
{
    size_t n = strlen(HDR) + strlen(rows) + 1;
    char *s = malloc(n);
    assert_non_null(s);
    snprintf(s, n, "%s%s", HDR, rows);
    return s;
}

/* ---- SHA-256 ----------------------------------------------------------- */

static void test_sha256_vectors(void **state)
{
    static const char *m448 = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    char hex[65], block[1000];
    lf_sha256_ctx c;
    size_t left;
    (void)state;
    lf_sha256_hex("abc", 3, hex);
    assert_string_equal(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    lf_sha256_hex(m448, strlen(m448), hex);
    assert_string_equal(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    lf_sha256_hex("", 0, hex);
    assert_string_equal(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    /* one million 'a', fed in odd pieces to exercise the partial blocks */
    memset(block, 'a', sizeof block);
    lf_sha256_init(&c);
    for (left = 1000000; left > 0;) {
        size_t take = left < 997 ? left : 997;
        lf_sha256_update(&c, block, take);
        left -= take;
    }
    lf_sha256_final_hex(&c, hex);
    assert_string_equal(hex, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
    /* a byte at a time across the 56-byte padding boundary */
    lf_sha256_init(&c);
    for (left = 0; left < strlen(m448); left++)
        lf_sha256_update(&c, m448 + left, 1);
    lf_sha256_final_hex(&c, hex);
    assert_string_equal(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

static void test_sha256_file(void **state)
{
    char hex[65];
    char *path = tu_write_file(tu_tmpdir(), "abc.txt", "abc", 3);
    (void)state;
    assert_int_equal(lf_sha256_file(path, hex), 0);
    assert_string_equal(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    assert_int_equal(lf_sha256_file("/nonexistent/lugrefit/file", hex), -1);
    assert_string_equal(hex, "");
    free(path);
}

/* ---- good files -------------------------------------------------------- */

static void test_options_default(void **state)
{
    lf_csv_options o;
    (void)state;
    memset(&o, 0x55, sizeof o);
    lf_csv_default_options(&o);
    assert_null(o.time_unit);
    assert_null(o.stroke_unit);
    assert_null(o.force_unit);
    assert_null(o.voltage_unit);
    assert_null(o.velocity_unit);
    assert_int_equal(o.require_force, 1);
    assert_int_equal(o.max_line, 1u << 20);
    lf_csv_default_options(NULL); /* no-op */
}

static void test_basic_comma(void **state)
{
    static const char *text =
        "time [s],stroke [in],force [kip]\n0,0,0\n0.005,0.001,0.5\n0.01,0.002,1\n";
    char *path;
    char hex[65];
    lf_history *h = read_text("basic.csv", text, 0, NULL, &path);
    (void)state;
    assert_int_equal(h->n, 3);
    assert_true(h->t[1] == 0.005);
    assert_true(tu_close_rel(h->x[1], 0.001 * INCH, 1e-15));
    assert_true(tu_close_rel(h->x_raw[2], 0.002 * INCH, 1e-15));
    assert_true(h->x[2] == h->x_raw[2]);
    assert_non_null(h->f);
    assert_true(tu_close_rel(h->f[2], KIP, 1e-15));
    assert_true(tu_close_rel(h->f[1], 0.5 * KIP, 1e-15));
    assert_true(h->v[0] == 0.0);
    assert_true(tu_close_rel(h->v[1], 0.001 * INCH / 0.005, 1e-12));
    assert_null(h->volt);
    assert_null(h->v_meas);
    assert_null(h->mask);
    assert_non_null(h->source);
    assert_string_equal(h->source, path);
    assert_string_equal(h->sha256, "2a1d57b83ec16476f48a17191d912e03c8db22d830695e4a6afc1121f5874de4");
    assert_int_equal(lf_sha256_file(path, hex), 0);
    assert_string_equal(h->sha256, hex);
    assert_string_equal(h->columns, "time [s] <- col 1 'time [s]', stroke [m] <- col 2 "
                                    "'stroke [in]', force [N] <- col 3 'force [kip]'");
    lf_history_free(h);
    free(path);
}

static void test_semicolon_decimal_comma(void **state)
{
    lf_history *h = read_text("semi.csv", "time [s];stroke [mm];force [N]\n0;0,5;1\n0,01;0.6;-2,25\n",
                              0, NULL, NULL);
    (void)state;
    assert_int_equal(h->n, 2);
    assert_true(h->t[1] == 0.01);
    assert_true(tu_close_rel(h->x[0], 0.5e-3, 1e-15));
    assert_true(tu_close_rel(h->x[1], 0.6e-3, 1e-15));
    assert_true(h->f[1] == -2.25);
    lf_history_free(h);
}

static void test_tab_parentheses_aliases(void **state)
{
    lf_history *h = read_text("tab.tsv", "t (ms)\tdisp (cm)\tload (kN)\n0\t1\t2\n10\t2\t3\n20\t4\t5\n",
                              0, NULL, NULL);
    (void)state;
    assert_int_equal(h->n, 3);
    assert_true(tu_close_rel(h->t[2], 0.02, 1e-15));
    assert_true(tu_close_rel(h->x[1], 0.02, 1e-15));
    assert_true(h->f[2] == 5000.0);
    assert_true(tu_close_rel(h->v[2], 2.0, 1e-12)); /* 2 cm over 10 ms */
    lf_history_free(h);
}

static void test_unit_spellings(void **state)
{
    /* underscore units, unbracketed case, spaces inside brackets,
     * no space before the bracket, v_cmd with a voltage */
    lf_history *h = read_text("spell.csv",
                              "TIME_s, Displacement[ mm ] ,LOAD_lbf,v_cmd_V,Vel (in/s)\n"
                              "0,1,1,0,1\n0.5,2,2,12,-2\n",
                              0, NULL, NULL);
    (void)state;
    assert_int_equal(h->n, 2);
    assert_true(tu_close_rel(h->x[1], 2e-3, 1e-15));
    assert_true(tu_close_rel(h->f[1], 2 * 4.4482216152605, 1e-15));
    assert_non_null(h->volt);
    assert_true(h->volt[1] == 12.0);
    assert_non_null(h->v_meas);
    assert_true(tu_close_rel(h->v_meas[1], -2 * INCH, 1e-15));
    assert_non_null(strstr(h->columns, "voltage [V] <- col 4 'v_cmd_V'"));
    assert_non_null(strstr(h->columns, "Vel (in/s) (col 5) available for --velocity measured"));
    lf_history_free(h);

    /* a column named like a role prefix but not one is ignored */
    h = read_text("spell2.csv", "t [s],x [in],f [N],actuator_1 [lbf],v_cmd2\n0,0,0,1,x\n1,1,1,,y\n",
                  0, NULL, NULL);
    assert_int_equal(h->n, 2);
    assert_null(h->volt);
    assert_non_null(strstr(h->columns, "; ignored: actuator_1 [lbf], v_cmd2"));
    lf_history_free(h);
}

static void test_quoting(void **state)
{
    static const char *text =
        "\"time [s]\",\"stroke [in]\",force [kip],\"comment, free text\"\n"
        "0,\"0.5\",0,\"a, b\"\n"
        "1, 1 ,\" 1 \",\"say \"\"hi\"\", then go\"\n"
        "2,2,2,\"two\nlines\"\n"
        "3,3,3,\n";
    lf_history *h = read_text("quoted.csv", text, 0, NULL, NULL);
    (void)state;
    assert_int_equal(h->n, 4);
    assert_true(tu_close_rel(h->x[0], 0.5 * INCH, 1e-15));
    assert_true(tu_close_rel(h->f[1], KIP, 1e-15));
    assert_true(h->t[3] == 3.0);
    assert_non_null(strstr(h->columns, "ignored: comment, free text"));
    lf_history_free(h);
}

static void test_line_ends_and_bom(void **state)
{
    lf_history *h;
    (void)state;
    h = read_text("crlf.csv", "time [s],stroke [m],force [N]\r\n0,0,0\r\n1,1,1\r\n\r\n2,4,2\r\n", 0,
                  NULL, NULL);
    assert_int_equal(h->n, 3);
    assert_true(h->x[2] == 4.0);
    assert_true(h->v[2] == 3.0);
    lf_history_free(h);

    h = read_text("cr.csv", "time [s],stroke [m],force [N]\r0,0,0\r1,1,1\r", 0, NULL, NULL);
    assert_int_equal(h->n, 2);
    lf_history_free(h);

    h = read_text("bom.csv", "\xef\xbb\xbftime [s],stroke [m],force [N]\n0,0,0\n1,1,1", 0, NULL,
                  NULL); /* and no line end at the end */
    assert_int_equal(h->n, 2);
    assert_true(h->f[1] == 1.0);
    assert_non_null(strstr(h->columns, "time [s] <- col 1 'time [s]'"));
    lf_history_free(h);

    /* error columns count characters after the BOM */
    expect_error("bom-bad.csv", "\xef\xbb\xbftime [s],stroke [furlong],force [N]\n0,0,0\n1,1,1\n",
                 0, NULL, LF_EDATA, 1, 10, "unknown unit 'furlong'", NULL);
}

static void test_comments_and_blank_lines(void **state)
{
    static const char *text = "# exported by the lab\n"
                              "   # indented comment\n"
                              "\n"
                              "time [s],stroke [in],force [kip]\n"
                              "# a comment after the header\n"
                              "0,0,0\n"
                              "\n"
                              "  \t \n"
                              "1,1,1\n"
                              "# end\n"
                              ",,\n";
    lf_history *h = read_text("comments.csv", text, 0, NULL, NULL);
    char *path;
    (void)state;
    assert_int_equal(h->n, 2);
    lf_history_free(h);
    /* line numbers count the comments */
    path = tu_write_file(tu_tmpdir(), "comments-bad.csv",
                         "# c1\n# c2\ntime [s],stroke [in],force [kip]\n# c3\n0,0,0\n1,1,x\n", 0);
    expect_error_at(path, NULL, LF_EDATA, 6, 5, "cannot read 'x' as a number", NULL);
    free(path);
}

static void test_irregular_sampling(void **state)
{
    lf_history *h = read_text("irregular.csv",
                              "time [s],stroke [m],force [N]\n0,0,0\n0.1,0.1,1\n0.15,0.2,1\n0.4,0.2,1\n",
                              0, NULL, NULL);
    (void)state;
    assert_int_equal(h->n, 4);
    assert_true(tu_close_rel(h->v[1], 1.0, 1e-12));
    assert_true(tu_close_rel(h->v[2], 2.0, 1e-12));
    assert_true(h->v[3] == 0.0);
    lf_history_free(h);
}

static void test_extra_columns_ignored(void **state)
{
    static const char *text = "index,time [s],displacement [in],force [kip],velocity [in/s],"
                              "actuator_1 [lbf],actuator_2 [lbf],note\n"
                              "1,0,0,0,1,13.3,17.3,\n"
                              "2,0.5,0.25,1,2,,,anything\n";
    lf_history *h = read_text("extra.csv", text, 0, NULL, NULL);
    (void)state;
    assert_int_equal(h->n, 2);
    assert_true(tu_close_rel(h->x[1], 0.25 * INCH, 1e-15));
    assert_non_null(h->v_meas);
    assert_true(tu_close_rel(h->v_meas[1], 2 * INCH, 1e-15));
    assert_string_equal(h->columns,
                        "time [s] <- col 2 'time [s]', stroke [m] <- col 3 'displacement [in]', "
                        "force [N] <- col 4 'force [kip]'; velocity [in/s] (col 5) available for "
                        "--velocity measured; ignored: index, actuator_1 [lbf], "
                        "actuator_2 [lbf], note");
    lf_history_free(h);
}

static void test_no_force_when_not_required(void **state)
{
    lf_csv_options o;
    lf_history *h;
    (void)state;
    lf_csv_default_options(&o);
    o.require_force = 0;
    h = read_text("noforce.csv", "time [s],stroke [mm]\n0,0\n1,1\n", 0, &o, NULL);
    assert_int_equal(h->n, 2);
    assert_null(h->f);
    lf_history_free(h);
    expect_error("noforce2.csv", "time [s],stroke [mm]\n0,0\n1,1\n", 0, NULL, LF_EDATA, 1, 0,
                 "no force column", "'time [s]', 'stroke [mm]'");
}

static void test_units_flag(void **state)
{
    lf_csv_options o;
    lf_error err;
    char *storage = NULL, *path;
    lf_history *h;
    (void)state;

    lf_csv_default_options(&o);
    assert_int_equal(lf_csv_parse_units_flag("time=s, stroke = in ,force=kip,velocity=in/s", &o,
                                             &storage, &err),
                     LF_OK);
    assert_non_null(storage);
    assert_string_equal(o.time_unit, "s");
    assert_string_equal(o.stroke_unit, "in");
    assert_string_equal(o.force_unit, "kip");
    assert_string_equal(o.velocity_unit, "in/s");
    assert_null(o.voltage_unit);

    path = tu_write_file(tu_tmpdir(), "nounits.csv", "time,stroke,force [N],vel\n0,0,0,1\n1,2,3,4\n", 0);
    h = lf_csv_read(path, &o, &err);
    assert_non_null(h);
    assert_true(tu_close_rel(h->x[1], 2 * INCH, 1e-15));
    assert_true(h->f[1] == 3.0); /* the header's own unit wins over --units */
    assert_true(tu_close_rel(h->v_meas[0], INCH, 1e-15));
    assert_non_null(strstr(h->columns, "stroke [m] <- col 2 'stroke' (--units in)"));
    assert_non_null(strstr(h->columns, "time [s] <- col 1 'time' (--units s), "));
    assert_non_null(strstr(h->columns, "force [N] <- col 3 'force [N]';"));
    lf_history_free(h);

    /* without the flag: the first column without a unit is the error */
    expect_error_at(path, NULL, LF_EDATA, 1, 1, "column 1 'time' (time) has no unit", "--units time=");
    free(path);
    free(storage);

    /* bad specifications */
    storage = NULL;
    lf_csv_default_options(&o);
    assert_int_equal(lf_csv_parse_units_flag("time=s,speed=in", &o, &storage, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "unknown column 'speed'"));
    assert_null(storage);
    assert_null(o.time_unit); /* opt untouched on failure */
    assert_int_equal(lf_csv_parse_units_flag("stroke=furlong", &o, &storage, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "unknown unit 'furlong'"));
    assert_non_null(strstr(err.msg, "m, mm, cm, in"));
    assert_int_equal(lf_csv_parse_units_flag("stroke=kip", &o, &storage, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "'kip' is a force unit, not a length unit"));
    assert_int_equal(lf_csv_parse_units_flag("stroke", &o, &storage, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "not COLUMN=UNIT"));
    assert_int_equal(lf_csv_parse_units_flag("stroke=in,x=mm", &o, &storage, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "given twice"));
    assert_int_equal(lf_csv_parse_units_flag("force=", &o, &storage, &err), LF_EUSAGE);
    assert_int_equal(lf_csv_parse_units_flag("", &o, &storage, &err), LF_EUSAGE);
    assert_int_equal(lf_csv_parse_units_flag(NULL, &o, &storage, &err), LF_EUSAGE);
    assert_null(storage);
    assert_null(o.stroke_unit);

    /* a bad override set directly in the options is a usage error */
    o.stroke_unit = "kg";
    expect_error("badoverride.csv", "time [s],stroke,force [N]\n0,0,0\n1,1,1\n", 0, &o, LF_EUSAGE,
                 0, 0, "--units stroke=kg", NULL);
}

static void test_multibyte_columns(void **state)
{
    (void)state;
    /* columns count characters: 'é' is 2 bytes but one column */
    expect_error("utf8.csv", "note,time [s],stroke [in],force [kip]\n\xc3\xa9,0,0,0\n\xc3\xa9,1,1,abc\n",
                 0, NULL, LF_EDATA, 3, 7, "cannot read 'abc' as a number in column 'force [kip]'",
                 NULL);
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void test_performance_30000_rows(void **state)
{
    const size_t rows = 30000;
    size_t cap = 64 * rows + 256, len = 0, i;
    char *text = malloc(cap), *path;
    lf_error err;
    lf_history *h;
    double t0, dt;
    (void)state;
    assert_non_null(text);
    len += (size_t)snprintf(text + len, cap - len,
                            "time [s],stroke [in],force [kip],velocity [in/s]\n");
    for (i = 0; i < rows; i++)
        len += (size_t)snprintf(text + len, cap - len, "%.6f,%.9f,%.9f,%.6f\n", 0.005 * (double)i,
                                0.5 * sin(0.01 * (double)i), 30.0 * cos(0.01 * (double)i),
                                1.0 * cos(0.01 * (double)i));
    path = tu_write_file(tu_tmpdir(), "big.csv", text, len);
    t0 = now_seconds();
    h = lf_csv_read(path, NULL, &err);
    dt = now_seconds() - t0;
    if (!h)
        fail_msg("%s", err.msg);
    assert_int_equal(h->n, rows);
    assert_true(tu_close_rel(h->t[rows - 1], 0.005 * (double)(rows - 1), 1e-12));
    /* The time is printed; it fails the test only when asked for
     * (LF_TEST_TIMING=1): speed is judged by benchmarks, not by a unit test
     * on a shared, busy machine (under a load of 10-16 on 2 cores this read
     * took 0.12-0.17 s, most of it hashing and parsing) */
    if (getenv("LF_TEST_TIMING") && dt >= 0.1)
        fail_msg("reading %zu rows took %.3f s (limit 0.1 s)", rows, dt);
    print_message("read %zu rows in %.2f ms\n", rows, 1e3 * dt);
    lf_history_free(h);
    free(path);
    free(text);
}

/* ---- bad files: one test per failure ------------------------------------ */

static void test_missing_file(void **state)
{
    char path[4200];
    (void)state;
    snprintf(path, sizeof path, "%s/does-not-exist.csv", tu_tmpdir());
    expect_error_at(path, NULL, LF_ENOINPUT, 0, 0, "cannot open", "No such file");
}

static void test_null_error_and_optional_roles(void **state)
{
    char *path = tu_write_file(tu_tmpdir(), "noerr.csv", "time [s],stroke [in]\n0,0\n1,1\n", 0);
    (void)state;
    /* err may be NULL: still NULL returned, nothing written */
    assert_null(lf_csv_read(path, NULL, NULL));
    assert_null(lf_csv_read(NULL, NULL, NULL));
    free(path);
    /* voltage and velocity columns need units too, of the right kind */
    expect_error("velunit.csv", "time [s],stroke [in],force [N],velocity [in]\n0,0,0,0\n1,1,1,1\n",
                 0, NULL, LF_EDATA, 1, 32, "'in' is a length unit", "velocity column");
    /* ... but an optional channel without any unit is left out, not fatal */
    {
        char *p2 = tu_write_file(tu_tmpdir(), "voltunit.csv",
                                 "time [s],stroke [in],force [N],voltage\n0,0,0,0\n1,1,1,1\n", 0);
        lf_history *h = lf_csv_read(p2, NULL, NULL);
        assert_non_null(h);
        assert_null(h->volt);
        assert_non_null(strstr(h->columns, "voltage"));
        lf_history_free(h);
        free(p2);
    }
}

static void test_directory(void **state)
{
    const char *dir = tu_tmpdir();
    (void)state;
    expect_error_at(dir, NULL, LF_ENOINPUT, 0, 0, "is a directory", NULL);
}

static void test_empty_file(void **state)
{
    (void)state;
    expect_error("empty.csv", "", 0, NULL, LF_EDATA, 0, 0, "empty file", NULL);
    expect_error("blank.csv", "\n\n  \n", 0, NULL, LF_EDATA, 0, 0, "empty file", NULL);
    expect_error("bomonly.csv", "\xef\xbb\xbf", 0, NULL, LF_EDATA, 0, 0, "empty file", NULL);
    expect_error("comments-only.csv", "# nothing here\n# at all\n", 0, NULL, LF_EDATA, 0, 0,
                 "no header row", NULL);
}

static void test_header_only(void **state)
{
    (void)state;
    expect_error("hdr.csv", "time [s],stroke [in],force [kip]\n", 0, NULL, LF_EDATA, 1, 0,
                 "header only", NULL);
    expect_error("hdr2.csv", "# one\n# two\ntime [s],stroke [in],force [kip]\n\n# end\n", 0, NULL,
                 LF_EDATA, 3, 0, "header only", NULL);
}

static void test_one_row(void **state)
{
    (void)state;
    expect_error("onerow.csv", "# c\ntime [s],stroke [in],force [kip]\n0,0,0\n", 0, NULL, LF_EDATA,
                 3, 0, "only one data row", "at least 2");
}

static void test_missing_column(void **state)
{
    (void)state;
    expect_error("nostroke.csv", "time [s],force [kip],temp [C]\n0,0,0\n1,1,1\n", 0, NULL,
                 LF_EDATA, 1, 0, "no stroke column", "'time [s]', 'force [kip]', 'temp [C]'");
    expect_error("notime.csv", "# x\nstroke [in],force [kip]\n0,0\n1,1\n", 0, NULL, LF_EDATA, 2, 0,
                 "no time column", NULL);
}

static void test_unknown_unit(void **state)
{
    (void)state;
    expect_error("unit.csv", "time [s],stroke [furlong],force [kip]\n0,0,0\n1,1,1\n", 0, NULL,
                 LF_EDATA, 1, 10, "unknown unit 'furlong' in column 2 'stroke [furlong]'",
                 "m, mm, cm, in");
    expect_error("unit2.csv", "time [s],stroke [in],force [kg]\n0,0,0\n1,1,1\n", 0, NULL,
                 LF_EDATA, 1, 22, "unknown unit 'kg'", NULL);
}

static void test_wrong_dimension(void **state)
{
    (void)state;
    expect_error("dim.csv", "time [s], stroke [kip],force [kip]\n0,0,0\n1,1,1\n", 0, NULL,
                 LF_EDATA, 1, 11, "'kip' is a force unit", "needs a length unit");
}

static void test_missing_unit(void **state)
{
    (void)state;
    expect_error("nounit.csv", "time [s],stroke,force [kip]\n0,0,0\n1,1,1\n", 0, NULL, LF_EDATA,
                 1, 10, "column 2 'stroke' (stroke) has no unit", "--units stroke=UNIT");
}

static void test_duplicate_role(void **state)
{
    (void)state;
    expect_error("duprole.csv", "time [s],stroke [in],x [mm],force [N]\n0,0,0,0\n1,1,1,1\n", 0,
                 NULL, LF_EDATA, 1, 22,
                 "columns 2 'stroke [in]' and 3 'x [mm]' are both stroke columns", NULL);
}

static void test_non_numeric(void **state)
{
    char *t = with_header("0,0,0\n0.01,0.1,abc\n");
    (void)state;
    expect_error("nonnum.csv", t, 0, NULL, LF_EDATA, 3, 10,
                 "cannot read 'abc' as a number in column 'force [kip]'", NULL);
    free(t);
    t = with_header("0,0,0\n0.01,1.5.2,1\n");
    expect_error("nonnum2.csv", t, 0, NULL, LF_EDATA, 3, 6, "cannot read '1.5.2'", "stroke [in]");
    free(t);
    t = with_header("0,0,0\n0.01, 12abc ,1\n"); /* trailing garbage; col at the text */
    expect_error("nonnum3.csv", t, 0, NULL, LF_EDATA, 3, 7, "cannot read '12abc'", NULL);
    free(t);
}

static void test_nan(void **state)
{
    char *t = with_header("0,0,0\n0.01,NaN,1\n");
    (void)state;
    expect_error("nan.csv", t, 0, NULL, LF_EDATA, 3, 6, "'NaN' in column 'stroke [in]'",
                 "not a number");
    free(t);
}

static void test_inf(void **state)
{
    char *t = with_header("0,0,0\n0.01,0,-inf\n");
    (void)state;
    expect_error("inf.csv", t, 0, NULL, LF_EDATA, 3, 8, "'-inf' in column 'force [kip]'",
                 "infinite");
    free(t);
    t = with_header("0,0,0\n1e999,0,1\n");
    expect_error("inf2.csv", t, 0, NULL, LF_EDATA, 3, 1, "'1e999' in column 'time [s]'",
                 "too large");
    free(t);
}

static void test_time_not_increasing(void **state)
{
    char *t = with_header("0,0,0\n0.02,0,0\n0.01,0,0\n");
    (void)state;
    expect_error("backwards.csv", t, 0, NULL, LF_EDATA, 4, 1,
                 "time goes backwards: '0.01' on line 4 comes after '0.02' on line 3", NULL);
    free(t);
}

static void test_duplicate_timestamp(void **state)
{
    char *t = with_header("0,0,0\n0.01,0,0\n# x\n 0.01 ,0,0\n");
    (void)state;
    expect_error("dup.csv", t, 0, NULL, LF_EDATA, 5, 2,
                 "duplicate timestamp: time '0.01' on line 5 repeats '0.01' on line 3", NULL);
    free(t);
}

static void test_ragged_row(void **state)
{
    char *t = with_header("0,0,0\n0.01,0\n");
    (void)state;
    expect_error("short.csv", t, 0, NULL, LF_EDATA, 3, 7, "expected 3 fields", "found 2");
    free(t);
    t = with_header("0,0,0\n0.01,0,0,5\n0.02,0,0\n");
    expect_error("long.csv", t, 0, NULL, LF_EDATA, 3, 10, "expected 3 fields", "found 4");
    free(t);
    /* a trailing separator (an empty extra field) is tolerated */
    t = with_header("0,0,0,\n0.01,0,0,\n");
    {
        lf_history *h = read_text("trailing.csv", t, 0, NULL, NULL);
        assert_int_equal(h->n, 2);
        lf_history_free(h);
    }
    free(t);
}

static void test_empty_role_cell(void **state)
{
    char *t = with_header("0,0,0\n0.01,,1\n");
    (void)state;
    expect_error("emptycell.csv", t, 0, NULL, LF_EDATA, 3, 6, "empty cell in column 'stroke [in]'",
                 NULL);
    free(t);
}

static void test_long_line(void **state)
{
    const size_t big = 3u << 20; /* 3 MiB on line 3 */
    size_t hl = strlen(HDR);
    char *t = malloc(hl + 6 + big + 11);
    lf_csv_options o;
    (void)state;
    assert_non_null(t);
    memcpy(t, HDR, hl);
    memcpy(t + hl, "0,0,0\n", 6);
    memset(t + hl + 6, '1', big);
    memcpy(t + hl + 6 + big, ",0,0\n1,1,1\n", 11);
    expect_error("longline.csv", t, hl + 6 + big + 11, NULL, LF_EDATA, 3, 0,
                 "line is longer than 1048576 bytes", NULL);
    free(t);
    /* a smaller limit set in the options */
    lf_csv_default_options(&o);
    o.max_line = 40;
    t = with_header("0,0,0\n0.01,0.000000000000000000000000000000000000001,0\n");
    expect_error("longline2.csv", t, 0, &o, LF_EDATA, 3, 0, "longer than 40 bytes", NULL);
    free(t);
    /* an unclosed quote cannot swallow the file either */
    t = with_header("0,0,0\n0.01,\"0,0\n1,1,1\n2,2,2\n");
    expect_error("openquote.csv", t, 0, NULL, LF_EDATA, 3, 0, "not closed", "end of the file");
    free(t);
    t = with_header("0,0,0\n0.01,\"0,0\n1,1,1\n2,2,2\n3,3,3\n4,4,4\n5,5,5\n6,6,6\n7,7,7\n");
    expect_error("openquote2.csv", t, 0, &o, LF_EDATA, 3, 0, "not closed within 40 bytes", NULL);
    free(t);
}

static void test_binary(void **state)
{
    static const char png[] = "\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\x01\0";
    char *t;
    (void)state;
    expect_error("image.csv", png, sizeof png - 1, NULL, LF_EDATA, 1, 1, "looks like a binary file",
                 NULL);
    {
        static const char rows[] = "0,0,0\n1,\0,1\n";
        size_t hl = strlen(HDR), len = hl + sizeof rows - 1;
        t = malloc(len);
        assert_non_null(t);
        memcpy(t, HDR, hl);
        memcpy(t + hl, rows, sizeof rows - 1);
        expect_error("nul.csv", t, len, NULL, LF_EDATA, 3, 3, "looks like a binary file",
                     "NUL byte");
        free(t);
    }
    expect_error("latin1.csv", "time [s],stro\xffke [in],force [kip]\n0,0,0\n1,1,1\n", 0, NULL,
                 LF_EDATA, 1, 14, "looks like a binary file", NULL);
    expect_error("utf16.csv", "\xff\xfet\0i\0m\0e\0", 10, NULL, LF_EDATA, 1, 1,
                 "looks like a binary file", "UTF-16");
}

/* ---- real exports (../shared/datasets), skipped when absent -------------- */

static void test_real_brfd(void **state)
{
    const char *p = tu_shared_dataset("real/brfd-friction-damper/dataset-3_1Hz30lbtension1amplitude.csv");
    lf_error err;
    lf_history *h;
    double t0, dt;
    size_t i;
    (void)state;
    if (!p) {
        skip();
        return;
    }
    t0 = now_seconds();
    h = lf_csv_read(p, NULL, &err);
    dt = now_seconds() - t0;
    if (!h)
        fail_msg("%s", err.msg);
    print_message("read %zu rows in %.2f ms\n", h->n, 1e3 * dt);
    assert_int_equal(h->n, 7169);
    for (i = 1; i < h->n; i++)
        if (!tu_close_rel(h->t[i] - h->t[i - 1], 1.0 / 1024.0, 1e-9))
            fail_msg("dt at sample %zu is %.12g", i, h->t[i] - h->t[i - 1]);
    assert_true(h->t[h->n - 1] == 7.0);
    /* first row: 0,-0.000117838383,0.00800879963,-0.060987145,13.37...,17.32... */
    assert_true(tu_close_rel(h->x[0], -0.000117838383 * INCH, 1e-14));
    assert_true(tu_close_rel(h->f[0], 0.00800879963 * KIP, 1e-14));
    assert_non_null(h->v_meas);
    assert_true(tu_close_rel(h->v_meas[0], -0.060987145 * INCH, 1e-14));
    assert_null(h->volt);
    assert_int_equal(strlen(h->sha256), 64);
    assert_non_null(strstr(h->columns, "stroke [m] <- col 2 'displacement [in]'"));
    assert_non_null(strstr(h->columns, "force [N] <- col 3 'force [kip]'"));
    assert_non_null(strstr(h->columns, "velocity [in/s] (col 4) available for --velocity measured"));
    assert_non_null(strstr(h->columns, "ignored: actuator_1 [lbf], actuator_2 [lbf]"));
    lf_history_free(h);
}

static void test_real_tribometer(void **state)
{
    const char *p = tu_shared_dataset("real/tribometer-reciprocating/test_data_2.csv");
    lf_error err;
    lf_history *h;
    double dmin = INFINITY, dmax = 0.0;
    size_t i;
    (void)state;
    if (!p) {
        skip();
        return;
    }
    h = lf_csv_read(p, NULL, &err);
    if (!h)
        fail_msg("%s", err.msg);
    assert_int_equal(h->n, 42579);
    for (i = 1; i < h->n; i++) {
        double d = h->t[i] - h->t[i - 1];
        assert_true(d > 0.0);
        dmin = fmin(dmin, d);
        dmax = fmax(dmax, d);
    }
    assert_true(dmax > 1.5 * dmin); /* irregular time steps */
    assert_true(tu_close_rel(h->x[0], -110.0355e-3, 1e-14));
    assert_true(tu_close_rel(h->f[0], 0.0002422, 1e-14));
    assert_true(tu_close_rel(h->t[h->n - 1], 213.784, 1e-14));
    assert_null(h->v_meas);
    assert_non_null(strstr(h->columns, "ignored: normal [N]"));
    lf_history_free(h);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sha256_vectors),
        cmocka_unit_test(test_sha256_file),
        cmocka_unit_test(test_options_default),
        cmocka_unit_test(test_basic_comma),
        cmocka_unit_test(test_semicolon_decimal_comma),
        cmocka_unit_test(test_tab_parentheses_aliases),
        cmocka_unit_test(test_unit_spellings),
        cmocka_unit_test(test_quoting),
        cmocka_unit_test(test_line_ends_and_bom),
        cmocka_unit_test(test_comments_and_blank_lines),
        cmocka_unit_test(test_irregular_sampling),
        cmocka_unit_test(test_extra_columns_ignored),
        cmocka_unit_test(test_no_force_when_not_required),
        cmocka_unit_test(test_units_flag),
        cmocka_unit_test(test_multibyte_columns),
        cmocka_unit_test(test_performance_30000_rows),
        cmocka_unit_test(test_missing_file),
        cmocka_unit_test(test_directory),
        cmocka_unit_test(test_null_error_and_optional_roles),
        cmocka_unit_test(test_empty_file),
        cmocka_unit_test(test_header_only),
        cmocka_unit_test(test_one_row),
        cmocka_unit_test(test_missing_column),
        cmocka_unit_test(test_unknown_unit),
        cmocka_unit_test(test_wrong_dimension),
        cmocka_unit_test(test_missing_unit),
        cmocka_unit_test(test_duplicate_role),
        cmocka_unit_test(test_non_numeric),
        cmocka_unit_test(test_nan),
        cmocka_unit_test(test_inf),
        cmocka_unit_test(test_time_not_increasing),
        cmocka_unit_test(test_duplicate_timestamp),
        cmocka_unit_test(test_ragged_row),
        cmocka_unit_test(test_empty_role_cell),
        cmocka_unit_test(test_long_line),
        cmocka_unit_test(test_binary),
        cmocka_unit_test(test_real_brfd),
        cmocka_unit_test(test_real_tribometer),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
