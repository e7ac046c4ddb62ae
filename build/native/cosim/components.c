/* The FMU instances: loading, instantiation, the guarded and timed FMI calls, the log.
   Mirrors cosim/components.py (Component, recording_callbacks, _log_tail, call, read, do_step, close). */
#ifndef _WIN32
#define _POSIX_C_SOURCE 199309L      /* clock_gettime */
#endif
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmw_library.h"
#include "master.h"

static const char *const STATUS[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};

double cm_clock(void) {
#ifdef _WIN32
    LARGE_INTEGER now, frequency;
    QueryPerformanceCounter(&now);
    QueryPerformanceFrequency(&frequency);
    return (double)now.QuadPart / (double)frequency.QuadPart;
#else
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)now.tv_sec + 1e-9 * (double)now.tv_nsec;
#endif
}

static const char *status_name(int status) {
    return status >= 0 && status <= 5 ? STATUS[status] : "an unknown status";
}

static char *copy_text(const char *text) {
    size_t n = strlen(text ? text : "") + 1;
    char *out = malloc(n);
    if (out) memcpy(out, text ? text : "", n);
    return out;
}

/* The logger of components.recording_callbacks: every message is kept (here the last CM_LOG_KEEP, all a
   failure message shows). The message is kept as the FMU passed it, unformatted: FMPy's logger type has no
   variadic arguments and records the format itself, and the failure messages are to be the same. */
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    CmComponent *c = (CmComponent *)env;
    CmLogEntry *slot;
    (void)instance;
    (void)category;
    if (!c) return;
    slot = &c->log[c->n_logged % CM_LOG_KEEP];
    free(slot->message);
    slot->message = copy_text(message);
    slot->status = (int)status;
    c->n_logged++;
}

/* components._log_tail: "[Status] message; ..." of the last messages, oldest first. */
static void log_tail(const CmComponent *c, char *out, size_t size) {
    size_t first = c->n_logged > CM_LOG_KEEP ? c->n_logged - CM_LOG_KEEP : 0, k, used = 0;
    out[0] = '\0';
    if (c->n_logged == 0) {
        snprintf(out, size, "(no log messages)");
        return;
    }
    for (k = first; k < c->n_logged && used < size; k++) {
        const CmLogEntry *e = &c->log[k % CM_LOG_KEEP];
        int n = snprintf(out + used, size - used, "%s[%s] %s", k > first ? "; " : "", status_name(e->status),
                         e->message ? e->message : "");
        if (n < 0) break;
        used += (size_t)n;
    }
}

/* Component.call's failure: "<fmu> FMU failed at t = <t> s: <call> returned <status>. FMU log: <tail>". */
static void failure(CmRun *run, const CmComponent *c, double t, const char *what, const char *returned) {
    char tail[CM_MESSAGE_SIZE / 2];
    log_tail(c, tail, sizeof tail);
    snprintf(run->message, sizeof run->message, "%s FMU failed at t = %.6g s: %s returned %s. FMU log: %s",
             c->name, t, what, returned, tail);
}

/* The end of a guarded call begun at `since` (cm_clock()): its time counts in busy_s; Discard, Error,
   Fatal (anything worse than Warning, as FMPy raises) is the run's failure. 0 or CM_EXIT_FMU_FAILED. */
int cm_check(CmRun *run, CmComponent *c, double t, const char *what, fmi2Status status, double since) {
    c->busy_s += cm_clock() - since;
    if (status <= fmi2Warning) return 0;
    failure(run, c, t, what, status_name((int)status));
    return CM_EXIT_FMU_FAILED;
}

static int load_function(CmRun *run, CmComponent *c, const char *name, void *slot) {
    void *p = symbol(c->lib, name);
    if (!p) {
        snprintf(run->message, sizeof run->message, "%s FMU: %s is missing from %s", c->name, name, c->library);
        return CM_EXIT_SYSTEM;
    }
    memcpy(slot, &p, sizeof p);      /* object to function pointer, without the cast C99 leaves undefined */
    return 0;
}

static int load(CmRun *run, CmComponent *c) {
    char why[1024];
    int status = 0;
    if (!(c->lib = open_library(c->library))) {
        snprintf(run->message, sizeof run->message, "%s FMU: cannot load %s: %s", c->name, c->library,
                 library_error(why, sizeof why));
        return CM_EXIT_SYSTEM;
    }
    if (!status) status = load_function(run, c, "fmi2Instantiate", &c->instantiate);
    if (!status) status = load_function(run, c, "fmi2FreeInstance", &c->free_instance);
    if (!status) status = load_function(run, c, "fmi2SetupExperiment", &c->setup_experiment);
    if (!status) status = load_function(run, c, "fmi2EnterInitializationMode", &c->enter_initialization_mode);
    if (!status) status = load_function(run, c, "fmi2ExitInitializationMode", &c->exit_initialization_mode);
    if (!status) status = load_function(run, c, "fmi2Terminate", &c->terminate);
    if (!status) status = load_function(run, c, "fmi2SetReal", &c->set_real);
    if (!status) status = load_function(run, c, "fmi2GetReal", &c->get_real);
    if (!status) status = load_function(run, c, "fmi2GetBoolean", &c->get_boolean);
    if (!status) status = load_function(run, c, "fmi2GetInteger", &c->get_integer);
    if (!status) status = load_function(run, c, "fmi2DoStep", &c->do_step);
    return status;
}

/* Component.__init__: load the binary, instantiate for Co-Simulation (not visible, logging off). */
int cm_instantiate(CmRun *run, CmComponent *c) {
    double since;
    int status = load(run, c);
    if (status) return status;
    c->in_value = calloc(c->n_in + 1, sizeof *c->in_value);
    c->bool_buf = calloc(c->n_bool + 1, sizeof *c->bool_buf);
    c->int_buf = calloc(c->n_int + 1, sizeof *c->int_buf);
    if (!c->in_value || !c->bool_buf || !c->int_buf) {
        snprintf(run->message, sizeof run->message, "%s FMU: out of memory", c->name);
        return CM_EXIT_SYSTEM;
    }
    c->callbacks.logger = logger;
    c->callbacks.allocateMemory = calloc;
    c->callbacks.freeMemory = free;
    c->callbacks.stepFinished = NULL;
    c->callbacks.componentEnvironment = c;
    since = cm_clock();
    c->instance = c->instantiate(c->name, fmi2CoSimulation, c->guid, c->resources, &c->callbacks, fmi2False,
                                 fmi2False);
    c->busy_s += cm_clock() - since;
    if (!c->instance) {
        failure(run, c, 0.0, "fmi2Instantiate", "NULL");
        return CM_EXIT_FMU_FAILED;
    }
    return 0;
}

/* Component.close: terminate and free (their statuses ignored: closing after a failure must not hide it). */
void cm_close(CmComponent *c) {
    size_t k;
    if (c->instance) {
        c->terminate(c->instance);
        c->free_instance(c->instance);
        c->instance = NULL;
    }
    if (c->lib) close_library(c->lib);
    c->lib = NULL;
    for (k = 0; k < CM_LOG_KEEP; k++) {
        free(c->log[k].message);
        c->log[k].message = NULL;
    }
    free(c->in_value);
    free(c->bool_buf);
    free(c->int_buf);
    c->in_value = NULL;
    c->bool_buf = NULL;
    c->int_buf = NULL;
}

/* Component.read_into: every output at t, one fmi2GetReal (and one fmi2GetBoolean, fmi2GetInteger when the
   FMU has such outputs) into `outputs` (this FMU's slice of the row: Reals, then Booleans, then Integers). */
int cm_read(CmRun *run, CmComponent *c, double t, double *outputs) {
    double since = cm_clock();
    size_t k;
    int status = cm_check(run, c, t, "fmi2GetReal", c->get_real(c->instance, c->real_vr, c->n_real, outputs), since);
    if (!status && c->n_bool) {
        since = cm_clock();
        status = cm_check(run, c, t, "fmi2GetBoolean", c->get_boolean(c->instance, c->bool_vr, c->n_bool, c->bool_buf),
                          since);
        for (k = 0; k < c->n_bool; k++) outputs[c->n_real + k] = (double)c->bool_buf[k];
    }
    if (!status && c->n_int) {
        since = cm_clock();
        status = cm_check(run, c, t, "fmi2GetInteger", c->get_integer(c->instance, c->int_vr, c->n_int, c->int_buf),
                          since);
        for (k = 0; k < c->n_int; k++) outputs[c->n_real + c->n_bool + k] = (double)c->int_buf[k];
    }
    return status;
}

/* Component.set_reals: one fmi2SetReal of `n` values. */
int cm_set_reals(CmRun *run, CmComponent *c, double t, const char *what, size_t n, const fmi2ValueReference *vr,
                 const double *values) {
    double since = cm_clock();
    return cm_check(run, c, t, what, c->set_real(c->instance, vr, n, values), since);
}

/* Component.do_step: one fmi2DoStep from t over h (noSetFMUStatePriorToCurrentPoint true, as FMPy's default). */
int cm_do_step(CmRun *run, CmComponent *c, double t, double h) {
    double since = cm_clock();
    return cm_check(run, c, t, "fmi2DoStep", c->do_step(c->instance, t, h, fmi2True), since);
}
