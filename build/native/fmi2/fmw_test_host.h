/* What the project's small C test hosts share (build/native/fmi2/example/host.c,
   build/native/gnt_vehicle/host.c): loading an FMU's library on Linux and Windows (fmw_library.h, shared with the
   co-simulation master build/native/cosim/), a logger that counts
   errors, the FMI functions loaded once (FmwHostApi) and the CHECK macro of their main(). A test tool, never part of an FMU. */
#ifndef FMW_TEST_HOST_H
#define FMW_TEST_HOST_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#include "fmw_library.h"

static int errors_logged;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list ap;
    (void)env;
    if (status == fmi2Error) errors_logged++;
    fprintf(stderr, "[%s %d %s] ", name ? name : "?", (int)status, category ? category : "?");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

/* The FMI 2 functions the hosts call, loaded once by fmw_host_load (the wrapper exports both interfaces'
   functions in every native FMU, so all are there). */
typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *state_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
    fmi2EnterEventModeTYPE *enter_event;
    fmi2NewDiscreteStatesTYPE *new_discrete;
    fmi2EnterContinuousTimeModeTYPE *enter_cont;
    fmi2SetTimeTYPE *set_time;
    fmi2SetContinuousStatesTYPE *set_states;
    fmi2GetContinuousStatesTYPE *get_states;
    fmi2GetDerivativesTYPE *derivatives;
    fmi2GetEventIndicatorsTYPE *indicators;
    fmi2GetNominalsOfContinuousStatesTYPE *nominals;
} FmwHostApi;

/* Load every function of FmwHostApi from lib: 0, or 2 after naming the first one missing. */
static int fmw_host_load(void *lib, FmwHostApi *api) {
    struct { const char *name; void **slot; } table[] = {
        {"fmi2Instantiate", (void **)&api->instantiate},
        {"fmi2FreeInstance", (void **)&api->free_instance},
        {"fmi2SetupExperiment", (void **)&api->setup},
        {"fmi2EnterInitializationMode", (void **)&api->enter_init},
        {"fmi2ExitInitializationMode", (void **)&api->exit_init},
        {"fmi2SetReal", (void **)&api->set_real},
        {"fmi2GetReal", (void **)&api->get_real},
        {"fmi2GetInteger", (void **)&api->get_integer},
        {"fmi2GetBoolean", (void **)&api->get_boolean},
        {"fmi2DoStep", (void **)&api->do_step},
        {"fmi2Terminate", (void **)&api->terminate},
        {"fmi2GetFMUstate", (void **)&api->get_state},
        {"fmi2SetFMUstate", (void **)&api->set_state},
        {"fmi2FreeFMUstate", (void **)&api->free_state},
        {"fmi2SerializedFMUstateSize", (void **)&api->state_size},
        {"fmi2SerializeFMUstate", (void **)&api->serialize},
        {"fmi2DeSerializeFMUstate", (void **)&api->deserialize},
        {"fmi2EnterEventMode", (void **)&api->enter_event},
        {"fmi2NewDiscreteStates", (void **)&api->new_discrete},
        {"fmi2EnterContinuousTimeMode", (void **)&api->enter_cont},
        {"fmi2SetTime", (void **)&api->set_time},
        {"fmi2SetContinuousStates", (void **)&api->set_states},
        {"fmi2GetContinuousStates", (void **)&api->get_states},
        {"fmi2GetDerivatives", (void **)&api->derivatives},
        {"fmi2GetEventIndicators", (void **)&api->indicators},
        {"fmi2GetNominalsOfContinuousStates", (void **)&api->nominals},
    };
    size_t k;
    for (k = 0; k < sizeof table / sizeof table[0]; k++) {
        void *p = symbol(lib, table[k].name);
        if (!p) { fprintf(stderr, "missing %s\n", table[k].name); return 2; }
        memcpy(table[k].slot, &p, sizeof p);
    }
    return 0;
}

#define CHECK(call)                                                             \
    do {                                                                        \
        fmi2Status s_ = (call);                                                 \
        if (s_ != fmi2OK) { fprintf(stderr, "%s -> %d\n", #call, (int)s_); return 3; } \
    } while (0)

#endif
