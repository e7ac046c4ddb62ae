/* Driver.fmu, native: the FmwModel of the shared FMI 2 wrapper (build/native/fmi2/fmw_model.h) over the C driver
 * (build/native/gnt_driver/model.c). Co-Simulation only: the driver is a sampled controller, one command per
 * communication step, with nothing to integrate. It behaves as the Python slave (fmu_packaging/driver_slave.py
 * on slave_base.py), which is its specification:
 *
 *   - variables: the Python backend's value references, names and rules (driver_fmu_data.h);
 *   - parameters (controller.*) are checked at fmi2ExitInitializationMode with the driver file's messages
 *     (checks.c); a problem is fmi2Error there and the instance goes to the error state (fmi2Reset starts again);
 *   - fmi2DoStep(t, h) reads the measurements at t, computes the torque commands held over [t, t + h]
 *     (Driver.command) and advances the driver (Driver.advance); inputs are checked first (finite, within their
 *     declared bounds): a bad one is fmi2Error naming it, the step is not taken and the instance stays usable;
 *   - outputs are computed when read after a change (ProjectSlave._outputs_dirty), from the last valid inputs:
 *     before the first step the command is that of the inputs as set now (it moves the route progress as the
 *     Python's does), after it the command of the last step; v_ref is the cycle's at the driver's time;
 *   - a step whose outputs are not finite is undone (the state before it) and is fmi2Error naming them;
 *   - FMU states hold the parameters, inputs, the driver's state and the last command: step, save, step,
 *     restore, step gives identical bits; the wrapper refuses a state of another build or format. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "driver_fmu.h"

#define STATE_MAGIC 0x56524447u      /* "GDRV" */
#define TEXT 512

static const driver_fmu_data_t *const D = &driver_fmu_data;

enum { OUT_TAU_R, OUT_TAU_L, OUT_V_REF, OUT_DISTANCE };     /* gnt_driver.variables.OUTPUTS order */
enum { IN_V, IN_W, IN_X, IN_Y, IN_PSI };                     /* INPUTS order */

/* ------------------------------------------------------------------ instance */

static fmi2Status instantiate(FmwInstance *fi, void *m)
{
    DriverFmu *f = (DriverFmu *)m;
    (void)fi;
    memcpy(f->gain, D->defaults, sizeof f->gain);     /* the block comes zeroed: inputs 0, start time 0 */
    return fmi2OK;
}

static fmi2Status setup(FmwInstance *fi, void *m, double start_time, double tolerance, double stop_time)
{
    (void)fi;
    (void)tolerance;          /* nothing is integrated */
    (void)stop_time;
    ((DriverFmu *)m)->start_time = start_time;
    return fmi2OK;
}

/* DriverSlave._build: validate the parameters, a new driver at the start time; fmi2Error after logging why. */
static fmi2Status build(FmwInstance *fi, DriverFmu *f)
{
    f->built = 0;
    f->out_valid = 0;
    if (driver_check_parameters(fi, f->gain) > 0)
        return fmi2Error;
    gnt_driver_init(&f->driver, &D->tables, f->gain);
    f->driver.state.time = f->start_time;
    f->has_command = 0;
    f->built = 1;
    return fmi2OK;
}

static fmi2Status exit_init(FmwInstance *fi, void *m)
{
    DriverFmu *f = (DriverFmu *)m;
    return f->built ? fmi2OK : build(fi, f);     /* outputs read in initialization mode built it already */
}

/* ------------------------------------------------------------------ outputs */

/* DriverSlave._compute_outputs from the driver and the last valid inputs. */
static void compute_outputs(DriverFmu *f)
{
    const double *u = f->u_valid;
    double a_ref;
    if (f->has_command) {
        f->out[OUT_TAU_R] = f->command[0];
        f->out[OUT_TAU_L] = f->command[1];
    } else {                  /* before the first step: from the inputs as they are set now */
        gnt_driver_command(&f->driver, u[IN_V], u[IN_X], u[IN_Y], u[IN_PSI], u[IN_W], &f->out[OUT_TAU_R],
                           &f->out[OUT_TAU_L]);
    }
    gnt_driver_reference_speed(&f->driver, f->driver.state.time, f->driver.state.distance, &f->out[OUT_V_REF],
                               &a_ref);
    f->out[OUT_DISTANCE] = f->driver.state.distance;
    f->cycle_done = f->driver.state.finished;
    f->out_valid = 1;
}

/* ProjectSlave._update_outputs, which every read runs first once something changed: the driver is built on
   demand (initialization mode), the outputs computed. fmi2Error when the parameters are invalid. */
static fmi2Status refresh(FmwInstance *fi, DriverFmu *f)
{
    if (f->out_valid)
        return fmi2OK;
    if (!f->built && build(fi, f) != fmi2OK)
        return fmi2Error;
    compute_outputs(f);
    return fmi2OK;
}

static fmi2Status not_available(FmwInstance *fi, const char *name)
{
    fmw_log(fi, fmi2Error, "%s not available: the model is not built (its parameters are invalid, see the earlier "
            "messages)", name);
    return fmi2Error;
}

/* ------------------------------------------------------------------ Co-Simulation */

static int bad_inputs(FmwInstance *fi, const DriverFmu *f, double t)
{
    char text[TEXT];
    int k, bad = 0;
    for (k = 0; k < DRIVER_N_INPUTS; k++)
        if (driver_input_problem(k, f->u_set[k], text, sizeof text)) {
            fmw_log(fi, fmi2Error, "at t = %.9g s: input %s; the step is not taken", t, text);
            bad++;
        }
    return bad;
}

typedef struct {
    gnt_driver_snapshot driver;
    int has_command;
    double command[2];
} step_start;

/* DriverSlave._model_state / _restore_model_state */
static void save(const DriverFmu *f, step_start *s)
{
    gnt_driver_get_state(&f->driver, &s->driver);
    s->has_command = f->has_command;
    memcpy(s->command, f->command, sizeof s->command);
}

static void restore(DriverFmu *f, const step_start *s)
{
    gnt_driver_set_state(&f->driver, &s->driver);
    f->has_command = s->has_command;
    memcpy(f->command, s->command, sizeof f->command);
    f->out_valid = 0;
}

/* The non-finite outputs as "name = value, ..." into buf; their number. */
static int non_finite_outputs(const DriverFmu *f, char *buf, size_t len)
{
    char value[40];
    size_t used = 0;
    int k, bad = 0;
    buf[0] = '\0';
    for (k = 0; k < DRIVER_N_OUTPUTS; k++)
        if (!isfinite(f->out[k]) && used < len) {
            used += (size_t)snprintf(buf + used, len - used, "%s%s = %s", bad ? ", " : "", D->output_names[k],
                                     fmw_py_repr(f->out[k], value, sizeof value));
            bad++;
        }
    return bad;
}

static fmi2Status do_step(FmwInstance *fi, void *m, double t, double h, int *terminate)
{
    DriverFmu *f = (DriverFmu *)m;
    const double *u = f->u_valid;
    char text[TEXT];
    step_start before;
    (void)terminate;          /* the driver never ends a run: cycle_done says the cycle has ended */
    if (bad_inputs(fi, f, t)) {
        fmw_refuse(fi);
        return fmi2Error;
    }
    if (!f->built && build(fi, f) != fmi2OK)      /* stepping is built (exit_init); a guard, no output update */
        return fmi2Error;
    memcpy(f->u_valid, f->u_set, sizeof f->u_valid);
    save(f, &before);
    gnt_driver_command(&f->driver, u[IN_V], u[IN_X], u[IN_Y], u[IN_PSI], u[IN_W], &f->command[0], &f->command[1]);
    gnt_driver_advance(&f->driver, h, u[IN_V]);
    f->has_command = 1;
    compute_outputs(f);
    if (non_finite_outputs(f, text, sizeof text)) {
        fmw_log(fi, fmi2Error, "at t = %.9g s: the step gave non-finite outputs (%s); the step is undone and not "
                "taken", t, text);
        restore(f, &before);
        fmw_refuse(fi);
        return fmi2Error;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------ variables */

enum { K_INPUT, K_OUTPUT, K_BOOLEAN, K_PARAMETER, K_NONE };

static int kind_of(fmi2ValueReference vr, int *index)
{
    if (vr < D->vr_outputs) return *index = (int)vr, K_INPUT;
    if (vr < D->vr_boolean) return *index = (int)(vr - D->vr_outputs), K_OUTPUT;
    if (vr == D->vr_boolean) return *index = 0, K_BOOLEAN;
    if (vr >= D->vr_parameters && vr < D->vr_parameters + GNT_N_GAINS)
        return *index = (int)(vr - D->vr_parameters), K_PARAMETER;
    return *index = -1, K_NONE;
}

static fmi2Status unknown(FmwInstance *fi, const char *type, fmi2ValueReference vr)
{
    fmw_log(fi, fmi2Error, "no %s variable has value reference %u", type, (unsigned)vr);
    return fmi2Error;
}

/* Never fmi2OK with a non-finite output: before the first step the command for the inputs as set can be NaN
   (a driver file whose cycle starts with a jump); a step giving one is undone (do_step). */
static fmi2Status non_finite_output(FmwInstance *fi, const char *name, double value)
{
    char text[40];
    fmw_log(fi, fmi2Error, "output %s = %s is not finite (the driver's command for the inputs as set)", name,
            fmw_py_repr(value, text, sizeof text));
    return fmi2Error;
}

/* Every read updates the outputs first, as ProjectSlave._get does (also when an input is read). */
static fmi2Status get_real(FmwInstance *fi, const void *m, fmi2ValueReference vr, double *value)
{
    DriverFmu *f = (DriverFmu *)m;          /* reading may build the driver and fills the output cache */
    const fmi2Status s = refresh(fi, f);
    int k;
    switch (kind_of(vr, &k)) {
    case K_INPUT: *value = f->u_set[k]; return s;
    case K_PARAMETER: *value = f->gain[k]; return s;
    case K_OUTPUT:
        *value = f->out[k];
        if (s != fmi2OK)
            return not_available(fi, D->output_names[k]);
        return isfinite(*value) ? fmi2OK : non_finite_output(fi, D->output_names[k], *value);
    default: return unknown(fi, "Real", vr);
    }
}

static fmi2Status get_boolean(FmwInstance *fi, const void *m, fmi2ValueReference vr, int *value)
{
    DriverFmu *f = (DriverFmu *)m;
    const fmi2Status s = refresh(fi, f);
    int k;
    if (kind_of(vr, &k) != K_BOOLEAN)
        return unknown(fi, "Boolean", vr);
    *value = f->cycle_done;
    return s == fmi2OK ? s : not_available(fi, D->output_names[DRIVER_N_OUTPUTS]);
}

static fmi2Status set_real(FmwInstance *fi, void *m, fmi2ValueReference vr, double value)
{
    DriverFmu *f = (DriverFmu *)m;
    char text[TEXT];
    int k;
    f->out_valid = 0;                      /* ProjectSlave._set: the outputs are recomputed at the next read */
    switch (kind_of(vr, &k)) {
    case K_INPUT:
        if (fmw_may_set(fi, D->inputs[k].name, FMW_SET_INPUT) != fmi2OK)
            return fmi2Error;
        f->u_set[k] = value;
        if (!driver_input_problem(k, value, text, sizeof text))
            f->u_valid[k] = value;         /* outputs see a valid input at once */
        return fmi2OK;
    case K_PARAMETER:
        if (fmw_may_set(fi, D->parameters[k].name, FMW_SET_EXACT) != fmi2OK)
            return fmi2Error;
        f->gain[k] = value;
        f->built = 0;                      /* rebuilt, and validated, from the new values */
        return fmi2OK;
    case K_OUTPUT: return fmw_may_set(fi, D->output_names[k], FMW_SET_NEVER);
    default: return unknown(fi, "Real", vr);
    }
}

static fmi2Status set_boolean(FmwInstance *fi, void *m, fmi2ValueReference vr, int value)
{
    int k;
    (void)m;
    (void)value;
    if (kind_of(vr, &k) != K_BOOLEAN)
        return unknown(fi, "Boolean", vr);
    return fmw_may_set(fi, D->output_names[DRIVER_N_OUTPUTS], FMW_SET_NEVER);
}

/* ------------------------------------------------------------------ FMU state */

/* Layout (native byte order; state_version versions it):
     magic n_gains n_inputs flags (u32 x 4): flags = built | has_command << 1 | finished << 2
     route_index saturated (i32 x 2)
     gain[n_gains] u_set[n_inputs] u_valid[n_inputs] start_time time distance integral error command[2] (f64) */
#define STATE_DOUBLES (GNT_N_GAINS + 2 * DRIVER_N_INPUTS + 7)
#define STATE_BYTES (16 + 8 + 8 * STATE_DOUBLES)

static size_t state_size(const void *m)
{
    (void)m;
    return STATE_BYTES;
}

static void serialize(const void *m, unsigned char *p)
{
    const DriverFmu *f = (const DriverFmu *)m;
    const gnt_driver_state *st = &f->driver.state;
    const uint32_t head[4] = {STATE_MAGIC, GNT_N_GAINS, DRIVER_N_INPUTS,
                              (uint32_t)(f->built | f->has_command << 1 | st->finished << 2)};
    const int32_t counts[2] = {st->route_index, f->driver.saturated};
    const double scalars[7] = {f->start_time, st->time, st->distance, st->integral, f->driver.error,
                               f->command[0], f->command[1]};
    memcpy(p, head, sizeof head);
    p += sizeof head;
    memcpy(p, counts, sizeof counts);
    p += sizeof counts;
    memcpy(p, f->gain, sizeof f->gain);
    p += sizeof f->gain;
    memcpy(p, f->u_set, sizeof f->u_set);
    p += sizeof f->u_set;
    memcpy(p, f->u_valid, sizeof f->u_valid);
    p += sizeof f->u_valid;
    memcpy(p, scalars, sizeof scalars);
}

/* The saved driver: rebuilt from its parameter values (valid: they were built), then its state. */
static fmi2Status restore_built(FmwInstance *fi, DriverFmu *f, uint32_t flags, const int32_t counts[2],
                                const double scalars[7])
{
    gnt_driver_snapshot s;
    if (build(fi, f) != fmi2OK)
        return fmi2Error;
    s.time = scalars[1];
    s.distance = scalars[2];
    s.integral = scalars[3];
    s.route_index = counts[0];
    s.finished = (int)(flags >> 2 & 1u);
    s.error = scalars[4];
    s.saturated = counts[1];
    gnt_driver_set_state(&f->driver, &s);
    f->has_command = (int)(flags >> 1 & 1u);
    f->command[0] = scalars[5];
    f->command[1] = scalars[6];
    return fmi2OK;
}

static fmi2Status deserialize(FmwInstance *fi, void *m, const unsigned char *in, size_t size)
{
    DriverFmu *f = (DriverFmu *)m;
    const int max_index = D->tables.n_route > 1 ? D->tables.n_route - 2 : 0;
    uint32_t head[4];
    int32_t counts[2];
    double scalars[7];
    if (size != STATE_BYTES) {
        fmw_log(fi, fmi2Error, "the serialized driver state has %lu bytes, this driver's has %lu", (unsigned long)size,
                (unsigned long)STATE_BYTES);
        return fmi2Error;
    }
    memcpy(head, in, sizeof head);
    memcpy(counts, in + sizeof head, sizeof counts);
    if (head[0] != STATE_MAGIC || head[1] != GNT_N_GAINS || head[2] != DRIVER_N_INPUTS || head[3] > 7u ||
        counts[0] < 0 || counts[0] > max_index || counts[1] < -1 || counts[1] > 1) {
        fmw_log(fi, fmi2Error, "not a serialized state of this driver (route index %ld, saturation %ld)",
                (long)counts[0], (long)counts[1]);
        return fmi2Error;
    }
    in += sizeof head + sizeof counts;
    memcpy(f->gain, in, sizeof f->gain);
    in += sizeof f->gain;
    memcpy(f->u_set, in, sizeof f->u_set);
    in += sizeof f->u_set;
    memcpy(f->u_valid, in, sizeof f->u_valid);
    in += sizeof f->u_valid;
    memcpy(scalars, in, sizeof scalars);
    f->start_time = scalars[0];
    f->out_valid = 0;
    if (!(head[3] & 1u)) {                /* saved before the driver was built */
        f->built = 0;
        return fmi2OK;
    }
    return restore_built(fi, f, head[3], counts, scalars);
}

const FmwModel fmw_model = {
    .state_version = 1,
    .model_size = sizeof(DriverFmu),
    .instantiate = instantiate,
    .setup = setup,
    .exit_init = exit_init,
    .do_step = do_step,
    .get_real = get_real,
    .set_real = set_real,
    .get_boolean = get_boolean,
    .set_boolean = set_boolean,
    .state_size = state_size,
    .serialize = serialize,
    .deserialize = deserialize,
    .nonfinite_reals = 1,
};
