/* lugrefit — reading a test history from a CSV export (SPEC §2).
 *
 * Format: optional '#' comment lines, a header row naming the columns,
 * separator ',' ';' or tab (detected from the header), quoted fields, CRLF
 * or LF line ends, an optional UTF-8 BOM.  Column roles by name,
 * case-insensitive: time "time"/"t"; stroke "stroke"/"displacement"/"disp"/
 * "x"; force "force"/"load"/"f"; voltage "voltage"/"v_cmd"; measured
 * velocity "velocity"/"vel".  Units in the header: "stroke [in]",
 * "stroke (in)" or "stroke_in".  Other columns are ignored.
 *
 * Errors are one line, "PATH:LINE:COL: message", with the status codes of
 * SPEC §1: LF_ENOINPUT for a missing/unreadable file, LF_EDATA for
 * everything wrong inside it (empty, header only, missing column, unknown
 * or missing unit, non-numeric cell, NaN/Inf, time not strictly increasing,
 * ragged row, over-long line, binary content).  COL is the 1-based
 * character column where the offending field starts.
 */
#ifndef LUGREFIT_CSV_H
#define LUGREFIT_CSV_H

#include "lugrefit/history.h"
#include "lugrefit/status.h"
#include "lugrefit/units.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lf_csv_options {
    /* Units for columns whose header carries none (the --units flag);
     * NULL = a column without a unit is an error.  Each is a unit name
     * accepted by lf_unit_lookup. */
    const char *time_unit;
    const char *stroke_unit;
    const char *force_unit;
    const char *voltage_unit;
    const char *velocity_unit;
    int require_force;   /* non-zero: a force column must exist */
    size_t max_line;     /* longest line accepted [bytes]; 0 = 1 MiB */
} lf_csv_options;

/* Fills *opt with the defaults (no unit overrides, force required, 1 MiB). */
void lf_csv_default_options(lf_csv_options *opt);

/* Reads PATH into a new history: t, x_raw = x (SI), v by differencing, f
 * (if present), volt and v_meas if those columns exist, source = path,
 * sha256 of the file bytes, and `columns` describing which columns were
 * used and which were ignored.  opt may be NULL (defaults).  Returns NULL
 * with err filled on failure; the caller frees the result with
 * lf_history_free. */
lf_history *lf_csv_read(const char *path, const lf_csv_options *opt,
                        lf_error *err);

/* Parses a --units specification "time=s,stroke=in,force=kip" into opt
 * (pointers into a copy kept in *storage, which the caller frees with
 * free()).  Returns LF_EUSAGE with a message on a bad specification. */
int lf_csv_parse_units_flag(const char *spec, lf_csv_options *opt,
                            char **storage, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
