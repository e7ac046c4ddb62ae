/* Example model of the FMI 2 wrapper (tests/test_native_toolchain.py): a damped oscillator

       x' = v,   v' = F - 2 zeta omega v - omega^2 x

   with the fixed parameter omega, the tunable parameter zeta, the input F, the outputs x, v and the
   energy 0.5 v^2 + 0.5 omega^2 x^2, one event indicator (x) whose zero crossings are counted
   (Integer crossings) and the side they leave x on (Boolean positive). Co-Simulation steps with
   classical Runge-Kutta, at most 1 ms a stage. The value references are those of modelDescription.xml
   beside this file. */
#include <math.h>

#include "fmw_model.h"

typedef struct {
    double x, v;          /* continuous states */
    double omega, zeta;   /* parameters */
    double F;             /* input */
    int crossings;        /* zero crossings of x since the initialization */
    int positive;         /* the side of zero x is on since the last event */
} Oscillator;

enum { VR_TIME, VR_X, VR_DER_X, VR_V, VR_DER_V, VR_OMEGA, VR_ZETA, VR_F, VR_ENERGY };
enum { VR_CROSSINGS = 0 };
enum { VR_POSITIVE = 0 };

static const char *const REAL_NAMES[] = {"time", "x", "der(x)", "v", "der(v)", "omega", "zeta", "F", "energy"};

static double acceleration(const Oscillator *o, double x, double v) {
    return o->F - 2.0 * o->zeta * o->omega * v - o->omega * o->omega * x;
}

/* the side of zero: the sign of x, or where it goes when it sits on zero (an event's root) */
static int side(const Oscillator *o) {
    if (fabs(o->x) > 1e-9) return o->x > 0;
    return o->v > 0;
}

static fmi2Status instantiate(FmwInstance *fi, void *m) {
    Oscillator *o = (Oscillator *)m;
    (void)fi;
    o->x = 1.0;
    o->v = 0.0;
    o->omega = 2.0;
    o->zeta = 0.1;
    o->F = 0.0;
    o->crossings = 0;
    o->positive = 1;
    return fmi2OK;
}

static fmi2Status exit_init(FmwInstance *fi, void *m) {
    Oscillator *o = (Oscillator *)m;
    (void)fi;
    o->crossings = 0;
    o->positive = side(o);
    return fmi2OK;
}

static void count(FmwInstance *fi, Oscillator *o) {
    int now = side(o);
    if (now != o->positive) {
        o->positive = now;
        o->crossings++;
        fmw_log(fi, fmi2OK, "x crosses zero at t = %.6f (%d so far)", fmw_time(fi), o->crossings);
    }
}

static fmi2Status do_step(FmwInstance *fi, void *m, double t, double h, int *terminate) {
    Oscillator *o = (Oscillator *)m;
    int n, k;
    double dt;
    (void)terminate;
    if (h > 1e4) {                  /* at most 1e7 stages a call: the environment may retry shorter steps */
        fmw_log(fi, fmi2Discard, "a step of %g s from t = %.17g is too long (at most 1e4 s)", h, t);
        return fmi2Discard;
    }
    n = (int)ceil(h / 1e-3 - 1e-9);
    if (n < 1) n = 1;
    dt = h / n;
    for (k = 0; k < n; k++) {
        double x = o->x, v = o->v;
        double k1x = v, k1v = acceleration(o, x, v);
        double k2x = v + 0.5 * dt * k1v, k2v = acceleration(o, x + 0.5 * dt * k1x, v + 0.5 * dt * k1v);
        double k3x = v + 0.5 * dt * k2v, k3v = acceleration(o, x + 0.5 * dt * k2x, v + 0.5 * dt * k2v);
        double k4x = v + dt * k3v, k4v = acceleration(o, x + dt * k3x, v + dt * k3v);
        o->x = x + dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        o->v = v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if (o->x > 0 ? !o->positive : o->x < 0 && o->positive) {   /* the sign changed in this stage */
            o->positive = !o->positive;
            o->crossings++;
        }
    }
    if (!isfinite(o->x) || !isfinite(o->v)) {
        fmw_log(fi, fmi2Error, "the state is not finite after the step to t = %.17g", t + h);
        return fmi2Error;
    }
    return fmi2OK;
}

static fmi2Status get_states(FmwInstance *fi, const void *m, double x[]) {
    const Oscillator *o = (const Oscillator *)m;
    (void)fi;
    x[0] = o->x;
    x[1] = o->v;
    return fmi2OK;
}

static fmi2Status set_states(FmwInstance *fi, void *m, const double x[]) {
    Oscillator *o = (Oscillator *)m;
    (void)fi;
    o->x = x[0];
    o->v = x[1];
    return fmi2OK;
}

static fmi2Status derivatives(FmwInstance *fi, const void *m, double t, double dx[]) {
    const Oscillator *o = (const Oscillator *)m;
    (void)fi;
    (void)t;
    dx[0] = o->v;
    dx[1] = acceleration(o, o->x, o->v);
    return fmi2OK;
}

static fmi2Status event_indicators(FmwInstance *fi, const void *m, double t, double z[]) {
    (void)fi;
    (void)t;
    z[0] = ((const Oscillator *)m)->x;
    return fmi2OK;
}

static fmi2Status event_update(FmwInstance *fi, void *m, double t, fmi2EventInfo *info) {
    (void)t;
    (void)info;
    count(fi, (Oscillator *)m);
    return fmi2OK;
}

static fmi2Status get_real(FmwInstance *fi, const void *m, fmi2ValueReference vr, double *value) {
    const Oscillator *o = (const Oscillator *)m;
    switch (vr) {
    case VR_TIME: *value = fmw_time(fi); return fmi2OK;
    case VR_X: *value = o->x; return fmi2OK;
    case VR_DER_X: *value = o->v; return fmi2OK;
    case VR_V: *value = o->v; return fmi2OK;
    case VR_DER_V: *value = acceleration(o, o->x, o->v); return fmi2OK;
    case VR_OMEGA: *value = o->omega; return fmi2OK;
    case VR_ZETA: *value = o->zeta; return fmi2OK;
    case VR_F: *value = o->F; return fmi2OK;
    case VR_ENERGY: *value = 0.5 * o->v * o->v + 0.5 * o->omega * o->omega * o->x * o->x; return fmi2OK;
    default:
        fmw_log(fi, fmi2Error, "no Real variable has value reference %u", (unsigned)vr);
        return fmi2Error;
    }
}

static fmi2Status set_real(FmwInstance *fi, void *m, fmi2ValueReference vr, double value) {
    Oscillator *o = (Oscillator *)m;
    FmwSetKind kind;
    if (vr > VR_ENERGY) {
        fmw_log(fi, fmi2Error, "no Real variable has value reference %u", (unsigned)vr);
        return fmi2Error;
    }
    kind = vr == VR_X || vr == VR_V || vr == VR_OMEGA ? FMW_SET_EXACT
         : vr == VR_ZETA ? FMW_SET_TUNABLE : vr == VR_F ? FMW_SET_INPUT : FMW_SET_NEVER;
    if (fmw_may_set(fi, REAL_NAMES[vr], kind) != fmi2OK) return fmi2Error;
    switch (vr) {
    case VR_X: o->x = value; break;
    case VR_V: o->v = value; break;
    case VR_OMEGA:
        if (!(value > 0)) {
            fmw_log(fi, fmi2Error, "omega = %g: the natural frequency must be > 0", value);
            return fmi2Error;
        }
        o->omega = value;
        break;
    case VR_ZETA:
        if (!(value >= 0)) {
            fmw_log(fi, fmi2Error, "zeta = %g: the damping ratio must be >= 0", value);
            return fmi2Error;
        }
        o->zeta = value;
        break;
    default: o->F = value; break;
    }
    return fmi2OK;
}

static fmi2Status get_integer(FmwInstance *fi, const void *m, fmi2ValueReference vr, int *value) {
    if (vr != VR_CROSSINGS) {
        fmw_log(fi, fmi2Error, "no Integer variable has value reference %u", (unsigned)vr);
        return fmi2Error;
    }
    *value = ((const Oscillator *)m)->crossings;
    return fmi2OK;
}

static fmi2Status set_integer(FmwInstance *fi, void *m, fmi2ValueReference vr, int value) {
    (void)m;
    (void)value;
    if (vr != VR_CROSSINGS) {
        fmw_log(fi, fmi2Error, "no Integer variable has value reference %u", (unsigned)vr);
        return fmi2Error;
    }
    return fmw_may_set(fi, "crossings", FMW_SET_NEVER);
}

static fmi2Status get_boolean(FmwInstance *fi, const void *m, fmi2ValueReference vr, int *value) {
    if (vr != VR_POSITIVE) {
        fmw_log(fi, fmi2Error, "no Boolean variable has value reference %u", (unsigned)vr);
        return fmi2Error;
    }
    *value = ((const Oscillator *)m)->positive;
    return fmi2OK;
}

static fmi2Status set_boolean(FmwInstance *fi, void *m, fmi2ValueReference vr, int value) {
    (void)m;
    (void)value;
    if (vr != VR_POSITIVE) {
        fmw_log(fi, fmi2Error, "no Boolean variable has value reference %u", (unsigned)vr);
        return fmi2Error;
    }
    return fmw_may_set(fi, "positive", FMW_SET_NEVER);
}

const FmwModel fmw_model = {
    .state_version = 1,
    .model_size = sizeof(Oscillator),
    .n_states = 2,
    .n_event_indicators = 1,
    .instantiate = instantiate,
    .exit_init = exit_init,
    .do_step = do_step,
    .get_states = get_states,
    .set_states = set_states,
    .derivatives = derivatives,
    .event_indicators = event_indicators,
    .event_update = event_update,
    .get_real = get_real,
    .set_real = set_real,
    .get_integer = get_integer,
    .set_integer = set_integer,
    .get_boolean = get_boolean,
    .set_boolean = set_boolean,
    /* no serialize callbacks: the serialized state is the data block; reset: zero, then instantiate */
};
