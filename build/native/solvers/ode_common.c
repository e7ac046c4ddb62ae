/* Shared pieces of the embedded ODE solvers; see ode_common.h. */
#include "ode_common.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

gnt_ode_options gnt_ode_default_options(void)
{
    gnt_ode_options o;
    memset(&o, 0, sizeof o);
    o.rtol = 1e-8;               /* gnt_fmu.integration.Tolerances */
    o.atol = 1e-9;
    o.atol_vec = NULL;
    o.max_step = INFINITY;
    o.first_step = 0.0;
    o.t_bound = INFINITY;
    o.max_rhs = 0;
    o.event_direction = NULL;
    o.event_xtol = 1e-12;        /* the Stepper's brentq xtol */
    o.autonomous = 0;
    o.dense_unchecked = 0;
    return o;
}

int gnt_ode_all_finite(size_t n, const double *x)
{
    size_t i;
    for (i = 0; i < n; ++i)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

double gnt_ode_min_step(double t)
{
    return 10.0 * fabs(nextafter(t, INFINITY) - t);
}

double gnt_ode_rms_scaled(size_t n, const double *x, const double *scale)
{
    double sum = 0.0;
    size_t i;
    if (n == 0)
        return 0.0;
    for (i = 0; i < n; ++i) {
        double v = x[i] / scale[i];
        sum += v * v;
    }
    return sqrt(sum) / sqrt((double)n);
}

const char *gnt_ode_status_name(int status)
{
    switch (status) {
    case GNT_ODE_OK: return "GNT_ODE_OK";
    case GNT_ODE_EVENT: return "GNT_ODE_EVENT";
    case GNT_ODE_ERR_ARGUMENT: return "GNT_ODE_ERR_ARGUMENT";
    case GNT_ODE_ERR_STEP_UNDERFLOW: return "GNT_ODE_ERR_STEP_UNDERFLOW";
    case GNT_ODE_ERR_TOO_MUCH_WORK: return "GNT_ODE_ERR_TOO_MUCH_WORK";
    case GNT_ODE_ERR_NONFINITE: return "GNT_ODE_ERR_NONFINITE";
    case GNT_ODE_ERR_RHS: return "GNT_ODE_ERR_RHS";
    case GNT_ODE_ERR_JACOBIAN: return "GNT_ODE_ERR_JACOBIAN";
    case GNT_ODE_ERR_SINGULAR: return "GNT_ODE_ERR_SINGULAR";
    case GNT_ODE_ERR_EVENT: return "GNT_ODE_ERR_EVENT";
    case GNT_ODE_ERR_MEMORY: return "GNT_ODE_ERR_MEMORY";
    case GNT_ODE_ERR_STATE: return "GNT_ODE_ERR_STATE";
    default: return "unknown status";
    }
}

int gnt_ode_check_options(const gnt_ode_options *opt, size_t n, int m, double t0, char *message)
{
    size_t i;
    if (opt == NULL) {
        snprintf(message, GNT_ODE_MESSAGE_SIZE, "options: NULL");
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (!(opt->rtol > 0.0 && opt->rtol < 1.0)) {
        snprintf(message, GNT_ODE_MESSAGE_SIZE, "rtol = %g: must be in (0, 1)", opt->rtol);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (opt->atol_vec != NULL) {
        for (i = 0; i < n; ++i)
            if (!(opt->atol_vec[i] > 0.0 && isfinite(opt->atol_vec[i]))) {
                snprintf(message, GNT_ODE_MESSAGE_SIZE, "atol[%zu] = %g: must be finite and > 0", i,
                         opt->atol_vec[i]);
                return GNT_ODE_ERR_ARGUMENT;
            }
    } else if (!(opt->atol > 0.0 && isfinite(opt->atol))) {
        snprintf(message, GNT_ODE_MESSAGE_SIZE, "atol = %g: must be finite and > 0", opt->atol);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (!(opt->max_step > 0.0)) {
        snprintf(message, GNT_ODE_MESSAGE_SIZE, "max_step = %g: must be > 0", opt->max_step);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (!(opt->first_step >= 0.0 && isfinite(opt->first_step))) {
        snprintf(message, GNT_ODE_MESSAGE_SIZE, "first_step = %g: must be finite and >= 0 (0: automatic)",
                 opt->first_step);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (!isfinite(t0)) {
        snprintf(message, GNT_ODE_MESSAGE_SIZE, "t0 = %g: must be finite", t0);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (!(opt->t_bound > t0) || isnan(opt->t_bound)) {
        snprintf(message, GNT_ODE_MESSAGE_SIZE, "t_bound = %.17g: must be > t0 = %.17g (forward integration only)",
                 opt->t_bound, t0);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (opt->max_rhs < 0) {
        snprintf(message, GNT_ODE_MESSAGE_SIZE, "max_rhs = %ld: must be >= 0 (0: no limit)", opt->max_rhs);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (m > 0) {
        if (!(opt->event_xtol > 0.0 && isfinite(opt->event_xtol))) {
            snprintf(message, GNT_ODE_MESSAGE_SIZE, "event_xtol = %g: must be finite and > 0", opt->event_xtol);
            return GNT_ODE_ERR_ARGUMENT;
        }
        if (opt->event_direction != NULL)
            for (i = 0; i < (size_t)m; ++i)
                if (opt->event_direction[i] < -1 || opt->event_direction[i] > 1) {
                    snprintf(message, GNT_ODE_MESSAGE_SIZE, "event_direction[%zu] = %d: must be -1, 0 or 1", i,
                             opt->event_direction[i]);
                    return GNT_ODE_ERR_ARGUMENT;
                }
    }
    return GNT_ODE_OK;
}

int gnt_ode_initial_step(gnt_ode_rhs_fn rhs, void *user, size_t n, double t0, const double *y0,
                         const double *f0, double t_bound, double max_step, int error_order, double rtol,
                         const double *atol, double *scale, double *y1, double *f1, double *h_out,
                         long *nfev, char *message)
{
    double interval = t_bound - t0, d0, d1, d2, h0, h1, h;
    size_t i;
    int rc;

    if (n == 0) {
        *h_out = INFINITY;
        return GNT_ODE_OK;
    }
    for (i = 0; i < n; ++i)
        scale[i] = atol[i] + fabs(y0[i]) * rtol;
    d0 = gnt_ode_rms_scaled(n, y0, scale);
    d1 = gnt_ode_rms_scaled(n, f0, scale);
    h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    if (h0 > interval)
        h0 = interval;
    for (i = 0; i < n; ++i)
        y1[i] = y0[i] + h0 * f0[i];
    ++*nfev;
    rc = rhs(user, t0 + h0, y1, f1);
    if (rc != 0 || !gnt_ode_all_finite(n, f1)) {
        /* the probe failed: fall back to the cautious first guess, the controller adapts it */
        *h_out = fmin(h0 * 1e-3 > 1e-6 ? h0 * 1e-3 : 1e-6, fmin(interval, max_step));
        if (rc < 0) {
            snprintf(message, GNT_ODE_MESSAGE_SIZE, "right-hand side failed (code %d) at t = %.17g "
                     "(initial step selection)", rc, t0 + h0);
            return GNT_ODE_ERR_RHS;
        }
        return GNT_ODE_OK;
    }
    for (i = 0; i < n; ++i)
        y1[i] = f1[i] - f0[i];
    d2 = gnt_ode_rms_scaled(n, y1, scale) / h0;
    if (d1 <= 1e-15 && d2 <= 1e-15)
        h1 = (h0 * 1e-3 > 1e-6) ? h0 * 1e-3 : 1e-6;
    else
        h1 = pow(0.01 / (d1 > d2 ? d1 : d2), 1.0 / (double)(error_order + 1));
    h = 100.0 * h0;
    if (h1 < h)
        h = h1;
    if (interval < h)
        h = interval;
    if (max_step < h)
        h = max_step;
    *h_out = h;
    return GNT_ODE_OK;
}

/* ------------------------------------------------------------------ events */

int gnt_ode_events_eval(gnt_ode_events *ev, void *user, double t, const double *y, double *g,
                        char *message)
{
    int rc, k;
    ++ev->n_evals;
    rc = ev->fn(user, t, y, g);
    if (rc != 0) {
        snprintf(message, GNT_ODE_MESSAGE_SIZE, "event function failed (code %d) at t = %.17g", rc, t);
        return GNT_ODE_ERR_EVENT;
    }
    for (k = 0; k < ev->m; ++k)
        if (!isfinite(g[k])) {
            snprintf(message, GNT_ODE_MESSAGE_SIZE, "event function %d is not finite (%g) at t = %.17g", k,
                     g[k], t);
            return GNT_ODE_ERR_EVENT;
        }
    return GNT_ODE_OK;
}

/* A crossing of g from lo to hi in the allowed direction. A start exactly on zero is no crossing (the
 * root there was handled); an end exactly on zero is (the next scan then starts from zero). */
static int crossing(double lo, double hi, int direction)
{
    int up = lo < 0.0 && hi >= 0.0, down = lo > 0.0 && hi <= 0.0;
    return (direction > 0) ? up : (direction < 0) ? down : (up || down);
}

/* g_k on the dense output at t. */
static int event_at(gnt_ode_events *ev, void *user, gnt_ode_interp_fn interp, void *solver, int k, double t,
                    double *value, char *message)
{
    int rc = interp(solver, t, ev->y_try);
    if (rc != GNT_ODE_OK)
        return rc;
    rc = gnt_ode_events_eval(ev, user, t, ev->y_try, ev->g_try, message);
    if (rc != GNT_ODE_OK)
        return rc;
    *value = ev->g_try[k];
    return GNT_ODE_OK;
}

static int same_sign(double a, double b)
{
    return (a > 0.0 && b > 0.0) || (a < 0.0 && b < 0.0);
}

/* Brent's method (R. P. Brent, Algorithms for Minimization without Derivatives, 1973, ch. 4) for
 * g_k on [a, b], with g_k(a) = fa and g_k(b) = fb of opposite signs (fb may be 0). Returns in *root the
 * end of the final bracket on the side of b's sign (after the crossing), the bracket being narrower
 * than xtol + 4 eps |root|. fb != 0 (a root at b needs no search). */
static int brent(gnt_ode_events *ev, void *user, gnt_ode_interp_fn interp, void *solver, int k, double a,
                 double fa, double b, double fb, double *root, char *message)
{
    const double post = fb;  /* the sign after the crossing (0 counts as after) */
    double c = a, fc = fa, d = b - a, e = d;
    int iter, rc;

    for (iter = 0; iter < 200; ++iter) {
        double tol1, xm;
        if (fabs(fc) < fabs(fb)) {      /* b is the best guess so far */
            a = b; b = c; c = a;
            fa = fb; fb = fc; fc = fa;
        }
        tol1 = 2.0 * DBL_EPSILON * fabs(b) + 0.5 * ev->xtol;
        xm = 0.5 * (c - b);
        if (fabs(xm) <= tol1 || fb == 0.0)
            break;
        if (fabs(e) >= tol1 && fabs(fa) > fabs(fb)) {
            double s = fb / fa, p, q, r;
            if (a == c) {               /* secant */
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {                    /* inverse quadratic interpolation */
                q = fa / fc;
                r = fb / fc;
                p = s * (2.0 * xm * q * (q - r) - (b - a) * (r - 1.0));
                q = (q - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if (p > 0.0)
                q = -q;
            else
                p = -p;
            if (2.0 * p < fmin(3.0 * xm * q - fabs(tol1 * q), fabs(e * q))) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += (fabs(d) > tol1) ? d : (xm > 0.0 ? tol1 : -tol1);
        rc = event_at(ev, user, interp, solver, k, b, &fb, message);
        if (rc != GNT_ODE_OK)
            return rc;
        if (same_sign(fb, fc)) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
    }
    /* b and c bracket the root (fb, fc of opposite signs, or fb == 0): take the side after it */
    *root = (fb == 0.0 || same_sign(fb, post)) ? b : c;
    return GNT_ODE_OK;
}

int gnt_ode_events_scan(gnt_ode_events *ev, void *user, double t_hi, gnt_ode_interp_fn interp,
                        void *solver, char *message)
{
    int k, rc, best = -1;
    double t_best = INFINITY;

    ev->pending = 0;
    for (k = 0; k < ev->m; ++k) {
        double root;
        if (!crossing(ev->g_lo[k], ev->g_hi[k], ev->direction[k]))
            continue;
        if (ev->g_hi[k] == 0.0 && t_hi > ev->t_lo) {
            root = t_hi;                /* lands exactly on the root: no search needed */
        } else {
            rc = brent(ev, user, interp, solver, k, ev->t_lo, ev->g_lo[k], t_hi, ev->g_hi[k], &root, message);
            if (rc != GNT_ODE_OK)
                return rc;
        }
        if (root < t_best) {
            t_best = root;
            best = k;
        }
    }
    if (best >= 0) {
        ev->pending = 1;
        ev->pending_index = best;
        ev->pending_t = t_best;
    }
    return GNT_ODE_OK;
}

int gnt_ode_events_consume(gnt_ode_events *ev, void *user, gnt_ode_interp_fn interp, void *solver,
                           double t_hi, double *y_event, char *message)
{
    int rc = interp(solver, ev->pending_t, y_event);
    if (rc != GNT_ODE_OK)
        return rc;
    /* resume the scan just after the event: its function now has the sign after the crossing */
    rc = gnt_ode_events_eval(ev, user, ev->pending_t, y_event, ev->g_lo, message);
    if (rc != GNT_ODE_OK)
        return rc;
    ev->t_lo = ev->pending_t;
    ev->pending = 0;
    if (ev->t_lo < t_hi)
        return gnt_ode_events_scan(ev, user, t_hi, interp, solver, message);
    return GNT_ODE_OK;
}

/* ------------------------------------------------------------------ state (de)serialisation */

void gnt_ode_put(gnt_ode_writer *w, const void *data, size_t bytes)
{
    if (w->p != NULL && w->pos + bytes <= w->size)
        memcpy(w->p + w->pos, data, bytes);
    w->pos += bytes;
}

void gnt_ode_get(gnt_ode_reader *r, void *data, size_t bytes)
{
    if (r->pos + bytes > r->size) {
        r->short_read = 1;
        return;
    }
    memcpy(data, r->p + r->pos, bytes);
    r->pos += bytes;
}
