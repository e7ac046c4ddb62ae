/* Parameter and input rules of GNTVehicle with the Python backend's messages, word for word:
 *
 *   - the vehicle file's key rules (gnt_kit/config_files.py number: "key = value: must be > 0"), in
 *     vehicle_from_dict's order (gnt_fmu/config.py; the order is generated, gnt_vehicle_data.h), then the
 *     rules over several keys (config._check_geometry: static axle loads > 0, |initial beta| <= the
 *     jackknife limit; surfaces.lugre_overrides: mu_c <= mu_s);
 *   - the integrator settings (gnt_fmu/integration.py Tolerances), checked once the vehicle is valid;
 *   - the declared bounds (ProjectSlave._bound_problems) of every parameter no earlier message named;
 *   - inputs: finite and within their declared bounds.
 *
 * Numbers are printed as Python prints them (repr, fmt, format "g"), so a message reads the same from both
 * backends. */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "forces.h"
#include "gnt_vehicle.h"

#define MESSAGE 512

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
const char *gnt_py_repr(double v, char *buf, size_t len)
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
const char *gnt_py_fmt(double v, char *buf, size_t len)
{
    if (isfinite(v) && v == floor(v) && fabs(v) < 1e15)
        return snprintf(buf, len, "%.0f", v == 0.0 ? 0.0 : v), buf;
    return gnt_py_repr(v, buf, len);
}

/* format(v, "g") equals C's %g for finite values; Python prints nan and inf without a sign on nan */
const char *gnt_py_g(double v, char *buf, size_t len)
{
    if (!isfinite(v))
        return snprintf(buf, len, "%s", non_finite(v)), buf;
    snprintf(buf, len, "%g", v);
    return buf;
}

/* ------------------------------------------------------------------ declared bounds */

/* ProjectSlave._bound_problems for one value: "name = value: rule" into buf, 0 if within its bounds. */
static int bound_problem(const char *name, const char *unit, double min, double max, double value, char *buf,
                         size_t len)
{
    char a[40], b[40];
    const char *space = strcmp(unit, "1") == 0 ? "" : " ";
    const char *shown = strcmp(unit, "1") == 0 ? "" : unit;
    if (!isfinite(value))
        return snprintf(buf, len, "%s = %s: must be finite", name, gnt_py_repr(value, a, sizeof a)), 1;
    if (value < min)
        return snprintf(buf, len, "%s = %s%s%s: below its bound min = %s%s%s", name, gnt_py_g(value, a, sizeof a),
                        space, shown, gnt_py_g(min, b, sizeof b), space, shown), 1;
    if (value > max)
        return snprintf(buf, len, "%s = %s%s%s: above its bound max = %s%s%s", name, gnt_py_g(value, a, sizeof a),
                        space, shown, gnt_py_g(max, b, sizeof b), space, shown), 1;
    return 0;
}

int gnt_input_problem(int k, double u, char *buf, size_t len)
{
    const gnt_input_info *in = &gnt_vehicle_data.inputs[k];
    return bound_problem(in->name, in->unit, in->min, in->max, u, buf, len);
}

/* ------------------------------------------------------------------ parameters */

/* The messages said so far, for ProjectSlave._build_checked's "was this parameter named already". */
typedef struct {
    FmwInstance *fi;
    char *said;
    size_t used, size;
    int problems;
} Report;

static void report(Report *r, const char *message)
{
    size_t n = strlen(message);
    fmw_log(r->fi, fmi2Error, "parameter %s", message);
    r->problems++;
    if (r->used + n + 2 > r->size) {
        size_t size = 2 * (r->size + n + 2);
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
    char probe[128];
    snprintf(probe, sizeof probe, "%s =", name);
    return r->said && strstr(r->said, probe) != NULL;
}

/* gnt_kit.config_files.number: "finite", "> 0", ">= 0" */
static void key_rule(Report *r, const gnt_parameter_info *p, double v)
{
    char text[MESSAGE], number[40];
    const char *rule = !isfinite(v) ? "must be finite"
                     : p->rule == GNT_RULE_POSITIVE && !(v > 0.0) ? "must be > 0"
                     : p->rule == GNT_RULE_NONNEGATIVE && !(v >= 0.0) ? "must be >= 0" : NULL;
    if (p->rule == GNT_RULE_NONE || !rule)
        return;
    snprintf(text, sizeof text, "%s = %s: %s", p->name, gnt_py_fmt(v, number, sizeof number), rule);
    report(r, text);
}

/* gnt_fmu.surfaces.lugre_overrides: the sliding friction must not exceed the static friction */
static void lugre_order(Report *r, const double *values)
{
    const gnt_vehicle_data_t *d = &gnt_vehicle_data;
    double mu_s = values[d->slot_mu_s], mu_c = values[d->slot_mu_c];
    char text[MESSAGE], a[40], b[40];
    if (mu_c > mu_s) {
        snprintf(text, sizeof text, "terrain.lugre: mu_c = %s > mu_s = %s: the sliding friction must not exceed "
                 "the static friction", gnt_py_g(mu_c, a, sizeof a), gnt_py_g(mu_s, b, sizeof b));
        report(r, text);
    }
}

/* gnt_fmu.config._check_geometry: static axle loads per unit g (forces.static_axle_loads), then the
   initial joint angles against the jackknife limit */
static void geometry(Report *r, const double *values)
{
    const gnt_vehicle_data_t *d = &gnt_vehicle_data;
    const int n = d->n_segments;
    const double *seg = values + GNT_P_HEADER + GNT_LUGRE_N, *psi = values + d->slot_initial + 2;
    const double g = values[6], limit = values[14];            /* environment.g, model.jackknife_limit */
    double *work = (double *)malloc(6 * (size_t)n * sizeof(double));
    char text[MESSAGE];
    int i;
    if (!work) {
        report(r, "check: out of memory");
        return;
    }
    for (i = 0; i < n; i++) {                                  /* segment record: a b L Lh m I r m_w ... */
        const double *s = seg + (size_t)i * GNT_P_SEGMENT;
        work[i] = s[4];
        work[n + i] = s[7];
        work[2 * n + i] = s[0];
        work[3 * n + i] = s[2];
        work[4 * n + i] = s[3];
    }
    gnt_static_axle_loads(n, work, work + n, work + 2 * n, work + 3 * n, work + 4 * n, 1.0, work + 5 * n);
    for (i = 0; i < n; i++)
        if (!(work[5 * n + i] > 0.0)) {
            snprintf(text, sizeof text, "segment[%d]: static axle load = %.6g N: must be > 0 (the CoM offset a and "
                     "the hitch offsets Lh put the weight of segment %d on its hitch, so its axle would lift)", i,
                     work[5 * n + i] * g, i);
            report(r, text);
        }
    free(work);
    for (i = 1; i < n; i++) {
        const double beta = psi[i - 1] - psi[i];
        if (fabs(beta) > limit) {
            snprintf(text, sizeof text, "initial beta[%d] = %.6g rad: must satisfy |beta| <= model.jackknife_limit = "
                     "%.6g rad", i, beta, limit);
            report(r, text);
        }
    }
}

/* gnt_fmu.integration.Tolerances, as the slave words it ("integrator.rtol = 2.0: must be in (0, 1)") */
static void integrator(Report *r, const double *values)
{
    const gnt_vehicle_data_t *d = &gnt_vehicle_data;
    double rtol = values[d->slot_rtol], atol = values[d->slot_atol];
    char text[MESSAGE], a[40];
    int at = 0;
    text[0] = '\0';
    if (!(rtol > 0.0 && rtol < 1.0))
        at = snprintf(text, sizeof text, "integrator.rtol = %s: must be in (0, 1)", gnt_py_repr(rtol, a, sizeof a));
    if (!(atol > 0.0 && isfinite(atol)))
        snprintf(text + at, sizeof text - (size_t)at, "%sintegrator.atol = %s: must be finite and > 0",
                 at ? "; " : "", gnt_py_repr(atol, a, sizeof a));
    if (text[0])
        report(r, text);
}

static void declared_bounds(Report *r, const double *values)
{
    const gnt_vehicle_data_t *d = &gnt_vehicle_data;
    char text[MESSAGE];
    int k;
    for (k = 0; k < d->n_parameters; k++) {
        const gnt_parameter_info *p = &d->parameters[k];
        if (bound_problem(p->name, p->unit, p->min, p->max, values[p->slot], text, sizeof text) &&
            !mentioned(r, p->name))
            report(r, text);
    }
}

int gnt_check_parameters(FmwInstance *fi, const double *values)
{
    const gnt_vehicle_data_t *d = &gnt_vehicle_data;
    Report r = {0, 0, 0, 0, 0};
    int k;
    r.fi = fi;
    for (k = 0; k < d->n_checks; k++) {
        const int which = d->check_order[k];
        if (which == GNT_CHECK_LUGRE_ORDER)
            lugre_order(&r, values);
        else
            key_rule(&r, &d->parameters[which], values[d->parameters[which].slot]);
    }
    if (r.problems == 0)
        geometry(&r, values);
    if (r.problems == 0)
        integrator(&r, values);
    declared_bounds(&r, values);
    free(r.said);
    return r.problems;
}
