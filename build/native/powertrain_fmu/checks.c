/* Parameter and input rules of Powertrain with the Python backend's messages, word for word:
 *
 *   - the powertrain file's key rules (powertrain/config.py _checked: gnt_kit/config_files.py number's
 *     "key = value: must be > 0", then "must be <= max"), in powertrain_from_dict's order (generated,
 *     powertrain_data.h): P_aux_W, the gearbox, the battery (its keys, the OCV table, the rules over several
 *     keys), then the motor and the chopper (physical) or the lumped chain;
 *   - the integrator settings (PowertrainSlave._build), once the file's rules hold;
 *   - the declared bounds (ProjectSlave._bound_problems) of every parameter no earlier message named;
 *   - inputs: finite and within their declared bounds.
 * Numbers are printed as Python prints them (repr, fmt, format "g"), so a message reads the same from both
 * backends. The number printing is build/native/gnt_vehicle/checks.c's (to be shared). */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "powertrain_fmu.h"

#define MESSAGE 1024

/* ------------------------------------------------------------------ numbers as Python prints them */

static const char *non_finite(double v) { return isnan(v) ? "nan" : v > 0 ? "inf" : "-inf"; }

/* the shortest "%.*e" that reads back as v (the digit count of Python's repr) */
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
    for (k = 0; text + k < e; k++)
        if (isdigit((unsigned char)text[k]))
            digits[n++] = text[k];
    while (n > 1 && digits[n - 1] == '0')
        n--;
    digits[n] = '\0';
    return n;
}

/* repr(float): fixed notation for exponents -4..15, else d.ddde+XX */
const char *pt_py_repr(double v, char *buf, size_t len)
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
const char *pt_py_fmt(double v, char *buf, size_t len)
{
    if (isfinite(v) && v == floor(v) && fabs(v) < 1e15)
        return snprintf(buf, len, "%.0f", v == 0.0 ? 0.0 : v), buf;
    return pt_py_repr(v, buf, len);
}

/* format(v, "g") */
const char *pt_py_g(double v, char *buf, size_t len)
{
    if (!isfinite(v))
        return snprintf(buf, len, "%s", non_finite(v)), buf;
    snprintf(buf, len, "%g", v);
    return buf;
}

/* str(list of floats): "[3.0, 3.3]" */
static void py_list(const double *v, int n, char *buf, size_t len)
{
    size_t at = 0;
    int k;
    char number[40];
    at += (size_t)snprintf(buf, len, "[");
    for (k = 0; k < n && at < len; k++)
        at += (size_t)snprintf(buf + at, len - at, "%s%s", k ? ", " : "", pt_py_repr(v[k], number, sizeof number));
    if (at < len)
        snprintf(buf + at, len - at, "]");
}

/* ------------------------------------------------------------------ declared bounds */

static int bound_problem(const char *name, const char *unit, double min, double max, double value, char *buf,
                         size_t len)
{
    char a[40], b[40];
    const int plain = strcmp(unit, "1") == 0;
    const char *space = plain ? "" : " ", *shown = plain ? "" : unit;
    if (!isfinite(value))
        return snprintf(buf, len, "%s = %s: must be finite", name, pt_py_repr(value, a, sizeof a)), 1;
    if (value < min)
        return snprintf(buf, len, "%s = %s%s%s: below its bound min = %s%s%s", name, pt_py_g(value, a, sizeof a),
                        space, shown, pt_py_g(min, b, sizeof b), space, shown), 1;
    if (value > max)
        return snprintf(buf, len, "%s = %s%s%s: above its bound max = %s%s%s", name, pt_py_g(value, a, sizeof a),
                        space, shown, pt_py_g(max, b, sizeof b), space, shown), 1;
    return 0;
}

int pt_input_problem(int k, double u, char *buf, size_t len)
{
    const pt_input_info *in = &powertrain_data.inputs[k];
    return bound_problem(in->name, in->unit, in->min, in->max, u, buf, len);
}

/* ------------------------------------------------------------------ parameters */

typedef struct {             /* the messages said so far, for ProjectSlave._build_checked's mention test */
    FmwInstance *fi;
    char *said;
    size_t used, size;
    int problems;
} Report;

static void report(Report *r, const char *message)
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

static int mentioned(const Report *r, const char *name)
{
    char probe[160];
    snprintf(probe, sizeof probe, "%s =", name);
    return r->said && strstr(r->said, probe) != NULL;
}

/* config._checked: number(rule), then the key's maximum; 1 if the value passed */
static int key_rule(Report *r, const pt_parameter_info *p, double v)
{
    char text[MESSAGE], number[40], bound[40];
    const char *rule = !isfinite(v) ? "must be finite"
                     : p->rule == PT_RULE_POSITIVE && !(v > 0.0) ? "must be > 0"
                     : p->rule == PT_RULE_NONNEGATIVE && !(v >= 0.0) ? "must be >= 0" : NULL;
    if (rule) {
        snprintf(text, sizeof text, "%s = %s: %s", p->name, pt_py_fmt(v, number, sizeof number), rule);
        report(r, text);
        return 0;
    }
    if (v > p->rule_max) {
        snprintf(text, sizeof text, "%s = %s: must be <= %s", p->name, pt_py_fmt(v, number, sizeof number),
                 pt_py_fmt(p->rule_max, bound, sizeof bound));
        report(r, text);
        return 0;
    }
    return 1;
}

/* config._battery's OCV table: number_list (> 0), each value's maximum, then not decreasing with SOC */
static void ocv_table(Report *r, const double *values)
{
    const pt_data_t *d = &powertrain_data;
    double ocv[PT_OCV_MAX];
    char text[MESSAGE], list[MESSAGE - 64], number[40];
    int k, ok = 1;
    for (k = 0; k < d->n_ocv; k++) {
        const pt_parameter_info *p = &d->parameters[d->ocv_parameters[k]];
        const double v = values[p->slot];
        ocv[k] = v;
        if (!isfinite(v) || !(v > 0.0)) {
            snprintf(text, sizeof text, "%s = %s: %s", p->name, pt_py_fmt(v, number, sizeof number),
                     isfinite(v) ? "must be > 0" : "must be finite");
            report(r, text);
            ok = 0;
        }
    }
    for (k = 0; ok && k < d->n_ocv; k++)          /* _checked with OCV_KEY, once number_list let all through */
        if (!key_rule(r, &d->parameters[d->ocv_parameters[k]], ocv[k]))
            ok = 0;
    if (!ok)
        return;
    for (k = 1; k < d->n_ocv; k++)
        if (ocv[k] - ocv[k - 1] < 0) {
            py_list(ocv, d->n_ocv, list, sizeof list);
            snprintf(text, sizeof text, "battery.ocv_V = %s: must not decrease with SOC", list);
            report(r, text);
            return;
        }
}

/* config._battery's rules over several keys (when every battery key passed its own) */
static void battery_rules(Report *r, const double *values)
{
    const double *b = values + PT_P_BATTERY, *soc = values + PT_P_HEADER;
    const double soc_min = b[9], soc_max = b[10], soc_initial = b[11], v_min = b[12], v_max = b[13], taper = b[16];
    const int n_ocv = (int)values[PT_P_N_OCV];
    char text[MESSAGE], list[MESSAGE - 64], x[40], y[40], z[40];
    if (!(soc_min < soc_max)) {
        snprintf(text, sizeof text, "battery.soc_min = %s: must be < battery.soc_max = %s",
                 pt_py_fmt(soc_min, x, sizeof x), pt_py_fmt(soc_max, y, sizeof y));
        report(r, text);
    }
    if (!(soc_min <= soc_initial && soc_initial <= soc_max)) {
        snprintf(text, sizeof text, "battery.soc_initial = %s: must lie in [soc_min, soc_max] = [%s, %s]",
                 pt_py_fmt(soc_initial, x, sizeof x), pt_py_fmt(soc_min, y, sizeof y), pt_py_fmt(soc_max, z, sizeof z));
        report(r, text);
    }
    if (!(taper <= soc_max)) {
        snprintf(text, sizeof text, "battery.soc_taper_start = %s: must be <= battery.soc_max",
                 pt_py_fmt(taper, x, sizeof x));
        report(r, text);
    }
    if (!(v_min < v_max)) {
        snprintf(text, sizeof text, "battery.V_cell_min_V = %s: must be < battery.V_cell_max_V",
                 pt_py_fmt(v_min, x, sizeof x));
        report(r, text);
    }
    if (soc[0] > soc_min || soc[n_ocv - 1] < soc_max) {
        py_list(soc, n_ocv, list, sizeof list);
        snprintf(text, sizeof text, "battery.ocv_soc = %s: must cover [soc_min, soc_max]", list);
        report(r, text);
    }
}

/* PowertrainSlave._build: "rtol must be in (0, 1) and atol > 0", with the values as str(float) */
static void integrator(Report *r, const double *values)
{
    const double rtol = values[powertrain_data.slot_rtol], atol = values[powertrain_data.slot_atol];
    char text[MESSAGE], a[40], b[40];
    if (!(0 < rtol && rtol < 1 && atol > 0)) {
        snprintf(text, sizeof text, "integrator.rtol = %s, integrator.atol = %s: rtol must be in (0, 1) and atol > 0",
                 pt_py_repr(rtol, a, sizeof a), pt_py_repr(atol, b, sizeof b));
        report(r, text);
    }
}

int pt_check_parameters(FmwInstance *fi, const double *values)
{
    const pt_data_t *d = &powertrain_data;
    Report r = {0, 0, 0, 0, 0};
    char text[MESSAGE];
    int k, battery_ok = 1;
    r.fi = fi;
    for (k = 0; k < d->n_checks; k++) {
        const int which = d->check_order[k];
        if (which == PT_CHECK_OCV) {
            ocv_table(&r, values);
        } else if (which == PT_CHECK_BATTERY) {
            if (battery_ok)              /* _battery returns before them when a battery key failed */
                battery_rules(&r, values);
        } else {
            const pt_parameter_info *p = &d->parameters[which];
            if (!key_rule(&r, p, values[p->slot]) && strncmp(p->name, "battery.", 8) == 0)
                battery_ok = 0;
        }
    }
    if (r.problems == 0)
        integrator(&r, values);
    for (k = 0; k < d->n_parameters; k++) {
        const pt_parameter_info *p = &d->parameters[k];
        if (bound_problem(p->name, p->unit, p->min, p->max, values[p->slot], text, sizeof text) &&
            !mentioned(&r, p->name))
            report(&r, text);
    }
    free(r.said);
    return r.problems;
}
