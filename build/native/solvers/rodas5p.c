/* Rodas5P (Steinebach 2023), a Rosenbrock-Wanner method of order 5(4) for stiff problems; see rodas5p.h. */
#include "rodas5p.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NS 8                 /* stages */
#define NW 3                 /* dense output combinations */

/* ------------------------------------------------------------------ coefficients
 * G. Steinebach, BIT 63, 27 (2023), in the form of Hairer & Wanner II, IV.7 (a_ij, C_ij, c_i, d_i,
 * gamma) with the dense output H of OrdinaryDiffEq.jl's Rodas5PTableau. Rows 6 and 7 of a are not used
 * (U_7 = U_6 + k_6, U_8 = U_7 + k_7: the method is stiffly accurate). */
static const double GAMMA = 0.21193756319429014;
static const double CC[NS] = {0.0, 0.6358126895828704, 0.4095798393397535, 0.9769306725060716,
                              0.4288403609558664, 1.0, 1.0, 1.0};
static const double DD[NS] = {0.21193756319429014, -0.42387512638858027, -0.3384627126235924,
                              1.8046452872882734, 2.325825639765069, 0.0, 0.0, 0.0};
static const double AA[NS][NS] = {
    {0},
    {3.0},
    {2.849394379747939, 0.45842242204463923},
    {-6.954028509809101, 2.489845061869568, -10.358996098473584},
    {2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641},
    {-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256, 0.030198172008377946},
    {0},
    {0}};
static const double CM[NS][NS] = {
    {0},
    {-14.155112264123755},
    {-17.97296035885952, -2.859693295451294},
    {147.12150275711716, -1.41221402718213, 71.68940251302358},
    {165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306},
    {24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125, -0.6610691825249471},
    {30.91273214028599, -3.1208243349937974, 77.79954646070892, 34.28646028294783, -19.097331116725623,
     -28.087943162872662},
    {37.80277123390563, -3.2571969029072276, 112.26918849496327, 66.9347231244047, -40.06618937091002,
     -54.66780262877968, -9.48861652309627}};
static const double HH[NW][NS] = {
    {25.948786856663858, -2.5579724845846235, 10.433815404888879, -2.3679251022685204, 0.524948541321073,
     1.1241088310450404, 0.4272876194431874, -0.17202221070155493},
    {-9.91568850695171, -0.9689944594115154, 3.0438037242978453, -24.495224566215796, 20.176138334709044,
     15.98066361424651, -6.789040303419874, -6.710236069923372},
    {11.419903575922262, 2.8879645146136994, 72.92137995996029, 80.12511834622643, -52.072871366152654,
     -59.78993625266729, -0.15582684282751913, 4.883087185713722}};

/* Step size control (Hairer's RODAS): h_new = h / fac, fac = err^(1/5) / SAFE limited to [FAC_MIN, FAC_MAX]. */
#define SAFE 0.9
#define FAC_MAX 5.0          /* at most a fifth of the step */
#define FAC_MIN (1.0 / 6.0)  /* at most six times the step */
#define EXPONENT 0.2         /* 1 / (order of the error estimate 4 + 1) */
#define ERROR_ORDER 4
#define FAC_REJECT_FIRST 0.1
#define MAX_SINGULAR 5
#define NONFINITE_FACTOR 0.2 /* a step with non-finite values is cut to this fraction */


enum { ST_NONE = 0, ST_READY = 1, ST_BROKEN = 2 };

typedef struct rodas_scalars {
    int status;
    int stepped;             /* a step was accepted since the (re)start */
    int f_valid;             /* f holds f(t, y) */
    int jac_valid;           /* J (and dT) hold the Jacobian at (t, y) */
    int autonomous;
    int dense_control;       /* include the dense output's error estimate */
    double t, t_old, h_abs;
    double h_acc, err_acc;   /* Gustafsson: the last accepted step and its error */
    long n_acc_since_start;
    double t_out;
    double rtol, max_step, t_bound, xtol;
    long max_rhs;
    long nfev, n_accepted, n_rejected, n_jac, n_lu;
    long event_index;
    double event_t;
    double ev_t_lo, ev_pending_t;
    int ev_pending, ev_pending_index;
    long ev_n_evals;
} rodas_scalars;

struct gnt_rodas5p {
    size_t n;
    int m;
    gnt_ode_rhs_fn rhs;
    gnt_ode_jac_fn jac;
    gnt_ode_event_fn event;
    void *user;
    rodas_scalars v;
    gnt_ode_events ev;
    double *y, *y_old, *f, *y_new, *U, *du, *r, *scale, *atol, *y_out, *dT, *ytmp;
    double *K;               /* NS x n stages */
    double *W;               /* NW x n dense output */
    double *J;               /* n x n Jacobian (row-major) */
    double *E;               /* n x n iteration matrix, LU in place */
    double *block;
    size_t block_len;
    size_t g_offset;         /* where g_lo / g_hi start in block */
    int *piv;                /* n */
    int *direction;          /* m */
    char message[GNT_ODE_MESSAGE_SIZE];
};

void gnt_rodas5p_coefficients(double *gamma, double *c, double *d, double *a, double *C, double *H)
{
    int i, j;
    if (gamma != NULL)
        *gamma = GAMMA;
    for (i = 0; i < NS; ++i) {
        if (c != NULL)
            c[i] = CC[i];
        if (d != NULL)
            d[i] = DD[i];
        for (j = 0; j < NS; ++j) {
            if (a != NULL)
                a[i * NS + j] = AA[i][j];
            if (C != NULL)
                C[i * NS + j] = CM[i][j];
        }
    }
    if (H != NULL)
        for (i = 0; i < NW; ++i)
            for (j = 0; j < NS; ++j)
                H[i * NS + j] = HH[i][j];
}

int gnt_rodas5p_create(size_t n, int m, gnt_rodas5p **out)
{
    gnt_rodas5p *s;
    size_t len, mm;
    double *p;
    if (out == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    *out = NULL;
    if (n < 1 || n > 4096 || m < 0 || m > (1 << 20))
        return GNT_ODE_ERR_ARGUMENT;
    mm = (size_t)m;
    s = (gnt_rodas5p *)calloc(1, sizeof *s);
    if (s == NULL)
        return GNT_ODE_ERR_MEMORY;
    len = 13 * n + NS * n + NW * n + 2 * n * n + 3 * mm;
    s->block = (double *)calloc(len, sizeof(double));
    s->piv = (int *)calloc(n, sizeof(int));
    s->direction = (int *)calloc(mm > 0 ? mm : 1, sizeof(int));
    if (s->block == NULL || s->piv == NULL || s->direction == NULL) {
        free(s->block);
        free(s->piv);
        free(s->direction);
        free(s);
        return GNT_ODE_ERR_MEMORY;
    }
    s->block_len = len;
    s->n = n;
    s->m = m;
    p = s->block;
    s->y = p; p += n;
    s->y_old = p; p += n;
    s->f = p; p += n;
    s->y_new = p; p += n;
    s->U = p; p += n;
    s->du = p; p += n;
    s->r = p; p += n;
    s->scale = p; p += n;
    s->atol = p; p += n;
    s->y_out = p; p += n;
    s->dT = p; p += n;
    s->ytmp = p; p += n;
    s->ev.y_try = p; p += n;
    s->K = p; p += NS * n;
    s->W = p; p += NW * n;
    s->J = p; p += n * n;
    s->E = p; p += n * n;
    s->g_offset = (size_t)(p - s->block);
    s->ev.g_lo = p; p += mm;
    s->ev.g_hi = p; p += mm;
    s->ev.g_try = p;
    s->ev.m = m;
    s->ev.direction = s->direction;
    s->v.status = ST_NONE;
    s->v.event_index = -1;
    s->v.event_t = NAN;
    *out = s;
    return GNT_ODE_OK;
}

void gnt_rodas5p_free(gnt_rodas5p *s)
{
    if (s == NULL)
        return;
    free(s->block);
    free(s->piv);
    free(s->direction);
    free(s);
}

const char *gnt_rodas5p_message(const gnt_rodas5p *s)
{
    return s != NULL ? s->message : "solver: NULL";
}

static int call_rhs(gnt_rodas5p *s, double t, const double *y, double *dydt)
{
    ++s->v.nfev;
    return s->rhs(s->user, t, y, dydt);
}

int gnt_rodas5p_init(gnt_rodas5p *s, gnt_ode_rhs_fn rhs, gnt_ode_jac_fn jac, gnt_ode_event_fn events,
                     void *user, const gnt_ode_options *opt, double t0, const double *y0)
{
    size_t i;
    int rc;
    if (s == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    s->message[0] = '\0';
    s->v.status = ST_NONE;
    if (rhs == NULL || y0 == NULL || (s->m > 0 && events == NULL)) {
        snprintf(s->message, sizeof s->message, "init: rhs, y0 and (with events) the event function are required");
        return GNT_ODE_ERR_ARGUMENT;
    }
    rc = gnt_ode_check_options(opt, s->n, s->m, t0, s->message);
    if (rc != GNT_ODE_OK)
        return rc;
    s->rhs = rhs;
    s->jac = jac;
    s->event = events;
    s->user = user;
    s->v.rtol = opt->rtol < 100.0 * DBL_EPSILON ? 100.0 * DBL_EPSILON : opt->rtol;
    s->v.max_step = opt->max_step;
    s->v.t_bound = opt->t_bound;
    s->v.max_rhs = opt->max_rhs;
    s->v.xtol = opt->event_xtol;
    s->v.autonomous = opt->autonomous != 0;
    s->v.dense_control = opt->dense_unchecked == 0;
    for (i = 0; i < s->n; ++i)
        s->atol[i] = opt->atol_vec != NULL ? opt->atol_vec[i] : opt->atol;
    for (i = 0; i < (size_t)s->m; ++i)
        s->direction[i] = opt->event_direction != NULL ? opt->event_direction[i] : 0;
    s->ev.fn = events;
    s->ev.xtol = opt->event_xtol;
    s->ev.n_evals = 0;
    s->v.nfev = s->v.n_accepted = s->v.n_rejected = s->v.n_jac = s->v.n_lu = 0;
    s->v.status = ST_BROKEN;
    return gnt_rodas5p_restart(s, t0, y0, opt->first_step);
}

int gnt_rodas5p_restart(gnt_rodas5p *s, double t, const double *y, double h_hint)
{
    size_t n;
    int rc;
    if (s == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    if (s->v.status == ST_NONE) {
        snprintf(s->message, sizeof s->message, "restart: the solver was never initialised");
        return GNT_ODE_ERR_STATE;
    }
    n = s->n;
    s->v.status = ST_BROKEN;
    if (y == NULL || !isfinite(t) || !(t < s->v.t_bound) || !(h_hint >= 0.0) || !isfinite(h_hint)) {
        snprintf(s->message, sizeof s->message, "restart: need finite t < t_bound = %.17g and h_hint >= 0 "
                 "(t = %.17g, h_hint = %g)", s->v.t_bound, t, h_hint);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (!gnt_ode_all_finite(n, y)) {
        snprintf(s->message, sizeof s->message, "restart: the state at t = %.17g is not finite", t);
        return GNT_ODE_ERR_NONFINITE;
    }
    memcpy(s->y, y, n * sizeof(double));
    memcpy(s->y_out, y, n * sizeof(double));
    rc = call_rhs(s, t, s->y, s->f);
    if (rc != 0) {
        snprintf(s->message, sizeof s->message, "right-hand side failed (code %d) at the start t = %.17g", rc, t);
        return GNT_ODE_ERR_RHS;
    }
    if (!gnt_ode_all_finite(n, s->f)) {
        snprintf(s->message, sizeof s->message, "right-hand side not finite at the start t = %.17g", t);
        return GNT_ODE_ERR_NONFINITE;
    }
    s->v.f_valid = 1;
    s->v.jac_valid = 0;
    if (h_hint > 0.0) {
        double h = h_hint;
        if (h > s->v.max_step)
            h = s->v.max_step;
        if (h > s->v.t_bound - t)
            h = s->v.t_bound - t;
        s->v.h_abs = h;
    } else {
        rc = gnt_ode_initial_step(s->rhs, s->user, n, t, s->y, s->f, s->v.t_bound, s->v.max_step, ERROR_ORDER,
                                  s->v.rtol, s->atol, s->scale, s->y_new, s->du, &s->v.h_abs, &s->v.nfev,
                                  s->message);
        if (rc != GNT_ODE_OK)
            return rc;
    }
    s->v.t = s->v.t_old = s->v.t_out = t;
    s->v.stepped = 0;
    s->v.n_acc_since_start = 0;
    s->v.h_acc = 0.0;
    s->v.err_acc = 1e-2;
    s->v.event_index = -1;
    s->v.event_t = NAN;
    if (s->m > 0) {
        s->ev.t_lo = t;
        s->ev.pending = 0;
        rc = gnt_ode_events_eval(&s->ev, s->user, t, s->y, s->ev.g_hi, s->message);
        if (rc != GNT_ODE_OK)
            return rc;
        memcpy(s->ev.g_lo, s->ev.g_hi, (size_t)s->m * sizeof(double));
    }
    s->v.status = ST_READY;
    s->message[0] = '\0';
    return GNT_ODE_OK;
}

void gnt_rodas5p_set_max_rhs(gnt_rodas5p *s, long max_rhs)
{
    if (s != NULL && max_rhs >= 0)
        s->v.max_rhs = max_rhs;
}

/* ------------------------------------------------------------------ linear algebra */

/* LU with partial pivoting of the n x n row-major matrix a, in place. 0, or 1 if singular. */
static int lu_factor(size_t n, double *a, int *piv)
{
    size_t i, j, k;
    for (k = 0; k < n; ++k) {
        size_t p = k;
        double big = fabs(a[k * n + k]), pivot;
        for (i = k + 1; i < n; ++i)
            if (fabs(a[i * n + k]) > big) {
                big = fabs(a[i * n + k]);
                p = i;
            }
        piv[k] = (int)p;
        if (!(big > 0.0) || !isfinite(big))
            return 1;
        if (p != k)
            for (j = 0; j < n; ++j) {
                double tmp = a[k * n + j];
                a[k * n + j] = a[p * n + j];
                a[p * n + j] = tmp;
            }
        pivot = a[k * n + k];
        for (i = k + 1; i < n; ++i) {
            double l = a[i * n + k] / pivot;
            a[i * n + k] = l;
            if (l != 0.0)
                for (j = k + 1; j < n; ++j)
                    a[i * n + j] -= l * a[k * n + j];
        }
    }
    return 0;
}

/* Solve (LU) x = b in place. */
static void lu_solve(size_t n, const double *lu, const int *piv, double *b)
{
    size_t i, j, k;
    for (k = 0; k < n; ++k) {
        size_t p = (size_t)piv[k];
        if (p != k) {
            double tmp = b[k];
            b[k] = b[p];
            b[p] = tmp;
        }
    }
    for (i = 1; i < n; ++i) {
        double acc = b[i];
        for (j = 0; j < i; ++j)
            acc -= lu[i * n + j] * b[j];
        b[i] = acc;
    }
    for (i = n; i-- > 0;) {
        double acc = b[i];
        for (j = i + 1; j < n; ++j)
            acc -= lu[i * n + j] * b[j];
        b[i] = acc / lu[i * n + i];
    }
}

/* ------------------------------------------------------------------ Jacobian */

/* f(t, y + delta e_j) or f(t + delta, y) (j < 0) into du, for a difference quotient: forward, or backward
 * if the forward point cannot be evaluated (a positive code or non-finite values: beyond a limit of the
 * model, at a time it cannot go past). Returns 0 and the signed increment actually used, or the code. */
static int probe(gnt_rodas5p *s, long j, double base, double *delta_out)
{
    size_t n = s->n;
    double delta = sqrt(DBL_EPSILON * fmax(1e-5, fabs(base)));
    int rc = 0, side;
    for (side = 0; side < 2; ++side) {
        double moved = side == 0 ? base + delta : base - delta;
        double used = moved - base;
        if (j >= 0) {
            s->ytmp[j] = moved;
            rc = call_rhs(s, s->v.t, s->ytmp, s->du);
            s->ytmp[j] = base;
        } else {
            rc = call_rhs(s, moved, s->y, s->du);
        }
        if (rc < 0)
            return rc;
        if (rc == 0 && gnt_ode_all_finite(n, s->du)) {
            *delta_out = used;
            return 0;
        }
    }
    return rc != 0 ? rc : 1;
}

/* J = df/dy at (t, y) (analytic, or differences with Hairer's increments sqrt(eps max(1e-5, |y_j|))) and
 * dT = df/dt (a difference, or 0 if autonomous). */
static int jacobian(gnt_rodas5p *s)
{
    size_t n = s->n, i, j;
    double t = s->v.t, delta;
    int rc;
    ++s->v.n_jac;
    if (s->jac != NULL) {
        rc = s->jac(s->user, t, s->y, s->J);
        if (rc != 0) {
            snprintf(s->message, sizeof s->message, "Jacobian failed (code %d) at t = %.17g", rc, t);
            return GNT_ODE_ERR_JACOBIAN;
        }
    } else {
        memcpy(s->ytmp, s->y, n * sizeof(double));
        for (j = 0; j < n; ++j) {
            rc = probe(s, (long)j, s->y[j], &delta);
            if (rc != 0) {
                snprintf(s->message, sizeof s->message, "right-hand side %s (code %d) in the difference Jacobian "
                         "at t = %.17g (column %zu, both sides)", rc < 0 ? "failed" : "not evaluable", rc, t, j);
                return rc < 0 ? GNT_ODE_ERR_RHS : GNT_ODE_ERR_JACOBIAN;
            }
            for (i = 0; i < n; ++i)
                s->J[i * n + j] = (s->du[i] - s->f[i]) / delta;
        }
    }
    if (!gnt_ode_all_finite(n * n, s->J)) {
        snprintf(s->message, sizeof s->message, "the Jacobian is not finite at t = %.17g", t);
        return GNT_ODE_ERR_JACOBIAN;
    }
    if (s->v.autonomous) {
        for (i = 0; i < n; ++i)
            s->dT[i] = 0.0;
    } else {
        rc = probe(s, -1, t, &delta);
        if (rc != 0) {
            snprintf(s->message, sizeof s->message, "right-hand side %s (code %d) in the df/dt difference at "
                     "t = %.17g (both sides)", rc < 0 ? "failed" : "not evaluable", rc, t);
            return rc < 0 ? GNT_ODE_ERR_RHS : GNT_ODE_ERR_JACOBIAN;
        }
        for (i = 0; i < n; ++i)
            s->dT[i] = (s->du[i] - s->f[i]) / delta;
    }
    return GNT_ODE_OK;
}

/* ------------------------------------------------------------------ one step */

/* The stages of a step of size h from (t, y) with the factorised E. Returns 0, or the rhs code. */
static int stages(gnt_rodas5p *s, double t, double h)
{
    size_t n = s->n, i;
    int st, j, rc;
    const double inv_h = 1.0 / h;
    for (st = 0; st < NS; ++st) {
        double *k = s->K + (size_t)st * n;
        const double *fst;
        if (st == 0) {
            fst = s->f;
        } else {
            if (st <= 5) {
                for (i = 0; i < n; ++i) {
                    double acc = s->y[i];
                    for (j = 0; j < st; ++j)
                        acc += AA[st][j] * s->K[(size_t)j * n + i];
                    s->U[i] = acc;
                }
            } else {
                const double *kprev = s->K + (size_t)(st - 1) * n;
                for (i = 0; i < n; ++i)
                    s->U[i] += kprev[i];
            }
            rc = call_rhs(s, st <= 4 ? t + CC[st] * h : t + h, s->U, s->du);
            if (rc != 0)
                return rc;
            fst = s->du;
        }
        for (i = 0; i < n; ++i) {
            double acc = 0.0;
            for (j = 0; j < st; ++j)
                acc += CM[st][j] * s->K[(size_t)j * n + i];
            k[i] = fst[i] + acc * inv_h + (st <= 4 ? h * DD[st] * s->dT[i] : 0.0);
        }
        lu_solve(n, s->E, s->piv, k);
    }
    for (i = 0; i < n; ++i)
        s->y_new[i] = s->U[i] + s->K[(size_t)(NS - 1) * n + i];
    return 0;
}

/* The dense output's combinations of the stages, w_r = sum_i H_ri k_i. */
static void dense_combinations(gnt_rodas5p *s)
{
    size_t n = s->n, i;
    int r, st;
    for (r = 0; r < NW; ++r)
        for (i = 0; i < n; ++i) {
            double acc = 0.0;
            for (st = 0; st < NS; ++st)
                acc += HH[r][st] * s->K[(size_t)st * n + i];
            s->W[(size_t)r * n + i] = acc;
        }
}

/* The error of the dense output, estimated at the step's middle: the residual r = p'(t + h/2) -
 * f(t + h/2, p(t + h/2)) of the interpolant p, filtered by the step's matrix, e = E^-1 r (about h gamma r
 * in non-stiff components, r / |lambda| = the distance to the slow manifold in stiff ones), in the
 * norm of the step's error. One evaluation of f and one solve. Returns 0, or the rhs code. */
static int dense_error(gnt_rodas5p *s, double t, double h, double *err)
{
    size_t n = s->n, i;
    const double *w1 = s->W, *w2 = s->W + n, *w3 = s->W + 2 * n;
    int rc;
    for (i = 0; i < n; ++i)      /* p(1/2) = (y + y_new + (w1 + (w2 + w3 / 2) / 2) / 2) / 2 */
        s->U[i] = 0.5 * (s->y[i] + s->y_new[i] + 0.5 * (w1[i] + 0.5 * (w2[i] + 0.5 * w3[i])));
    rc = call_rhs(s, t + 0.5 * h, s->U, s->du);
    if (rc != 0)
        return rc;
    if (!gnt_ode_all_finite(n, s->du))
        return 1;
    for (i = 0; i < n; ++i)      /* h p'(1/2) = y_new - y + (w2 + w3) / 4 */
        s->r[i] = (s->y_new[i] - s->y[i] + 0.25 * (w2[i] + w3[i])) / h - s->du[i];
    lu_solve(n, s->E, s->piv, s->r);
    *err = gnt_ode_rms_scaled(n, s->r, s->scale);
    return 0;
}

static int rodas_step(gnt_rodas5p *s)
{
    size_t n = s->n, i;
    double t = s->v.t, min_step = gnt_ode_min_step(t), h_abs, h, t_new, err;
    int rejected = 0, last_nonfinite = 0, n_singular = 0, rc;

    if (!s->v.f_valid) {
        rc = call_rhs(s, t, s->y, s->f);
        if (rc != 0 || !gnt_ode_all_finite(n, s->f)) {
            snprintf(s->message, sizeof s->message, "right-hand side %s (code %d) at the accepted point t = %.17g",
                     rc != 0 ? "failed" : "not finite", rc, t);
            return rc != 0 ? GNT_ODE_ERR_RHS : GNT_ODE_ERR_NONFINITE;
        }
        s->v.f_valid = 1;
    }
    if (!s->v.jac_valid) {
        rc = jacobian(s);
        if (rc != GNT_ODE_OK)
            return rc;
        s->v.jac_valid = 1;
    }
    h_abs = s->v.h_abs;
    if (h_abs > s->v.max_step)
        h_abs = s->v.max_step;
    else if (h_abs < min_step)
        h_abs = min_step;
    for (;;) {
        double fac, inv_gh;
        if (h_abs < min_step) {
            if (last_nonfinite) {
                snprintf(s->message, sizeof s->message, "non-finite values (inf/nan) at t = %.17g: the step "
                         "size fell to %g without curing them", t, h_abs);
                return GNT_ODE_ERR_NONFINITE;
            }
            snprintf(s->message, sizeof s->message, "step size underflow at t = %.17g: h = %g is below "
                     "10 ulp of t (%g)", t, h_abs, min_step);
            return GNT_ODE_ERR_STEP_UNDERFLOW;
        }
        h = h_abs;
        t_new = t + h;
        if (t_new > s->v.t_bound)
            t_new = s->v.t_bound;
        h = t_new - t;
        h_abs = h;
        inv_gh = 1.0 / (GAMMA * h);
        for (i = 0; i < n * n; ++i)
            s->E[i] = -s->J[i];
        for (i = 0; i < n; ++i)
            s->E[i * n + i] += inv_gh;
        ++s->v.n_lu;
        if (lu_factor(n, s->E, s->piv) != 0) {
            if (++n_singular > MAX_SINGULAR) {
                snprintf(s->message, sizeof s->message, "the matrix I/(gamma h) - J is singular at t = %.17g "
                         "(%d times, h = %g)", t, n_singular, h);
                return GNT_ODE_ERR_SINGULAR;
            }
            h_abs *= 0.5;
            rejected = 1;
            ++s->v.n_rejected;
            continue;
        }
        rc = stages(s, t, h);
        if (rc < 0) {
            snprintf(s->message, sizeof s->message, "right-hand side failed (code %d) in the step from "
                     "t = %.17g (h = %g)", rc, t, h);
            return GNT_ODE_ERR_RHS;
        }
        if (rc > 0) {
            err = NAN;
        } else {
            const double *e = s->K + (size_t)(NS - 1) * n;
            for (i = 0; i < n; ++i)
                s->scale[i] = s->atol[i] + fmax(fabs(s->y[i]), fabs(s->y_new[i])) * s->v.rtol;
            err = gnt_ode_rms_scaled(n, e, s->scale);
            dense_combinations(s);
            if (s->v.dense_control && err <= 1.0) {
                double err_dense;
                rc = dense_error(s, t, h, &err_dense);
                if (rc < 0) {
                    snprintf(s->message, sizeof s->message, "right-hand side failed (code %d) at the middle of "
                             "the step from t = %.17g (h = %g)", rc, t, h);
                    return GNT_ODE_ERR_RHS;
                }
                if (rc > 0 || !(err_dense <= err))
                    err = rc > 0 ? NAN : err_dense;
            }
        }
        if (!isfinite(err) || !gnt_ode_all_finite(n, s->y_new)) {
            h_abs *= NONFINITE_FACTOR;
            rejected = 1;
            last_nonfinite = 1;
            ++s->v.n_rejected;
            continue;
        }
        last_nonfinite = 0;
        fac = pow(err, EXPONENT) / SAFE;
        fac = fmax(FAC_MIN, fmin(FAC_MAX, fac));
        if (err <= 1.0) {
            double h_new;
            if (s->v.n_acc_since_start > 0) {
                /* Gustafsson's predictive controller */
                double facgus = (s->v.h_acc / h) * pow(err * err / s->v.err_acc, EXPONENT) / SAFE;
                facgus = fmax(FAC_MIN, fmin(FAC_MAX, facgus));
                fac = fmax(fac, facgus);
            }
            h_new = h / fac;
            s->v.h_acc = h;
            s->v.err_acc = fmax(1e-2, err);
            if (rejected && h_new > h)
                h_new = h;
            h_abs = h_new;
            break;
        }
        rejected = 1;
        ++s->v.n_rejected;
        h_abs = (s->v.n_acc_since_start == 0 && !s->v.stepped) ? h * FAC_REJECT_FIRST : h / fac;
    }
    memcpy(s->y_old, s->y, n * sizeof(double));
    memcpy(s->y, s->y_new, n * sizeof(double));
    s->v.t_old = t;
    s->v.t = t_new;
    s->v.h_abs = h_abs;
    s->v.stepped = 1;
    s->v.f_valid = 0;
    s->v.jac_valid = 0;
    ++s->v.n_acc_since_start;
    ++s->v.n_accepted;
    return GNT_ODE_OK;
}

/* The dense output of the last step at t. */
static int interp(void *solver, double t, double *y)
{
    gnt_rodas5p *s = (gnt_rodas5p *)solver;
    size_t n = s->n, i;
    double th, th1;
    if (t == s->v.t) {
        memcpy(y, s->y, n * sizeof(double));
        return GNT_ODE_OK;
    }
    if (!s->v.stepped || !(t >= s->v.t_old && t <= s->v.t)) {
        snprintf(s->message, sizeof s->message, "interpolation at t = %.17g outside the last step [%.17g, %.17g]",
                 t, s->v.t_old, s->v.t);
        return GNT_ODE_ERR_ARGUMENT;
    }
    th = (t - s->v.t_old) / (s->v.t - s->v.t_old);
    th1 = 1.0 - th;
    for (i = 0; i < n; ++i)
        y[i] = th1 * s->y_old[i] +
               th * (s->y[i] + th1 * (s->W[i] + th * (s->W[n + i] + th * s->W[2 * n + i])));
    return GNT_ODE_OK;
}

int gnt_rodas5p_interpolate(gnt_rodas5p *s, double t, double *y)
{
    if (s == NULL || y == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    if (s->v.status != ST_READY) {
        snprintf(s->message, sizeof s->message, "interpolate: the solver needs a (re)start");
        return GNT_ODE_ERR_STATE;
    }
    return interp(s, t, y);
}

int gnt_rodas5p_advance(gnt_rodas5p *s, double t_target, double *y_out)
{
    long n_start;
    int rc;
    if (s == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    if (s->v.status != ST_READY) {
        snprintf(s->message, sizeof s->message, "advance: the solver needs a (re)start%s",
                 s->v.status == ST_BROKEN ? " after a failure" : "");
        return GNT_ODE_ERR_STATE;
    }
    if (!(t_target >= s->v.t_out) || !(t_target <= s->v.t_bound)) {
        snprintf(s->message, sizeof s->message, "advance: the target %.17g must be in [t_out, t_bound] = "
                 "[%.17g, %.17g]", t_target, s->v.t_out, s->v.t_bound);
        return GNT_ODE_ERR_ARGUMENT;
    }
    n_start = s->v.nfev;
    for (;;) {
        if (s->m > 0 && s->ev.pending) {
            if (s->ev.pending_t <= t_target) {
                double t_event = s->ev.pending_t;
                s->v.event_index = s->ev.pending_index;
                rc = gnt_ode_events_consume(&s->ev, s->user, interp, s, s->v.t, s->y_out, s->message);
                if (rc != GNT_ODE_OK) {
                    s->v.status = ST_BROKEN;
                    return rc;
                }
                s->v.t_out = t_event;
                s->v.event_t = t_event;
                if (y_out != NULL)
                    memcpy(y_out, s->y_out, s->n * sizeof(double));
                return GNT_ODE_EVENT;
            }
            break;
        }
        if (s->v.t >= t_target)
            break;
        if (s->v.max_rhs > 0 && s->v.nfev - n_start > s->v.max_rhs) {
            snprintf(s->message, sizeof s->message, "too much work: more than %ld right-hand-side evaluations "
                     "on the way from t = %.17g to %.17g (reached t = %.17g)", s->v.max_rhs, s->v.t_out, t_target,
                     s->v.t);
            return GNT_ODE_ERR_TOO_MUCH_WORK;
        }
        rc = rodas_step(s);
        if (rc != GNT_ODE_OK) {
            s->v.status = ST_BROKEN;
            return rc;
        }
        if (s->m > 0) {
            double *tmp = s->ev.g_lo;
            s->ev.g_lo = s->ev.g_hi;
            s->ev.g_hi = tmp;
            s->ev.t_lo = s->v.t_old;
            rc = gnt_ode_events_eval(&s->ev, s->user, s->v.t, s->y, s->ev.g_hi, s->message);
            if (rc == GNT_ODE_OK)
                rc = gnt_ode_events_scan(&s->ev, s->user, s->v.t, interp, s, s->message);
            if (rc != GNT_ODE_OK) {
                s->v.status = ST_BROKEN;
                return rc;
            }
        }
    }
    rc = interp(s, t_target, s->y_out);
    if (rc != GNT_ODE_OK) {
        s->v.status = ST_BROKEN;
        return rc;
    }
    s->v.t_out = t_target;
    if (y_out != NULL)
        memcpy(y_out, s->y_out, s->n * sizeof(double));
    return GNT_ODE_OK;
}

double gnt_rodas5p_output(const gnt_rodas5p *s, double *y)
{
    if (s == NULL)
        return NAN;
    if (y != NULL)
        memcpy(y, s->y_out, s->n * sizeof(double));
    return s->v.t_out;
}

void gnt_rodas5p_info(const gnt_rodas5p *s, gnt_ode_info *info)
{
    if (s == NULL || info == NULL)
        return;
    memset(info, 0, sizeof *info);
    info->t_out = s->v.t_out;
    info->t_step = s->v.t;
    info->t_old = s->v.t_old;
    info->h_next = s->v.h_abs;
    info->h_last = s->v.stepped ? s->v.t - s->v.t_old : 0.0;
    info->event_t = s->v.event_t;
    info->event_index = s->v.event_index;
    info->n_rhs = s->v.nfev;
    info->n_accepted = s->v.n_accepted;
    info->n_rejected = s->v.n_rejected;
    info->n_jac = s->v.n_jac;
    info->n_lu = s->v.n_lu;
    info->n_event_evals = s->ev.n_evals;
    info->pending_event = s->m > 0 ? s->ev.pending : 0;
}

/* ------------------------------------------------------------------ state copies */

static int g_swapped(const gnt_rodas5p *s)
{
    return s->m > 0 && s->ev.g_lo != s->block + s->g_offset;
}

static void g_restore_layout(gnt_rodas5p *s, int swapped)
{
    double *base = s->block + s->g_offset;
    size_t mm = (size_t)s->m;
    s->ev.g_lo = swapped ? base + mm : base;
    s->ev.g_hi = swapped ? base : base + mm;
}

static void ev_to_scalars(const gnt_rodas5p *s, rodas_scalars *v)
{
    v->ev_t_lo = s->ev.t_lo;
    v->ev_pending = s->ev.pending;
    v->ev_pending_index = s->ev.pending_index;
    v->ev_pending_t = s->ev.pending_t;
    v->ev_n_evals = s->ev.n_evals;
}

static void ev_from_scalars(gnt_rodas5p *s)
{
    s->ev.t_lo = s->v.ev_t_lo;
    s->ev.pending = s->v.ev_pending;
    s->ev.pending_index = s->v.ev_pending_index;
    s->ev.pending_t = s->v.ev_pending_t;
    s->ev.n_evals = s->v.ev_n_evals;
    s->ev.xtol = s->v.xtol;
}

int gnt_rodas5p_copy(gnt_rodas5p *dst, const gnt_rodas5p *src)
{
    if (dst == NULL || src == NULL || dst->n != src->n || dst->m != src->m)
        return GNT_ODE_ERR_ARGUMENT;
    if (dst == src)
        return GNT_ODE_OK;
    memcpy(dst->block, src->block, src->block_len * sizeof(double));
    memcpy(dst->piv, src->piv, src->n * sizeof(int));
    memcpy(dst->direction, src->direction, (size_t)(src->m > 0 ? src->m : 1) * sizeof(int));
    dst->v = src->v;
    ev_to_scalars(src, &dst->v);
    ev_from_scalars(dst);
    g_restore_layout(dst, g_swapped(src));
    if (dst->rhs == NULL) {
        dst->rhs = src->rhs;
        dst->jac = src->jac;
        dst->event = src->event;
        dst->user = src->user;
        dst->ev.fn = src->ev.fn;
    }
    memcpy(dst->message, src->message, sizeof dst->message);
    return GNT_ODE_OK;
}

#define RODAS_MAGIC 0x52443550u  /* "RD5P" */
#define RODAS_VERSION 1u

int gnt_rodas5p_serialize(const gnt_rodas5p *s, void *buf, size_t size, size_t *needed)
{
    gnt_ode_writer w;
    unsigned header[4];
    rodas_scalars v;
    int swapped;
    if (s == NULL || needed == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    w.p = (unsigned char *)buf;
    w.size = size;
    w.pos = 0;
    header[0] = RODAS_MAGIC;
    header[1] = RODAS_VERSION;
    header[2] = (unsigned)s->n;
    header[3] = (unsigned)s->m;
    v = s->v;
    ev_to_scalars(s, &v);
    swapped = g_swapped(s);
    gnt_ode_put(&w, header, sizeof header);
    gnt_ode_put(&w, &v, sizeof v);
    gnt_ode_put(&w, &swapped, sizeof swapped);
    gnt_ode_put(&w, s->block, s->block_len * sizeof(double));
    gnt_ode_put(&w, s->piv, s->n * sizeof(int));
    gnt_ode_put(&w, s->direction, (size_t)s->m * sizeof(int));
    *needed = w.pos;
    if (buf != NULL && size < w.pos)
        return GNT_ODE_ERR_ARGUMENT;
    return GNT_ODE_OK;
}

int gnt_rodas5p_deserialize(gnt_rodas5p *s, const void *buf, size_t size)
{
    gnt_ode_reader r;
    unsigned header[4];
    rodas_scalars v;
    int swapped = 0;
    if (s == NULL || buf == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    r.p = (const unsigned char *)buf;
    r.size = size;
    r.pos = 0;
    r.short_read = 0;
    gnt_ode_get(&r, header, sizeof header);
    if (r.short_read || header[0] != RODAS_MAGIC || header[1] != RODAS_VERSION || header[2] != (unsigned)s->n ||
        header[3] != (unsigned)s->m) {
        snprintf(s->message, sizeof s->message, "deserialize: not a Rodas5P state of n = %zu, m = %d", s->n, s->m);
        return GNT_ODE_ERR_ARGUMENT;
    }
    gnt_ode_get(&r, &v, sizeof v);
    gnt_ode_get(&r, &swapped, sizeof swapped);
    if (r.short_read ||
        r.pos + s->block_len * sizeof(double) + s->n * sizeof(int) + (size_t)s->m * sizeof(int) != size) {
        snprintf(s->message, sizeof s->message, "deserialize: %zu bytes, not the size of a Rodas5P state", size);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (s->rhs == NULL) {
        snprintf(s->message, sizeof s->message, "deserialize: initialise the solver (callbacks) first");
        return GNT_ODE_ERR_STATE;
    }
    gnt_ode_get(&r, s->block, s->block_len * sizeof(double));
    gnt_ode_get(&r, s->piv, s->n * sizeof(int));
    gnt_ode_get(&r, s->direction, (size_t)s->m * sizeof(int));
    s->v = v;
    ev_from_scalars(s);
    g_restore_layout(s, swapped);
    s->message[0] = '\0';
    return GNT_ODE_OK;
}
