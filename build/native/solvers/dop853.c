/* DOP853 (Dormand-Prince 8(5,3)) with dense output of order 7; see dop853.h. */
#include "dop853.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------ coefficients
 * Hairer, Norsett & Wanner, Solving ODEs I, II.5 (Table 5.3 ff.) and II.6, as in dop853.f and scipy's
 * dop853_coefficients (the same doubles). 12 stages, stage 12 is f(t + h, y_new) (first same as last),
 * stages 13-15 serve only the dense output. */
#define NST 12
#define NEXT 16
#define NDENSE 7

static const double C[NEXT] = {
    0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274, 0.2816496580927726,
    0.3333333333333333, 0.25, 0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571, 1.0, 1.0,
    0.1, 0.2, 0.7777777777777778};

/* A[i][j], j < i: the stage coefficients; row 12 is the weights b of the 8th-order solution. */
static const double A[NEXT][NEXT] = {
    {0},
    {0.05260015195876773},
    {0.0197250569845379, 0.0591751709536137},
    {0.02958758547680685, 0.0, 0.08876275643042054},
    {0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792},
    {0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242},
    {0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125},
    {0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402,
     0.008273789163814023},
    {0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671,
     20.154067550477894, -43.48988418106996},
    {0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193,
     15.279233632882423, -33.28821096898486, -0.020331201708508627},
    {-0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927,
     -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196},
    {2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188,
     27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636},
    {0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585,
     0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259},
    {0.056167502283047954, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25350021021662483, -0.2462390374708025,
     -0.12419142326381637, 0.15329179827876568, 0.00820105229563469, 0.007567897660545699, -0.008298},
    {0.03183464816350214, 0.0, 0.0, 0.0, 0.0, 0.028300909672366776, 0.053541988307438566,
     -0.05492374857139099, 0.0, 0.0, -0.00010834732869724932, 0.0003825710908356584,
     -0.00034046500868740456, 0.1413124436746325},
    {-0.42889630158379194, 0.0, 0.0, 0.0, 0.0, -4.697621415361164, 7.683421196062599, 4.06898981839711,
     0.3567271874552811, 0.0, 0.0, 0.0, -0.0013990241651590145, 2.9475147891527724, -9.15095847217987}};

/* Error estimators over stages 0..12: E5 (5th order) and E3 (3rd order, b - bhh). */
static const double E3[NST + 1] = {
    -0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585,
    -0.4226823213237919, -0.1521609496625161, 0.20136540080403034, 0.02265179219836082, 0.0};
static const double E5[NST + 1] = {
    0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502, 1.6643771824549864,
    -0.35032884874997366, 0.3341791187130175, 0.08192320648511571, -0.022355307863886294, 0.0};

/* Dense output: the 4 rows of higher coefficients over stages 0..15. */
static const double D[NDENSE - 3][NEXT] = {
    {-8.428938276109013, 0.0, 0.0, 0.0, 0.0, 0.5667149535193777, -3.0689499459498917, 2.38466765651207,
     2.117034582445028, -0.871391583777973, 2.2404374302607883, 0.6315787787694688, -0.08899033645133331,
     18.148505520854727, -9.194632392478356, -4.436036387594894},
    {10.427508642579134, 0.0, 0.0, 0.0, 0.0, 242.28349177525817, 165.20045171727028, -374.5467547226902,
     -22.113666853125306, 7.733432668472264, -30.674084731089398, -9.332130526430229, 15.697238121770845,
     -31.139403219565178, -9.35292435884448, 35.81684148639408},
    {19.985053242002433, 0.0, 0.0, 0.0, 0.0, -387.0373087493518, -189.17813819516758, 527.8081592054236,
     -11.57390253995963, 6.8812326946963, -1.0006050966910838, 0.7777137798053443, -2.778205752353508,
     -60.19669523126412, 84.32040550667716, 11.99229113618279},
    {-25.69393346270375, 0.0, 0.0, 0.0, 0.0, -154.18974869023643, -231.5293791760455, 357.6391179106141,
     93.40532418362432, -37.45832313645163, 104.0996495089623, 29.8402934266605, -43.53345659001114,
     96.32455395918828, -39.17726167561544, -149.72683625798564}};

/* Step size control (scipy's rk.py; Hairer's dop853.f uses 1/3 and 6). */
#define SAFETY 0.9
#define MIN_FACTOR 0.2
#define MAX_FACTOR 10.0
#define ERROR_EXPONENT (-1.0 / 8.0)   /* -1 / (error estimator order 7 + 1) */
#define ERROR_ORDER 7

enum { ST_NONE = 0, ST_READY = 1, ST_BROKEN = 2 };

/* Everything but the arrays: copied and serialised as one piece. */
typedef struct dop_scalars {
    int status;              /* ST_* */
    int stepped;             /* a step was accepted since the (re)start: t_old < t, K holds its stages */
    int dense_valid;         /* F holds the dense output of that step */
    double t, t_old, h_abs, h_previous;
    double t_out;
    double rtol, max_step, t_bound, xtol;
    long max_rhs;
    long nfev, n_accepted, n_rejected;
    long event_index;
    double event_t;
    double ev_t_lo, ev_pending_t;
    int ev_pending, ev_pending_index;
    long ev_n_evals;
} dop_scalars;

struct gnt_dop853 {
    size_t n;
    int m;
    gnt_ode_rhs_fn rhs;
    gnt_ode_event_fn event;
    void *user;
    dop_scalars v;
    gnt_ode_events ev;
    /* arrays, all in block */
    double *y, *y_old, *f, *y_new, *f_new, *ytmp, *scale, *atol, *y_out;
    double *K;               /* NEXT x n: stages of the last step (rows 13..15 once the dense output is made) */
    double *F;               /* NDENSE x n: dense output coefficients */
    double *block;
    size_t block_len;        /* doubles */
    int *direction;          /* m */
    char message[GNT_ODE_MESSAGE_SIZE];
};

int gnt_dop853_create(size_t n, int m, gnt_dop853 **out)
{
    gnt_dop853 *s;
    size_t len, mm;
    double *p;
    if (out == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    *out = NULL;
    if (n < 1 || m < 0 || n > ((size_t)1 << 24) || m > (1 << 20))
        return GNT_ODE_ERR_ARGUMENT;
    mm = (size_t)m;
    s = (gnt_dop853 *)calloc(1, sizeof *s);
    if (s == NULL)
        return GNT_ODE_ERR_MEMORY;
    len = 10 * n + NEXT * n + NDENSE * n + 3 * mm;
    s->block = (double *)calloc(len, sizeof(double));
    s->direction = (int *)calloc(mm > 0 ? mm : 1, sizeof(int));
    if (s->block == NULL || s->direction == NULL) {
        free(s->block);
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
    s->f_new = p; p += n;
    s->ytmp = p; p += n;
    s->scale = p; p += n;
    s->atol = p; p += n;
    s->y_out = p; p += n;
    s->ev.y_try = p; p += n;
    s->K = p; p += NEXT * n;
    s->F = p; p += NDENSE * n;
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

void gnt_dop853_free(gnt_dop853 *s)
{
    if (s == NULL)
        return;
    free(s->block);
    free(s->direction);
    free(s);
}

const char *gnt_dop853_message(const gnt_dop853 *s)
{
    return s != NULL ? s->message : "solver: NULL";
}

/* The event bookkeeping lives in s->ev while running and in s->v in a serialised state. */
static void ev_from_scalars(gnt_dop853 *s)
{
    s->ev.t_lo = s->v.ev_t_lo;
    s->ev.pending = s->v.ev_pending;
    s->ev.pending_index = s->v.ev_pending_index;
    s->ev.pending_t = s->v.ev_pending_t;
    s->ev.n_evals = s->v.ev_n_evals;
    s->ev.xtol = s->v.xtol;
}

static int call_rhs(gnt_dop853 *s, double t, const double *y, double *dydt)
{
    ++s->v.nfev;
    return s->rhs(s->user, t, y, dydt);
}

int gnt_dop853_init(gnt_dop853 *s, gnt_ode_rhs_fn rhs, gnt_ode_event_fn events, void *user,
                    const gnt_ode_options *opt, double t0, const double *y0)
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
    s->event = events;
    s->user = user;
    s->v.rtol = opt->rtol < 100.0 * DBL_EPSILON ? 100.0 * DBL_EPSILON : opt->rtol;
    s->v.max_step = opt->max_step;
    s->v.t_bound = opt->t_bound;
    s->v.max_rhs = opt->max_rhs;
    s->v.xtol = opt->event_xtol;
    for (i = 0; i < s->n; ++i)
        s->atol[i] = opt->atol_vec != NULL ? opt->atol_vec[i] : opt->atol;
    for (i = 0; i < (size_t)s->m; ++i)
        s->direction[i] = opt->event_direction != NULL ? opt->event_direction[i] : 0;
    s->ev.fn = events;
    s->ev.xtol = opt->event_xtol;
    s->ev.n_evals = 0;
    s->v.nfev = s->v.n_accepted = s->v.n_rejected = 0;
    s->v.status = ST_BROKEN;     /* until restart succeeds */
    return gnt_dop853_restart(s, t0, y0, opt->first_step);
}

int gnt_dop853_restart(gnt_dop853 *s, double t, const double *y, double h_hint)
{
    size_t i, n;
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
    if (h_hint > 0.0) {
        double h = h_hint;
        if (h > s->v.max_step)
            h = s->v.max_step;
        if (h > s->v.t_bound - t)
            h = s->v.t_bound - t;
        s->v.h_abs = h;
    } else {
        rc = gnt_ode_initial_step(s->rhs, s->user, n, t, s->y, s->f, s->v.t_bound, s->v.max_step, ERROR_ORDER,
                                  s->v.rtol, s->atol, s->scale, s->y_new, s->f_new, &s->v.h_abs, &s->v.nfev,
                                  s->message);
        if (rc != GNT_ODE_OK)
            return rc;
    }
    s->v.t = s->v.t_old = s->v.t_out = t;
    s->v.h_previous = 0.0;
    s->v.stepped = 0;
    s->v.dense_valid = 0;
    s->v.event_index = -1;
    s->v.event_t = NAN;
    for (i = 0; i < n; ++i)
        s->K[i] = s->f[i];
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

void gnt_dop853_set_max_rhs(gnt_dop853 *s, long max_rhs)
{
    if (s != NULL && max_rhs >= 0)
        s->v.max_rhs = max_rhs;
}

/* sum_j coef[j] * K_j[i] for j < count (the order of np.dot(K[:s].T, a[:s])). */
static double stage_sum(const double *K, size_t n, size_t i, const double *coef, int count)
{
    double acc = 0.0;
    int j;
    for (j = 0; j < count; ++j)
        acc += K[(size_t)j * n + i] * coef[j];
    return acc;
}

/* One Runge-Kutta step of size h from (t, y, f): stages into K, y_new, f_new = K[12].
 * Returns 0, or the rhs code (> 0 recoverable, < 0 fatal). */
static int rk_step(gnt_dop853 *s, double t, double h)
{
    size_t n = s->n, i;
    int st, rc;
    for (i = 0; i < n; ++i)
        s->K[i] = s->f[i];
    for (st = 1; st < NST; ++st) {
        for (i = 0; i < n; ++i)
            s->ytmp[i] = s->y[i] + stage_sum(s->K, n, i, A[st], st) * h;
        rc = call_rhs(s, t + C[st] * h, s->ytmp, s->K + (size_t)st * n);
        if (rc != 0)
            return rc;
    }
    for (i = 0; i < n; ++i)
        s->y_new[i] = s->y[i] + h * stage_sum(s->K, n, i, A[NST], NST);
    rc = call_rhs(s, t + h, s->y_new, s->f_new);
    if (rc != 0)
        return rc;
    memcpy(s->K + (size_t)NST * n, s->f_new, n * sizeof(double));
    return 0;
}

/* The error norm of scipy's DOP853._estimate_error_norm (Hairer's err of dop853.f). */
static double error_norm(gnt_dop853 *s, double h)
{
    size_t n = s->n, i;
    double e5 = 0.0, e3 = 0.0, n5, n3, denom;
    for (i = 0; i < n; ++i) {
        double sc = s->atol[i] + fmax(fabs(s->y[i]), fabs(s->y_new[i])) * s->v.rtol;
        double a5 = stage_sum(s->K, n, i, E5, NST + 1) / sc;
        double a3 = stage_sum(s->K, n, i, E3, NST + 1) / sc;
        e5 += a5 * a5;
        e3 += a3 * a3;
    }
    n5 = sqrt(e5);
    n3 = sqrt(e3);
    e5 = n5 * n5;            /* as np.linalg.norm(...)**2 */
    e3 = n3 * n3;
    if (e5 == 0.0 && e3 == 0.0)
        return 0.0;
    denom = e5 + 0.01 * e3;
    return fabs(h) * e5 / sqrt(denom * (double)n);
}

/* One accepted step (scipy's RungeKutta._step_impl). */
static int dop_step(gnt_dop853 *s)
{
    size_t n = s->n;
    double t = s->v.t, min_step = gnt_ode_min_step(t), h_abs, h, t_new, err;
    int rejected = 0, last_nonfinite = 0;

    h_abs = s->v.h_abs;
    if (h_abs > s->v.max_step)
        h_abs = s->v.max_step;
    else if (h_abs < min_step)
        h_abs = min_step;
    for (;;) {
        int rc;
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
        h_abs = fabs(h);
        rc = rk_step(s, t, h);
        if (rc < 0) {
            snprintf(s->message, sizeof s->message, "right-hand side failed (code %d) in the step from "
                     "t = %.17g (h = %g)", rc, t, h);
            return GNT_ODE_ERR_RHS;
        }
        err = (rc > 0) ? NAN : error_norm(s, h);
        if (!isfinite(err) || !gnt_ode_all_finite(n, s->y_new)) {
            /* scipy: nan < 1 is false, max(MIN_FACTOR, nan) is MIN_FACTOR */
            h_abs *= MIN_FACTOR;
            rejected = 1;
            last_nonfinite = 1;
            ++s->v.n_rejected;
            continue;
        }
        last_nonfinite = 0;
        if (err < 1.0) {
            double factor = (err == 0.0) ? MAX_FACTOR : fmin(MAX_FACTOR, SAFETY * pow(err, ERROR_EXPONENT));
            if (rejected && factor > 1.0)
                factor = 1.0;
            h_abs *= factor;
            break;
        }
        h_abs *= fmax(MIN_FACTOR, SAFETY * pow(err, ERROR_EXPONENT));
        rejected = 1;
        ++s->v.n_rejected;
    }
    s->v.h_previous = h;
    memcpy(s->y_old, s->y, n * sizeof(double));
    memcpy(s->y, s->y_new, n * sizeof(double));
    memcpy(s->f, s->f_new, n * sizeof(double));
    s->v.t_old = t;
    s->v.t = t_new;
    s->v.h_abs = h_abs;
    s->v.stepped = 1;
    s->v.dense_valid = 0;
    ++s->v.n_accepted;
    return GNT_ODE_OK;
}

/* The dense output coefficients of the last step (scipy's DOP853._dense_output_impl): 3 more stages. */
static int dense_prepare(gnt_dop853 *s)
{
    size_t n = s->n, i;
    double h = s->v.h_previous;
    int st, r, rc;
    if (s->v.dense_valid)
        return GNT_ODE_OK;
    for (st = NST + 1; st < NEXT; ++st) {
        for (i = 0; i < n; ++i)
            s->ytmp[i] = s->y_old[i] + stage_sum(s->K, n, i, A[st], st) * h;
        rc = call_rhs(s, s->v.t_old + C[st] * h, s->ytmp, s->K + (size_t)st * n);
        if (rc != 0 || !gnt_ode_all_finite(n, s->K + (size_t)st * n)) {
            s->v.status = ST_BROKEN;
            snprintf(s->message, sizeof s->message, "right-hand side %s (code %d) in the dense output of the "
                     "step [%.17g, %.17g]", rc != 0 ? "failed" : "not finite", rc, s->v.t_old, s->v.t);
            return rc != 0 ? GNT_ODE_ERR_RHS : GNT_ODE_ERR_NONFINITE;
        }
    }
    for (i = 0; i < n; ++i) {
        double f_old = s->K[i], dy = s->y[i] - s->y_old[i];
        s->F[i] = dy;
        s->F[n + i] = h * f_old - dy;
        s->F[2 * n + i] = 2.0 * dy - h * (s->f[i] + f_old);
        for (r = 0; r < NDENSE - 3; ++r)
            s->F[(size_t)(3 + r) * n + i] = h * stage_sum(s->K, n, i, D[r], NEXT);
    }
    s->v.dense_valid = 1;
    return GNT_ODE_OK;
}

/* The interpolant at t (scipy's Dop853DenseOutput; at the step end the step's own y). */
static int interp(void *solver, double t, double *y)
{
    gnt_dop853 *s = (gnt_dop853 *)solver;
    size_t n = s->n, i;
    double x, one_minus;
    int k, rc;
    if (t == s->v.t) {
        memcpy(y, s->y, n * sizeof(double));
        return GNT_ODE_OK;
    }
    if (!s->v.stepped || !(t >= s->v.t_old && t <= s->v.t)) {
        snprintf(s->message, sizeof s->message, "interpolation at t = %.17g outside the last step [%.17g, %.17g]",
                 t, s->v.t_old, s->v.t);
        return GNT_ODE_ERR_ARGUMENT;
    }
    rc = dense_prepare(s);
    if (rc != GNT_ODE_OK)
        return rc;
    x = (t - s->v.t_old) / (s->v.t - s->v.t_old);
    one_minus = 1.0 - x;
    for (i = 0; i < n; ++i) {
        double acc = 0.0;
        for (k = 0; k < NDENSE; ++k) {
            acc += s->F[(size_t)(NDENSE - 1 - k) * n + i];
            acc *= (k % 2 == 0) ? x : one_minus;
        }
        y[i] = acc + s->y_old[i];
    }
    return GNT_ODE_OK;
}

int gnt_dop853_interpolate(gnt_dop853 *s, double t, double *y)
{
    if (s == NULL || y == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    if (s->v.status != ST_READY) {
        snprintf(s->message, sizeof s->message, "interpolate: the solver needs a (re)start");
        return GNT_ODE_ERR_STATE;
    }
    return interp(s, t, y);
}

int gnt_dop853_advance(gnt_dop853 *s, double t_target, double *y_out)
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
        rc = dop_step(s);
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

double gnt_dop853_output(const gnt_dop853 *s, double *y)
{
    if (s == NULL)
        return NAN;
    if (y != NULL)
        memcpy(y, s->y_out, s->n * sizeof(double));
    return s->v.t_out;
}

void gnt_dop853_info(const gnt_dop853 *s, gnt_ode_info *info)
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
    info->n_event_evals = s->ev.n_evals;
    info->pending_event = s->m > 0 ? s->ev.pending : 0;
}

/* ------------------------------------------------------------------ state copies */

/* The g arrays are swapped by pointer while stepping: record which is which. */
static int g_swapped(const gnt_dop853 *s)
{
    return s->m > 0 && s->ev.g_lo != s->block + 10 * s->n + (NEXT + NDENSE) * s->n;
}

static void g_restore_layout(gnt_dop853 *s, int swapped)
{
    double *base = s->block + 10 * s->n + (NEXT + NDENSE) * s->n;
    size_t mm = (size_t)s->m;
    s->ev.g_lo = swapped ? base + mm : base;
    s->ev.g_hi = swapped ? base : base + mm;
}

int gnt_dop853_copy(gnt_dop853 *dst, const gnt_dop853 *src)
{
    if (dst == NULL || src == NULL || dst->n != src->n || dst->m != src->m)
        return GNT_ODE_ERR_ARGUMENT;
    if (dst == src)
        return GNT_ODE_OK;
    memcpy(dst->block, src->block, src->block_len * sizeof(double));
    memcpy(dst->direction, src->direction, (size_t)(src->m > 0 ? src->m : 1) * sizeof(int));
    dst->v = src->v;
    dst->ev.t_lo = src->ev.t_lo;
    dst->ev.pending = src->ev.pending;
    dst->ev.pending_index = src->ev.pending_index;
    dst->ev.pending_t = src->ev.pending_t;
    dst->ev.n_evals = src->ev.n_evals;
    dst->ev.xtol = src->ev.xtol;
    g_restore_layout(dst, g_swapped(src));
    if (dst->rhs == NULL) {
        dst->rhs = src->rhs;     /* an uninitialised destination takes the source's callbacks */
        dst->event = src->event;
        dst->user = src->user;
        dst->ev.fn = src->ev.fn;
    }
    memcpy(dst->message, src->message, sizeof dst->message);
    return GNT_ODE_OK;
}

#define DOP_MAGIC 0x44503835u   /* "DP85" */
#define DOP_VERSION 1u

int gnt_dop853_serialize(const gnt_dop853 *s, void *buf, size_t size, size_t *needed)
{
    gnt_ode_writer w;
    unsigned header[4];
    dop_scalars v;
    int swapped;
    if (s == NULL || needed == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    w.p = (unsigned char *)buf;
    w.size = size;
    w.pos = 0;
    header[0] = DOP_MAGIC;
    header[1] = DOP_VERSION;
    header[2] = (unsigned)s->n;
    header[3] = (unsigned)s->m;
    v = s->v;
    v.ev_t_lo = s->ev.t_lo;
    v.ev_pending = s->ev.pending;
    v.ev_pending_index = s->ev.pending_index;
    v.ev_pending_t = s->ev.pending_t;
    v.ev_n_evals = s->ev.n_evals;
    swapped = g_swapped(s);
    gnt_ode_put(&w, header, sizeof header);
    gnt_ode_put(&w, &v, sizeof v);
    gnt_ode_put(&w, &swapped, sizeof swapped);
    gnt_ode_put(&w, s->block, s->block_len * sizeof(double));
    gnt_ode_put(&w, s->direction, (size_t)s->m * sizeof(int));
    *needed = w.pos;
    if (buf != NULL && size < w.pos)
        return GNT_ODE_ERR_ARGUMENT;
    return GNT_ODE_OK;
}

int gnt_dop853_deserialize(gnt_dop853 *s, const void *buf, size_t size)
{
    gnt_ode_reader r;
    unsigned header[4];
    dop_scalars v;
    int swapped = 0;
    if (s == NULL || buf == NULL)
        return GNT_ODE_ERR_ARGUMENT;
    r.p = (const unsigned char *)buf;
    r.size = size;
    r.pos = 0;
    r.short_read = 0;
    gnt_ode_get(&r, header, sizeof header);
    if (r.short_read || header[0] != DOP_MAGIC || header[1] != DOP_VERSION || header[2] != (unsigned)s->n ||
        header[3] != (unsigned)s->m) {
        snprintf(s->message, sizeof s->message, "deserialize: not a DOP853 state of n = %zu, m = %d", s->n, s->m);
        return GNT_ODE_ERR_ARGUMENT;
    }
    gnt_ode_get(&r, &v, sizeof v);
    gnt_ode_get(&r, &swapped, sizeof swapped);
    if (r.short_read || r.pos + s->block_len * sizeof(double) + (size_t)s->m * sizeof(int) != size) {
        snprintf(s->message, sizeof s->message, "deserialize: %zu bytes, not the size of a DOP853 state", size);
        return GNT_ODE_ERR_ARGUMENT;
    }
    if (s->rhs == NULL) {
        snprintf(s->message, sizeof s->message, "deserialize: initialise the solver (callbacks) first");
        return GNT_ODE_ERR_STATE;
    }
    gnt_ode_get(&r, s->block, s->block_len * sizeof(double));
    gnt_ode_get(&r, s->direction, (size_t)s->m * sizeof(int));
    s->v = v;
    ev_from_scalars(s);
    g_restore_layout(s, swapped);
    s->message[0] = '\0';
    return GNT_ODE_OK;
}
