/* Parameter and input rules of Driver.fmu with the Python backend's messages, word for word:
 *
 *   - parameters (fmi2ExitInitializationMode): gnt_driver.config.driver_from_dict's [controller] checks, in
 *     CONTROLLER order: gnt_kit.config_files.number's rule ("controller.mass_kg = -1: must be > 0"), then the
 *     declared range ("controller.mass_kg = 1e+300: must lie in [0, 10000000]"). ProjectSlave._build_checked's
 *     pass over the declared bounds adds nothing here: the bounds are the same Key's min and max, and every
 *     value outside them was named by these messages already;
 *   - inputs (fmi2DoStep): ProjectSlave._bound_problems, finite and within the declared bounds.
 *
 * Numbers are printed as Python prints them (repr, gnt_kit.config_files.fmt, format "g"). The three printers
 * are the native GNTVehicle's (build/native/gnt_vehicle/checks.c); they live in each FMU's sources because
 * each FMU is compiled from its own folders. */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "driver_fmu.h"

#define MESSAGE 512

/* ------------------------------------------------------------------ numbers as Python prints them */

static const char *non_finite(double v)
{
    return isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
}

/* The shortest "%.*e" that reads back as v (Python's repr is the shortest round trip). */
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
const char *driver_py_repr(double v, char *buf, size_t len)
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
const char *driver_py_fmt(double v, char *buf, size_t len)
{
    if (isfinite(v) && v == floor(v) && fabs(v) < 1e15)
        return snprintf(buf, len, "%.0f", v == 0.0 ? 0.0 : v), buf;
    return driver_py_repr(v, buf, len);
}

/* format(v, "g") equals C's %g for finite values; Python prints nan and inf without a sign on nan */
static const char *py_g(double v, char *buf, size_t len)
{
    if (!isfinite(v))
        return snprintf(buf, len, "%s", non_finite(v)), buf;
    snprintf(buf, len, "%g", v);
    return buf;
}

/* ------------------------------------------------------------------ inputs */

int driver_input_problem(int k, double u, char *buf, size_t len)
{
    const driver_input_info *in = &driver_fmu_data.inputs[k];
    char a[40], b[40];
    if (!isfinite(u))
        return snprintf(buf, len, "%s = %s: must be finite", in->name, driver_py_repr(u, a, sizeof a)), 1;
    if (u < in->min)
        return snprintf(buf, len, "%s = %s %s: below its bound min = %s %s", in->name, py_g(u, a, sizeof a),
                        in->unit, py_g(in->min, b, sizeof b), in->unit), 1;
    if (u > in->max)
        return snprintf(buf, len, "%s = %s %s: above its bound max = %s %s", in->name, py_g(u, a, sizeof a),
                        in->unit, py_g(in->max, b, sizeof b), in->unit), 1;
    return 0;
}

/* ------------------------------------------------------------------ parameters */

/* The problem of one [controller] value (config_files.number's rule, then config's range), or 0. */
static int parameter_problem(const driver_parameter_info *p, double v, char *buf, size_t len)
{
    char a[40], lo[40], hi[40];
    const char *rule = !isfinite(v) ? "must be finite"
                     : p->rule == DRIVER_RULE_POSITIVE && !(v > 0.0) ? "must be > 0"
                     : p->rule == DRIVER_RULE_NONNEGATIVE && !(v >= 0.0) ? "must be >= 0" : NULL;
    if (rule)
        return snprintf(buf, len, "%s = %s: %s", p->name, driver_py_fmt(v, a, sizeof a), rule), 1;
    if (!(p->min <= v && v <= p->max))
        return snprintf(buf, len, "%s = %s: must lie in [%s, %s]", p->name, driver_py_fmt(v, a, sizeof a),
                        driver_py_fmt(p->min, lo, sizeof lo), driver_py_fmt(p->max, hi, sizeof hi)), 1;
    return 0;
}

int driver_check_parameters(FmwInstance *fi, const double gain[GNT_N_GAINS])
{
    char text[MESSAGE];
    int k, problems = 0;
    for (k = 0; k < GNT_N_GAINS; k++)
        if (parameter_problem(&driver_fmu_data.parameters[k], gain[k], text, sizeof text)) {
            fmw_log(fi, fmi2Error, "parameter %s", text);
            problems++;
        }
    return problems;
}
