/* lugrefit — units of the test-data columns (units.h).
 *
 * One table maps a unit's spelling to its dimension and its SI factor
 * (SI = factor · value).  SI-prefixed names match exactly, so "mm" and "Mm"
 * differ; the spreadsheet spellings "n", "kn", "KN", "v" are listed
 * explicitly; imperial names (in, inch, lbf, lb, kip, kips, in/s) and "sec"
 * match case-insensitively.
 */
#include "lugrefit/units.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *name;
    lf_dimension dim;
    double factor;
    int nocase; /* 1: match ignoring ASCII case */
    int listed; /* 1: named in lf_unit_names (0 for aliases) */
} unit_entry;

static const unit_entry unit_table[] = {
    /* time */
    {"s", LF_DIM_TIME, 1.0, 0, 1},
    {"sec", LF_DIM_TIME, 1.0, 1, 0},
    {"ms", LF_DIM_TIME, 1e-3, 0, 1},
    /* length */
    {"m", LF_DIM_LENGTH, 1.0, 0, 1},
    {"mm", LF_DIM_LENGTH, 1e-3, 0, 1},
    {"cm", LF_DIM_LENGTH, 1e-2, 0, 1},
    {"um", LF_DIM_LENGTH, 1e-6, 0, 0},
    {"\xc2\xb5m", LF_DIM_LENGTH, 1e-6, 0, 0}, /* µm, MICRO SIGN */
    {"\xce\xbcm", LF_DIM_LENGTH, 1e-6, 0, 0}, /* μm, GREEK SMALL MU */
    {"in", LF_DIM_LENGTH, LF_INCH_M, 1, 1},
    {"inch", LF_DIM_LENGTH, LF_INCH_M, 1, 0},
    {"inches", LF_DIM_LENGTH, LF_INCH_M, 1, 0},
    /* force */
    {"N", LF_DIM_FORCE, 1.0, 0, 1},
    {"n", LF_DIM_FORCE, 1.0, 0, 0},
    {"kN", LF_DIM_FORCE, 1e3, 0, 1},
    {"kn", LF_DIM_FORCE, 1e3, 0, 0},
    {"KN", LF_DIM_FORCE, 1e3, 0, 0},
    {"lbf", LF_DIM_FORCE, LF_LBF_N, 1, 1},
    {"lb", LF_DIM_FORCE, LF_LBF_N, 1, 0},
    {"lbs", LF_DIM_FORCE, LF_LBF_N, 1, 0},
    {"kip", LF_DIM_FORCE, 4448.2216152605 /* 1000 lbf */, 1, 1},
    {"kips", LF_DIM_FORCE, 4448.2216152605 /* 1000 lbf */, 1, 0},
    /* voltage */
    {"V", LF_DIM_VOLTAGE, 1.0, 0, 1},
    {"v", LF_DIM_VOLTAGE, 1.0, 0, 0},
    {"mV", LF_DIM_VOLTAGE, 1e-3, 0, 1},
    /* velocity */
    {"m/s", LF_DIM_VELOCITY, 1.0, 0, 1},
    {"mm/s", LF_DIM_VELOCITY, 1e-3, 0, 1},
    {"cm/s", LF_DIM_VELOCITY, 1e-2, 0, 1},
    {"in/s", LF_DIM_VELOCITY, LF_INCH_M, 1, 1},
    /* acceleration */
    {"g", LF_DIM_ACCEL, LF_G_MS2, 0, 1},
    {"m/s2", LF_DIM_ACCEL, 1.0, 0, 1},
    {"m/s^2", LF_DIM_ACCEL, 1.0, 0, 0},
    {"m/s\xc2\xb2", LF_DIM_ACCEL, 1.0, 0, 0}, /* m/s² */
    {"cm/s2", LF_DIM_ACCEL, 1e-2, 0, 1},
    {"cm/s^2", LF_DIM_ACCEL, 1e-2, 0, 0},
    {"cm/s\xc2\xb2", LF_DIM_ACCEL, 1e-2, 0, 0},
    {"gal", LF_DIM_ACCEL, 1e-2, 1, 0},
};

static int equal_nocase(const char *a, const char *b)
{
    for (; *a && *b; a++, b++)
        if (tolower((unsigned char)*a) != tolower((unsigned char)*b))
            return 0;
    return *a == *b;
}

int lf_unit_lookup(const char *name, lf_dimension *dim, double *factor)
{
    size_t i;
    if (!name)
        return -1;
    for (i = 0; i < sizeof unit_table / sizeof unit_table[0]; i++) {
        const unit_entry *u = &unit_table[i];
        int match = u->nocase ? equal_nocase(name, u->name) : strcmp(name, u->name) == 0;
        if (match) {
            if (dim)
                *dim = u->dim;
            if (factor)
                *factor = u->factor;
            return 0;
        }
    }
    return -1;
}

int lf_quantity_parse(const char *text, lf_dimension dim, double *si,
                      int *has_unit)
{
    char unit[32];
    const char *p, *end;
    char *num_end;
    double value, factor = 1.0;
    size_t len;
    lf_dimension udim;

    if (has_unit)
        *has_unit = 0;
    if (!text)
        return -1;
    p = text;
    while (isspace((unsigned char)*p))
        p++;
    if (!*p)
        return -1;
    errno = 0;
    value = strtod(p, &num_end);
    if (num_end == p || errno == ERANGE || !isfinite(value))
        return -1;
    p = num_end;
    while (isspace((unsigned char)*p))
        p++;
    end = p + strlen(p);
    while (end > p && isspace((unsigned char)end[-1]))
        end--;
    len = (size_t)(end - p);
    if (len > 0) {
        if (len >= sizeof unit)
            return -1;
        memcpy(unit, p, len);
        unit[len] = '\0';
        if (lf_unit_lookup(unit, &udim, &factor) != 0)
            return -1;
        if (dim != LF_DIM_NONE && udim != dim)
            return -1;
        if (has_unit)
            *has_unit = 1;
    }
    if (!isfinite(factor * value))
        return -1; /* finite as written, not in SI (1e308 kip) */
    if (si)
        *si = factor * value;
    return 0;
}

size_t lf_unit_names(lf_dimension dim, char *buf, size_t size)
{
    size_t i, len = 0;
    int fits = buf != NULL && size > 0;
    if (fits)
        buf[0] = '\0';
    for (i = 0; i < sizeof unit_table / sizeof unit_table[0]; i++) {
        const unit_entry *u = &unit_table[i];
        const char *sep = len ? ", " : "";
        size_t need;
        if (u->dim != dim || !u->listed)
            continue;
        need = strlen(sep) + strlen(u->name);
        if (fits && len + need < size) {
            strcpy(buf + len, sep);
            strcpy(buf + len + strlen(sep), u->name);
        } else {
            fits = 0; /* keep the list a prefix: stop writing, keep counting */
        }
        len += need;
    }
    return len;
}

const char *lf_dimension_name(lf_dimension dim)
{
    switch (dim) {
    case LF_DIM_NONE:
        return "dimensionless";
    case LF_DIM_TIME:
        return "time";
    case LF_DIM_LENGTH:
        return "length";
    case LF_DIM_FORCE:
        return "force";
    case LF_DIM_VOLTAGE:
        return "voltage";
    case LF_DIM_VELOCITY:
        return "velocity";
    case LF_DIM_ACCEL:
        return "acceleration";
    }
    return "unknown";
}
