/* How the FMUs exchange values: initialization and one communication step. Mirrors cosim/coupling.py
   (exchange, initialize, Jacobi.step, GaussSeidel.step, _causal_pass); the connections, their order and
   which are extrapolated are the run description's, written from coupling.CONNECTIONS, EXTRAPOLATED and
   ORDER. Every FMU gets one fmi2SetReal with all its inputs and one read of all its outputs per step. */
#include <string.h>

#include "master.h"

/* The Python evaluates value + 0.5 * (value - previous) as two roundings; no fused multiply-add here either,
   so that the extrapolated inputs, and with them every result, are the Python master's to the last bit. */
#ifdef __clang__      /* gcc contracts nothing under -std=c99 */
#pragma STDC FP_CONTRACT OFF
#endif

/* coupling.Wiring.exchange: set `target`'s inputs from the outputs connected to them; given the outputs of the step
   before (`previous`), the extrapolated ones (the wheel speeds) to mid-step, else as read. */
static int exchange(CmRun *run, size_t target, const double *outputs, const double *previous, double t) {
    CmComponent *c = &run->fmus[target];
    size_t k;
    for (k = 0; k < run->n_conn; k++) {
        const CmConnection *e = &run->conn[k];
        size_t at;
        double value;
        if (e->dst != target) continue;
        at = run->fmus[e->src].offset + e->out;
        value = outputs[at];
        if (e->extrapolated && previous) value += 0.5 * (value - previous[at]);
        c->in_value[e->input] = value;
    }
    if (!c->n_in) return 0;              /* Component.set_inputs: no call for an FMU without inputs */
    return cm_set_reals(run, c, t, "fmi2SetReal", c->n_in, c->in_vr, c->in_value);
}

static int read_one(CmRun *run, size_t k, double t, double *outputs) {
    return cm_read(run, &run->fmus[k], t, outputs + run->fmus[k].offset);
}

/* coupling.Wiring.read_all: every FMU's outputs at t, in ORDER. */
static int read_all(CmRun *run, double t, double *outputs) {
    size_t k;
    int status = 0;
    for (k = 0; k < run->n_fmus && !status; k++) status = read_one(run, k, t, outputs);
    return status;
}

/* coupling.initialize: set up, enter initialization, parameters, the causal initialization (each FMU, in
   ORDER, starts from its inputs' initial values), exit; o->current gets the outputs at t = 0. */
int cm_initialize(CmRun *run, CmOutputs *o) {
    size_t k;
    int status = 0;
    for (k = 0; k < run->n_fmus && !status; k++) {
        CmComponent *c = &run->fmus[k];
        double since = cm_clock();
        status = cm_check(run, c, 0.0, "fmi2SetupExperiment",
                          c->setup_experiment(c->instance, fmi2False, 0.0, 0.0, fmi2True, run->t_end), since);
        if (status) break;
        since = cm_clock();
        status = cm_check(run, c, 0.0, "fmi2EnterInitializationMode", c->enter_initialization_mode(c->instance),
                          since);
    }
    for (k = 0; k < run->n_groups && !status; k++) {
        const CmParameterGroup *g = &run->groups[k];
        status = cm_set_reals(run, &run->fmus[g->fmu], 0.0, "fmi2SetReal (parameters)", g->count,
                              run->param_vr + g->first, run->param_value + g->first);
    }
    if (!status) status = read_all(run, 0.0, o->current);
    for (k = 0; k < run->n_fmus && !status; k++) {
        status = exchange(run, k, o->current, NULL, 0.0);
        if (!status) status = read_one(run, k, 0.0, o->current);
    }
    for (k = 0; k < run->n_fmus && !status; k++) {
        CmComponent *c = &run->fmus[k];
        double since = cm_clock();
        status = cm_check(run, c, 0.0, "fmi2ExitInitializationMode", c->exit_initialization_mode(c->instance),
                          since);
    }
    if (!status) status = read_all(run, 0.0, o->current);
    if (!status) memcpy(o->previous, o->current, run->n_outputs * sizeof *o->current);  /* GaussSeidel.__init__ */
    return status;
}

/* coupling.Jacobi.step: every FMU reads the others' outputs at t_k, then all step; outputs into o->next. */
static int jacobi_step(CmRun *run, CmOutputs *o, double t) {
    size_t k;
    int status = 0;
    for (k = 0; k < run->n_fmus && !status; k++) status = exchange(run, k, o->current, NULL, t);
    for (k = 0; k < run->n_fmus && !status; k++) status = cm_do_step(run, &run->fmus[k], t, run->h);
    return status ? status : read_all(run, t + run->h, o->next);
}

/* coupling._causal_pass: in ORDER, each FMU fed the outputs of those that stepped before it (o->next starts
   as the outputs at t_k), the extrapolated inputs from o->previous (t_{k-1}). */
static int causal_pass(CmRun *run, CmOutputs *o, double t) {
    size_t k;
    int status = 0;
    memcpy(o->next, o->current, run->n_outputs * sizeof *o->next);
    for (k = 0; k < run->n_fmus && !status; k++) {
        status = exchange(run, k, o->next, o->previous, t);
        if (!status) status = cm_do_step(run, &run->fmus[k], t, run->h);
        if (!status) status = read_one(run, k, t + run->h, o->next);
    }
    return status;
}

/* One communication step from t: o->current becomes the outputs at t + h (GaussSeidel.step keeps those at t
   as o->previous). On a failure o->current stays the outputs at t, which the master records. */
int cm_step(CmRun *run, CmOutputs *o, double t) {
    double *spare;
    int status = run->jacobi ? jacobi_step(run, o, t) : causal_pass(run, o, t);
    if (status) return status;
    spare = o->previous;
    o->previous = o->current;
    o->current = o->next;
    o->next = spare;
    return 0;
}
