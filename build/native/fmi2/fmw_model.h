/* The model interface behind the project's shared FMI 2.0 wrapper (fmw_fmi2.c).

   A native FMU of this project is fmw_fmi2.c (all fmi2* functions: argument checks, the FMI state
   machine, logging, FMU states and their serialization) plus one model source that defines

       const FmwModel fmw_model = { ... };

   the sizes and callbacks below. The model keeps everything in its data block (model_size bytes,
   zeroed and owned by the wrapper, one per instance), so instances are independent: nothing of the
   model or of the wrapper lives in mutable global or static storage.

   The build (fmu_packaging/native_toolchain.py) defines, for fmw_fmi2.c:
     FMW_MODEL_IDENTIFIER  "<modelIdentifier>" of modelDescription.xml
     FMW_GUID              "<guid>" of modelDescription.xml (fmi2Instantiate refuses any other)
     FMW_BUILD_TAG         a digest of the sources: a serialized FMU state of another build is refused

   Callbacks return fmi2OK, fmi2Warning, fmi2Discard or fmi2Error (fmi2Fatal is taken as fmi2Error)
   and log the reason with fmw_log() before they return anything but fmi2OK. Value references are
   checked by the model (one call per value); the wrapper has checked the instance, the pointers, the
   array sizes and the FMI state already. */
#ifndef FMW_MODEL_H
#define FMW_MODEL_H

#include <stddef.h>
#include "fmi2Functions.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct FmwInstance FmwInstance;     /* the wrapper's instance, opaque to the model */

/* Who may set a variable when (FMI 2.0 section 3.2.3 and 4.2.4): fmw_may_set() checks the current
   state against the kind and logs an error when the environment may not set it now. */
typedef enum {
    FMW_SET_EXACT,            /* fixed parameter, or start value of a state with initial="exact":
                                 instantiated and initialization mode */
    FMW_SET_TUNABLE,          /* tunable parameter: also event mode (ME) and between steps (CS) */
    FMW_SET_INPUT,            /* continuous input: also continuous-time mode (ME) */
    FMW_SET_NEVER             /* calculated variables, outputs without start value: never */
} FmwSetKind;

typedef struct {
    unsigned state_version;          /* layout version of the model's part of a serialized state */
    size_t model_size;               /* bytes of the model's data block */
    size_t n_states;                 /* continuous states (Model Exchange) */
    size_t n_event_indicators;

    /* start values (called after fmi2Instantiate, and by fmi2Reset on a zeroed block) */
    fmi2Status (*instantiate)(FmwInstance *fi, void *m);
    /* optional: fmi2SetupExperiment's arguments (tolerance < 0: not defined; stop_time < start: none) */
    fmi2Status (*setup)(FmwInstance *fi, void *m, double start_time, double tolerance, double stop_time);
    /* optional: fmi2ExitInitializationMode: check parameters, compute calculated values */
    fmi2Status (*exit_init)(FmwInstance *fi, void *m);

    /* Co-Simulation: advance from t to t + h (t is the current time); set *terminate to ask the
       environment to stop (the wrapper then returns fmi2Discard and reports fmi2Terminated) */
    fmi2Status (*do_step)(FmwInstance *fi, void *m, double t, double h, int *terminate);

    /* Model Exchange */
    fmi2Status (*get_states)(FmwInstance *fi, const void *m, double x[]);
    fmi2Status (*set_states)(FmwInstance *fi, void *m, const double x[]);
    fmi2Status (*derivatives)(FmwInstance *fi, const void *m, double t, double dx[]);
    fmi2Status (*event_indicators)(FmwInstance *fi, const void *m, double t, double z[]);
    /* optional: one pass of fmi2NewDiscreteStates (info comes zeroed: no new iteration, no next event) */
    fmi2Status (*event_update)(FmwInstance *fi, void *m, double t, fmi2EventInfo *info);
    /* optional: nominal values of the states (default 1) */
    fmi2Status (*nominals)(FmwInstance *fi, const void *m, double x_nominal[]);

    /* variables, one value at a time (NULL: the model has no variable of that type) */
    fmi2Status (*get_real)(FmwInstance *fi, const void *m, fmi2ValueReference vr, double *value);
    fmi2Status (*set_real)(FmwInstance *fi, void *m, fmi2ValueReference vr, double value);
    fmi2Status (*get_integer)(FmwInstance *fi, const void *m, fmi2ValueReference vr, int *value);
    fmi2Status (*set_integer)(FmwInstance *fi, void *m, fmi2ValueReference vr, int value);
    fmi2Status (*get_boolean)(FmwInstance *fi, const void *m, fmi2ValueReference vr, int *value);
    fmi2Status (*set_boolean)(FmwInstance *fi, void *m, fmi2ValueReference vr, int value);

    /* optional serialized state of the model's part (NULL: the data block's bytes, for a model whose
       block holds no pointers). deserialize checks size and content and logs why it refuses. */
    size_t (*state_size)(const void *m);
    void (*serialize)(const void *m, unsigned char *out);
    fmi2Status (*deserialize)(FmwInstance *fi, void *m, const unsigned char *in, size_t size);

    /* optional: fmi2Reset (default: free, zero the block, instantiate) and fmi2FreeInstance */
    fmi2Status (*reset)(FmwInstance *fi, void *m);
    void (*free)(FmwInstance *fi, void *m);

    /* 1: fmi2SetReal hands NaN and infinite values to set_real (the model checks them where its rules say,
       e.g. inputs at the next step, parameters at fmi2ExitInitializationMode, naming the variable);
       0 (default): the wrapper refuses them */
    int nonfinite_reals;
} FmwModel;

extern const FmwModel fmw_model;      /* defined by the model source */

/* Helpers for the model's callbacks. */
typedef enum { FMW_LOG_EVENTS = 1u, FMW_LOG_WARNING = 2u, FMW_LOG_DISCARD = 4u, FMW_LOG_ERROR = 8u } FmwCategory;

/* printf-like; the message reaches the environment's logger prefixed with the FMI function being
   served ("fmi2SetReal: ...") and with '%' and '#' escaped as FMI asks (the message is a format).
   Errors, discards and warnings are always passed on; events only when the environment enabled
   debug logging (fmi2Instantiate's loggingOn, fmi2SetDebugLogging). */
void fmw_log(const FmwInstance *fi, fmi2Status status, const char *fmt, ...)
#if defined __GNUC__
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* fmi2OK when the environment may set a variable of this kind now; else logs and returns fmi2Error */
fmi2Status fmw_may_set(const FmwInstance *fi, const char *name, FmwSetKind kind);
double fmw_time(const FmwInstance *fi);
/* From a callback about to return fmi2Error: the call changed nothing (bad inputs at a step, a step refused
   for its work limit), so the instance is not put into the error state and the environment may go on. */
void fmw_refuse(FmwInstance *fi);
/* From do_step that sets *terminate or returns fmi2Discard: the step ended (the model's state is) at t,
   which becomes the FMU's time and fmi2LastSuccessfulTime (default: t + h on terminate, the step's start
   on a discard). */
void fmw_step_end(FmwInstance *fi, double t);
int fmw_is_model_exchange(const FmwInstance *fi);
const char *fmw_instance_name(const FmwInstance *fi);

#ifdef __cplusplus
}
#endif
#endif
