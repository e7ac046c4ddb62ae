/* Text the native FMUs' messages share with the Python backend (fmw_text.h): Python's number printing, the
 * key rules of gnt_kit.config_files.number, ProjectSlave._bound_problems and the parameter report. The
 * Python wording is the specification; each FMU's checks.c adds its own file's rules on top. */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmw_text.h"

/* ------------------------------------------------------------------ numbers as Python prints them */

static const char *non_finite(double v)
{
    return isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
}

/* The shortest "%.*e" that reads back as v (Python's repr is the shortest round trip, David Gay's
   algorithm in CPython's dtoa.c; trying the precisions 1..17 finds the same digit count). */
static int shortest_digits(double v, char *digits, int *exponent)
{
    char text[40], *e;
    int p, n = 0, k;
    for (p = 1; p <= 17; p++) {
        snprintf(text, sizeof text, "%.*e", p - 1, v);
        if (strtod(text, NULL) == v)
            break;
    }
    e = strchr(text, 'e');
    *exponent = (int)strtol(e + 1, NULL, 10);
    for (k = 0; text + k < e; k++)           /* the digits only: the sign and the (locale's) decimal point go */
        if (isdigit((unsigned char)text[k]))
            digits[n++] = text[k];
    while (n > 1 && digits[n - 1] == '0')
        n--;
    digits[n] = '\0';
    return n;
}

/* repr(float): fixed notation for exponents -4..15, else d.ddde+XX (CPython float_repr_style "short"). */
const char *fmw_py_repr(double v, char *buf, size_t len)
{
    char digits[24], body[64];
    int exponent, n, k, at = 0;
    if (!isfinite(v))
        return snprintf(buf, len, "%s", non_finite(v)), buf;
    if (v == 0.0)
        return snprintf(buf, len, "%s", signbit(v) ? "-0.0" : "0.0"), buf;
    n = shortest_digits(v, digits, &exponent);
    if (exponent < -4 || exponent >= 16) {
        at = snprintf(body, sizeof body, "%c%s%s", digits[0], n > 1 ? "." : "", digits + 1);
        snprintf(body + at, sizeof body - (size_t)at, "e%c%02d", exponent < 0 ? '-' : '+', abs(exponent));
    } else if (exponent < 0) {
        at = snprintf(body, sizeof body, "0.");
        for (k = 0; k < -exponent - 1; k++)
            body[at++] = '0';
        snprintf(body + at, sizeof body - (size_t)at, "%s", digits);
    } else {
        for (k = 0; k <= exponent; k++)
            body[at++] = k < n ? digits[k] : '0';
        body[at++] = '.';
        if (n > exponent + 1)
            at += snprintf(body + at, sizeof body - (size_t)at, "%s", digits + exponent + 1);
        else
            body[at++] = '0';
        body[at] = '\0';
    }
    snprintf(buf, len, "%s%s", v < 0 ? "-" : "", body);
    return buf;
}

/* gnt_kit.config_files.fmt: whole floats below 1e15 without ".0", others as repr */
const char *fmw_py_fmt(double v, char *buf, size_t len)
{
    if (isfinite(v) && v == floor(v) && fabs(v) < 1e15)
        return snprintf(buf, len, "%.0f", v == 0.0 ? 0.0 : v), buf;
    return fmw_py_repr(v, buf, len);
}

/* format(v, "g") equals C's %g for finite values; Python prints nan and inf without a sign on nan */
const char *fmw_py_g(double v, char *buf, size_t len)
{
    if (!isfinite(v))
        return snprintf(buf, len, "%s", non_finite(v)), buf;
    snprintf(buf, len, "%g", v);
    return buf;
}

/* ------------------------------------------------------------------ rules and bounds */

/* gnt_kit.config_files.number: "finite", "> 0", ">= 0" */
const char *fmw_number_rule(int rule, double v)
{
    return !isfinite(v) ? "must be finite"
         : rule == FMW_RULE_POSITIVE && !(v > 0.0) ? "must be > 0"
         : rule == FMW_RULE_NONNEGATIVE && !(v >= 0.0) ? "must be >= 0" : NULL;
}

/* ProjectSlave._bound_problems: the unit "1" is not shown, any other after a space */
int fmw_bound_problem(const char *name, const char *unit, double min, double max, double value, char *buf,
                      size_t len)
{
    char a[40], b[40];
    const int plain = strcmp(unit, "1") == 0;
    const char *space = plain ? "" : " ", *shown = plain ? "" : unit;
    if (!isfinite(value))
        return snprintf(buf, len, "%s = %s: must be finite", name, fmw_py_repr(value, a, sizeof a)), 1;
    if (value < min)
        return snprintf(buf, len, "%s = %s%s%s: below its bound min = %s%s%s", name, fmw_py_g(value, a, sizeof a),
                        space, shown, fmw_py_g(min, b, sizeof b), space, shown), 1;
    if (value > max)
        return snprintf(buf, len, "%s = %s%s%s: above its bound max = %s%s%s", name, fmw_py_g(value, a, sizeof a),
                        space, shown, fmw_py_g(max, b, sizeof b), space, shown), 1;
    return 0;
}

/* ------------------------------------------------------------------ the parameter report */

void fmw_report(FmwReport *r, const char *message)
{
    const size_t n = strlen(message);
    fmw_log(r->fi, fmi2Error, "parameter %s", message);
    r->problems++;
    if (r->used + n + 2 > r->size) {
        const size_t size = 2 * (r->size + n + 2);
        char *grown = (char *)realloc(r->said, size);
        if (!grown)
            return;                   /* only the mention test loses; the message was logged */
        r->said = grown;
        r->size = size;
    }
    memcpy(r->said + r->used, message, n);
    r->used += n;
    r->said[r->used++] = '\n';
    r->said[r->used] = '\0';
}

/* ProjectSlave._build_checked: a bound problem is reported only for a parameter no message named yet */
int fmw_mentioned(const FmwReport *r, const char *name)
{
    char probe[256];
    snprintf(probe, sizeof probe, "%s =", name);
    return r->said && strstr(r->said, probe) != NULL;
}

void fmw_report_free(FmwReport *r)
{
    free(r->said);
    r->said = NULL;
    r->used = r->size = 0;
}
