/* lugrefit — reading a test history from a CSV export (README "Test data (CSV)").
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
 * README "Commands": LF_ENOINPUT for a missing/unreadable file, LF_EDATA for
 * everything wrong inside it (empty, header only, missing column, unknown
 * or missing unit, non-numeric cell, NaN/Inf, time not strictly increasing,
 * ragged row, over-long line, binary content).  COL is the 1-based
 * character column where the offending field starts.
 *
 * Details of the reading (lib/io/csv.c):
 *  - Comment lines ('#' as the first non-blank character) and blank lines
 *    may stand anywhere; line numbers in messages count them.
 *  - Line ends LF, CRLF or a lone CR.  The separator is the most frequent
 *    of ',' ';' TAB outside quotes in the header line.  In ';'-separated
 *    files a cell with one ',' and no '.' is read with a decimal comma.
 *  - A header cell's unit: "name [u]", "name (u)", or "name_u" when the
 *    part before an underscore is a role name ("v_cmd_V" is voltage in V;
 *    "actuator_1" stays an ignored column).
 *  - Every recognised column (voltage and velocity included) needs a
 *    unit, from the header or from the matching opt->*_unit; when both
 *    are present the header's unit is used.  A unit of another dimension
 *    is an error, as are two columns of one role.
 *  - Cells: strtod on the trimmed cell, nothing may follow the number.
 *    Cells of ignored columns are not read (may be empty or text).  A row
 *    whose cells are all empty (",,,") is skipped; empty fields past the
 *    header's count (a trailing separator) are tolerated.
 *  - A line longer than max_line, and a quoted field left open for more
 *    than max_line bytes, are errors: memory stays bounded by max_line.
 *  - A NUL byte anywhere, a header line that is not UTF-8 text (or has
 *    control characters), or a UTF-16 byte-order mark: "looks like a
 *    binary file".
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
    int lean;            /* non-zero: a history without the v array (v = NULL,
                            8 bytes a sample less; see history.h "lean"); only
                            for lf_replay_stream.  Default 0 */
} lf_csv_options;

/* Fills *opt with the defaults (no unit overrides, force required, 1 MiB). */
void lf_csv_default_options(lf_csv_options *opt);

/* Reads PATH into a new history: t, x_raw = x (SI), v by differencing, f
 * (if present), volt and v_meas if those columns exist, source = path,
 * sha256 of the file bytes, and `columns` describing which columns were
 * used and which were ignored, e.g.
 *   "time [s] <- col 1 'time [s]', stroke [m] <- col 2 'displacement [in]',
 *    force [N] <- col 3 'force [kip]'; velocity [in/s] (col 4) available
 *    for --velocity measured; ignored: actuator_1 [lbf]"
 * (a unit taken from the options is shown as "(--units in)").  opt may be
 * NULL (defaults).  Returns NULL with err filled on failure (err may be
 * NULL); the caller frees the result with lf_history_free.  A unit named
 * in opt that is unknown or of the wrong dimension gives LF_EUSAGE. */
lf_history *lf_csv_read(const char *path, const lf_csv_options *opt,
                        lf_error *err);

/* Parses a --units specification "time=s,stroke=in,force=kip" into opt
 * (pointers into a copy kept in *storage, which the caller frees with
 * free()).  Keys are the role names time, stroke, force, voltage,
 * velocity or any of their header aliases; spaces around keys and units
 * are ignored; other fields of opt are kept.  Returns LF_EUSAGE with a
 * message on a bad specification (unknown role or unit, a unit of the
 * wrong dimension, a role given twice, an empty specification); then opt
 * and *storage are left unchanged. */
int lf_csv_parse_units_flag(const char *spec, lf_csv_options *opt,
                            char **storage, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
