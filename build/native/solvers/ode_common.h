/* Shared pieces of the embedded ODE solvers (dop853.c, rodas5p.c): status codes, callback types,
 * options, the RMS norm, the initial-step heuristic and the event (root) finder on a dense output.
 *
 * C99, libc and libm only, no global mutable state: every solver keeps all its state in its own
 * struct, so two instances may run in two threads at once. Every failure is returned as a status
 * code and explained in the solver's message buffer; nothing aborts.
 *
 * Integration runs forward in time only (t_bound > t).
 */
#ifndef GNT_ODE_COMMON_H
#define GNT_ODE_COMMON_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------ status codes */
enum {
    GNT_ODE_OK = 0,                  /* reached the target time */
    GNT_ODE_EVENT = 1,               /* stopped at an event (time and index in the solver) */
    GNT_ODE_ERR_ARGUMENT = -1,       /* a bad argument (message says which) */
    GNT_ODE_ERR_STEP_UNDERFLOW = -2, /* the step size fell below 10 ulp of t */
    GNT_ODE_ERR_TOO_MUCH_WORK = -3,  /* more right-hand-side evaluations than max_rhs in one call */
    GNT_ODE_ERR_NONFINITE = -4,      /* non-finite values (inf/nan) that a smaller step cannot cure */
    GNT_ODE_ERR_RHS = -5,            /* the right-hand side returned a fatal (negative) code */
    GNT_ODE_ERR_JACOBIAN = -6,       /* the Jacobian callback failed or returned non-finite values */
    GNT_ODE_ERR_SINGULAR = -7,       /* the iteration matrix stayed singular while h was halved */
    GNT_ODE_ERR_EVENT = -8,          /* the event function failed or returned non-finite values */
    GNT_ODE_ERR_MEMORY = -9,         /* allocation failed (only at creation) */
    GNT_ODE_ERR_STATE = -10          /* called on a solver that is not initialised */
};

#define GNT_ODE_MESSAGE_SIZE 256

/* Right-hand side dy/dt = f(t, y), n components. Return 0 on success; > 0 for "cannot evaluate
 * here, try a smaller step" (treated like a non-finite result: the step is rejected and shrunk);
 * < 0 for a fatal failure (the solver returns GNT_ODE_ERR_RHS and keeps its last accepted step). */
typedef int (*gnt_ode_rhs_fn)(void *user, double t, const double *y, double *dydt);

/* Jacobian df/dy at (t, y), row-major: jac[i * n + j] = d f_i / d y_j. Return 0 on success. */
typedef int (*gnt_ode_jac_fn)(void *user, double t, const double *y, double *jac);

/* Event functions g_k(t, y), k = 0..m-1, written into g. Return 0 on success. */
typedef int (*gnt_ode_event_fn)(void *user, double t, const double *y, double *g);

/* The settings of an integration; fill with gnt_ode_default_options() and change what you need. */
typedef struct gnt_ode_options {
    double rtol;             /* relative tolerance, in [100 eps, 1) (raised to 100 eps like scipy) */
    double atol;             /* absolute tolerance for every component, > 0 */
    const double *atol_vec;  /* or per component (n values, copied at init); NULL: use atol */
    double max_step;         /* largest step [s]; INFINITY: no limit */
    double first_step;       /* first step; 0: the heuristic of Hairer, Norsett & Wanner (II.4) */
    double t_bound;          /* no step goes beyond this time; INFINITY: unbounded */
    long max_rhs;            /* right-hand-side evaluations allowed per advance call; 0: no limit */
    const int *event_direction; /* m values: -1 falling, +1 rising, 0 either (NULL: all 0) */
    double event_xtol;       /* absolute width of the bracket an event time is located in */
    int autonomous;          /* rodas5p: f does not depend on t (skips the df/dt difference) */
    int dense_unchecked;     /* rodas5p: 1 = control only the step's error (as Hairer's RODAS), not also
                              * the dense output's (see rodas5p.h); 0, the default, controls both */
} gnt_ode_options;

gnt_ode_options gnt_ode_default_options(void);

/* What a solver reports about itself (gnt_dop853_info, gnt_rodas5p_info). */
typedef struct gnt_ode_info {
    double t_out;            /* the time of the last output (advance result) */
    double t_step;           /* the end of the last accepted step (>= t_out) */
    double t_old;            /* its start */
    double h_next;           /* the step size the controller proposes next */
    double h_last;           /* the size of the last accepted step (0 before the first) */
    double event_t;          /* the last event returned (NaN if none) */
    long event_index;        /* its index (-1 if none) */
    long n_rhs;              /* right-hand-side evaluations (including Jacobian differences) */
    long n_accepted;         /* accepted steps */
    long n_rejected;         /* rejected steps */
    long n_jac;              /* Jacobian evaluations (rodas5p) */
    long n_lu;               /* LU decompositions (rodas5p) */
    long n_event_evals;      /* event function evaluations */
    long pending_event;      /* 1 if an event is located ahead of t_out within the current step */
} gnt_ode_info;

/* ------------------------------------------------------------------ internals shared by the solvers */

/* Byte (de)serialisation of a solver's state, native byte order (for FMI get/set/serialize state).
 * A writer with p == NULL only counts. */
typedef struct gnt_ode_writer { unsigned char *p; size_t size, pos; } gnt_ode_writer;
typedef struct gnt_ode_reader { const unsigned char *p; size_t size, pos; int short_read; } gnt_ode_reader;
void gnt_ode_put(gnt_ode_writer *w, const void *data, size_t bytes);
void gnt_ode_get(gnt_ode_reader *r, void *data, size_t bytes);

/* Interpolate the current step's dense output at t into y (0 on success, else a status code). */
typedef int (*gnt_ode_interp_fn)(void *solver, double t, double *y);

/* Event bookkeeping of one solver. The arrays live in the solver's work block. */
typedef struct gnt_ode_events {
    int m;                   /* number of event functions (0: none) */
    gnt_ode_event_fn fn;
    int *direction;          /* m */
    double xtol;
    double *g_lo;            /* m: values at t_lo, the left end of the part of the step not yet scanned */
    double *g_hi;            /* m: values at the end of the current step */
    double *g_try;           /* m: scratch */
    double *y_try;           /* n: scratch state */
    double t_lo;
    int pending;             /* a root found in the current step, ahead of the output time */
    int pending_index;
    double pending_t;
    long n_evals;            /* event function evaluations */
} gnt_ode_events;

/* Evaluate the event functions at (t, y) into g, checking the result. */
int gnt_ode_events_eval(gnt_ode_events *ev, void *user, double t, const double *y, double *g,
                        char *message);

/* Look for sign changes between g_lo (at ev->t_lo) and g_hi (at t_hi) in the allowed directions and
 * locate the earliest root on the dense output with Brent's method; sets ev->pending if found. */
int gnt_ode_events_scan(gnt_ode_events *ev, void *user, double t_hi, gnt_ode_interp_fn interp,
                        void *solver, char *message);

/* Consume the pending event: y_event (n) receives the state there; the scan resumes after it. */
int gnt_ode_events_consume(gnt_ode_events *ev, void *user, gnt_ode_interp_fn interp, void *solver,
                           double t_hi, double *y_event, char *message);

/* The initial step of Hairer, Norsett & Wanner, Solving ODEs I, II.4 (as scipy's select_initial_step):
 * error_order is the order of the error estimate (the error behaves like h^(error_order + 1)).
 * scale, y1, f1 are n-element scratch arrays; scale receives atol + rtol |y0|. One rhs evaluation. */
int gnt_ode_initial_step(gnt_ode_rhs_fn rhs, void *user, size_t n, double t0, const double *y0,
                         const double *f0, double t_bound, double max_step, int error_order, double rtol,
                         const double *atol, double *scale, double *y1, double *f1, double *h_out,
                         long *nfev, char *message);

/* RMS norm of x / scale (length n). */
double gnt_ode_rms_scaled(size_t n, const double *x, const double *scale);

/* Validate options for an n-dimensional problem with m events; message explains a failure. */
int gnt_ode_check_options(const gnt_ode_options *opt, size_t n, int m, double t0, char *message);

/* 10 ulp of t (scipy's min_step), the smallest step allowed at t. */
double gnt_ode_min_step(double t);

/* 1 if all n values are finite. */
int gnt_ode_all_finite(size_t n, const double *x);

/* Status code -> short name ("GNT_ODE_OK", ...). */
const char *gnt_ode_status_name(int status);

#ifdef __cplusplus
}
#endif
#endif
