/* The FMI 2.0 functions of every native FMU of this project, for Model Exchange and Co-Simulation,
   in front of the model interface of fmw_model.h (in the manner of the Modelica Reference-FMUs'
   fmi2Functions.c).

   - No mutable global or static storage: each instance holds its callbacks, name, state machine,
     logging settings and model data, so instances are independent and may be used from different
     threads (one thread at a time per instance, as FMI requires).
   - Every function checks its instance (NULL, or not an instance of this wrapper: fmi2Error without
     a message, as there is no logger to call), its pointers, array sizes and values, and the FMI
     state it may be called in. A bad argument or call sequence returns fmi2Error with a message and
     leaves the instance as it was; a failure of the model's computation (initialization, a step,
     the derivatives, an event) returns fmi2Error and puts the instance into the error state, which
     fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance leave (FMI 2.0.5). fmi2Fatal is never returned.
   - FMU states are serialized blobs (fmi2GetFMUstate makes one, fmi2SerializeFMUstate copies it):
     a header with magic, format version, model identifier, GUID and build tag, the wrapper's and
     the model's parts and an FNV-1a checksum. A blob of another model, build or format, or a
     damaged one, is refused with fmi2Error. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fmw_model.h"

#if !defined FMW_MODEL_IDENTIFIER || !defined FMW_GUID || !defined FMW_BUILD_TAG
#error "define FMW_MODEL_IDENTIFIER, FMW_GUID and FMW_BUILD_TAG (fmu_packaging/native_toolchain.py does)"
#endif

#define INSTANCE_MAGIC 0x464D5749u      /* "FMWI" */
#define FREED_MAGIC 0x66726565u         /* "free" */
#define STATE_MAGIC 0x464D5753u         /* "FMWS" */
#define BLOB_MAGIC "GNTFMU2S"           /* 8 bytes, first of a serialized state */
#define BLOB_FORMAT 1u
#define MESSAGE_SIZE 1024

/* the FMI 2.0 states a function may be called in (one bit each) */
enum {
    M_INSTANTIATED = 1u << 0, M_INIT = 1u << 1, M_EVENT = 1u << 2, M_CONT = 1u << 3,
    M_STEP_COMPLETE = 1u << 4, M_STEP_FAILED = 1u << 5, M_TERMINATED = 1u << 6, M_ERROR = 1u << 7
};
#define M_ANY 0xFFu
#define M_GET (M_INIT | M_EVENT | M_CONT | M_STEP_COMPLETE | M_STEP_FAILED | M_TERMINATED | M_ERROR)
#define M_SET (M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_STEP_COMPLETE)
#define M_STATE_FUNCTIONS M_ANY
#define M_STATUS (M_STEP_COMPLETE | M_STEP_FAILED | M_TERMINATED | M_ERROR)

enum { ANY_TYPE = 0, ME_ONLY = 1, CS_ONLY = 2 };

struct FmwInstance {
    unsigned magic;
    fmi2CallbackFunctions cb;           /* a copy: the environment's struct need not outlive the call */
    char *name;
    fmi2Type type;
    unsigned mode;
    unsigned debug;                     /* FMW_LOG_EVENTS when debug logging of events is on */
    const char *function;               /* the FMI function being served, for messages */
    double time, start_time, stop_time, tolerance, last_successful_time;
    int stop_defined, tolerance_defined, terminated;
    int refused;                        /* fmw_refuse() during the current call: an error that changed nothing */
    double step_end;                    /* fmw_step_end() during the current fmi2DoStep (NaN: not called) */
    void *m;                            /* the model's data block */
};

typedef struct {
    unsigned magic;
    size_t capacity, size;
    unsigned char bytes[];              /* the serialized state */
} FmwState;

/* the first four are the categories messages are sent under; "logStatusFatal" (nothing is ever fatal) and
   "logAll" (= logEvents, all messages) are accepted by fmi2SetDebugLogging, as model descriptions that list
   pythonfmu's categories name them */
static const char *const CATEGORIES[] = {"logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                         "logStatusFatal", "logAll"};
#define N_CATEGORIES (sizeof CATEGORIES / sizeof CATEGORIES[0])

/* ------------------------------------------------------------------ logging */

static const char *mode_name(unsigned mode) {
    switch (mode) {
    case M_INSTANTIATED: return "instantiated";
    case M_INIT: return "initialization mode";
    case M_EVENT: return "event mode";
    case M_CONT: return "continuous-time mode";
    case M_STEP_COMPLETE: return "step complete";
    case M_STEP_FAILED: return "step failed";
    case M_TERMINATED: return "terminated";
    case M_ERROR: return "error state";
    default: return "unknown state";
    }
}

static void vlog(const FmwInstance *fi, fmi2Status status, const char *fmt, va_list ap) {
    char raw[MESSAGE_SIZE], escaped[2 * MESSAGE_SIZE + 1];
    const char *category;
    size_t n = 0, i;
    int used;
    if (!fi || !fi->cb.logger) return;
    if (status == fmi2OK && !(fi->debug & FMW_LOG_EVENTS)) return;
    used = snprintf(raw, sizeof raw, "%s: ", fi->function ? fi->function : "fmi2");
    if (used < 0 || (size_t)used >= sizeof raw) used = 0;
    vsnprintf(raw + used, sizeof raw - (size_t)used, fmt, ap);
    for (i = 0; raw[i] && n + 2 < sizeof escaped; i++) {   /* the message is a format: '%' and '#' doubled */
        if (raw[i] == '%' || raw[i] == '#') escaped[n++] = raw[i];
        escaped[n++] = raw[i];
    }
    escaped[n] = '\0';
    switch (status) {
    case fmi2OK: category = CATEGORIES[0]; break;
    case fmi2Warning: category = CATEGORIES[1]; break;
    case fmi2Discard: category = CATEGORIES[2]; break;
    default: category = CATEGORIES[3]; status = fmi2Error; break;
    }
    fi->cb.logger(fi->cb.componentEnvironment, fi->name, status, category, escaped);
}

void fmw_log(const FmwInstance *fi, fmi2Status status, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(fi, status, fmt, ap);
    va_end(ap);
}

static fmi2Status fail(const FmwInstance *fi, const char *fmt, ...)
#if defined __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static fmi2Status fail(const FmwInstance *fi, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(fi, fmi2Error, fmt, ap);
    va_end(ap);
    return fmi2Error;
}

double fmw_time(const FmwInstance *fi) { return fi->time; }
void fmw_refuse(FmwInstance *fi) { fi->refused = 1; }
void fmw_step_end(FmwInstance *fi, double t) { fi->step_end = t; }
int fmw_is_model_exchange(const FmwInstance *fi) { return fi->type == fmi2ModelExchange; }
const char *fmw_instance_name(const FmwInstance *fi) { return fi->name; }

fmi2Status fmw_may_set(const FmwInstance *fi, const char *name, FmwSetKind kind) {
    unsigned allowed;
    const char *what;
    switch (kind) {
    case FMW_SET_EXACT:
        allowed = M_INSTANTIATED | M_INIT;
        what = "it can be set only before fmi2ExitInitializationMode";
        break;
    case FMW_SET_TUNABLE:
        allowed = M_INSTANTIATED | M_INIT | M_EVENT | M_STEP_COMPLETE;
        what = "a tunable parameter is set before fmi2ExitInitializationMode, in event mode or between steps";
        break;
    case FMW_SET_INPUT:
        allowed = M_SET;
        what = "an input is set before fmi2ExitInitializationMode, in event or continuous-time mode or between steps";
        break;
    default:
        return fail(fi, "'%s' is calculated by the FMU: it cannot be set", name);
    }
    if (fi->mode & allowed) return fmi2OK;
    return fail(fi, "'%s' cannot be set in %s: %s", name, mode_name(fi->mode), what);
}

/* ------------------------------------------------------------------ checks */

/* The instance, when c is one of ours that may call `function` now; else NULL (logged when possible). */
static FmwInstance *enter(fmi2Component c, const char *function, unsigned allowed, int type) {
    FmwInstance *fi = (FmwInstance *)c;
    if (!fi || fi->magic != INSTANCE_MAGIC) return NULL;
    fi->function = function;
    if (type == ME_ONLY && fi->type != fmi2ModelExchange) {
        fail(fi, "a Model Exchange function, but the instance was instantiated for Co-Simulation");
        return NULL;
    }
    if (type == CS_ONLY && fi->type != fmi2CoSimulation) {
        fail(fi, "a Co-Simulation function, but the instance was instantiated for Model Exchange");
        return NULL;
    }
    if (!(fi->mode & allowed)) {
        fail(fi, "not allowed in %s%s", mode_name(fi->mode),
             fi->mode == M_ERROR ? " (after an error: fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance)" : "");
        return NULL;
    }
    return fi;
}

static int arrays(const FmwInstance *fi, size_t n, const void *vr, const void *value) {
    if (n == 0) return 1;
    if (!vr) { fail(fi, "vr is NULL with nvr = %lu", (unsigned long)n); return 0; }
    if (!value) { fail(fi, "value is NULL with nvr = %lu", (unsigned long)n); return 0; }
    return 1;
}

static int sized(const FmwInstance *fi, const char *what, size_t n, size_t expected, const void *array) {
    if (n != expected) {
        fail(fi, "%s: %lu given, the model has %lu", what, (unsigned long)n, (unsigned long)expected);
        return 0;
    }
    if (n > 0 && !array) { fail(fi, "%s: the array is NULL", what); return 0; }
    return 1;
}

/* A model callback's status; fmi2Fatal or anything unknown counts as fmi2Error. A failed computation
   (fatal != 0) puts the instance into the error state. */
static fmi2Status model_status(FmwInstance *fi, fmi2Status s, int fatal) {
    if (s != fmi2OK && s != fmi2Warning && s != fmi2Discard) s = fmi2Error;
    if (s == fmi2Error && fatal && !fi->refused) fi->mode = M_ERROR;
    fi->refused = 0;
    return s;
}

static fmi2Status worse(fmi2Status a, fmi2Status b) { return b > a ? b : a; }

/* ------------------------------------------------------------------ common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    FmwInstance *fi = enter(c, "fmi2SetDebugLogging", M_ANY, ANY_TYPE);
    size_t i, k;
    if (!fi) return fmi2Error;
    if (nCategories > 0 && !categories) return fail(fi, "categories is NULL with nCategories = %lu", (unsigned long)nCategories);
    for (i = 0; i < nCategories; i++) {
        if (!categories[i]) return fail(fi, "categories[%lu] is NULL", (unsigned long)i);
        for (k = 0; k < N_CATEGORIES && strcmp(categories[i], CATEGORIES[k]) != 0; k++) {}
        if (k == N_CATEGORIES)
            return fail(fi, "unknown log category '%s' (logEvents, logStatusWarning, logStatusDiscard, "
                        "logStatusError, logStatusFatal, logAll)", categories[i]);
    }
    if (nCategories == 0) {
        fi->debug = loggingOn ? FMW_LOG_EVENTS : 0;
        return fmi2OK;
    }
    for (i = 0; i < nCategories; i++)     /* status messages are always passed on; events on request */
        if (strcmp(categories[i], "logEvents") == 0 || strcmp(categories[i], "logAll") == 0)
            fi->debug = loggingOn ? FMW_LOG_EVENTS : 0;
    return fmi2OK;
}

static void release(FmwInstance *fi) {
    fmi2CallbackFreeMemory release_memory = fi->cb.freeMemory;
    fi->magic = FREED_MAGIC;
    if (fi->m) release_memory(fi->m);
    if (fi->name) release_memory(fi->name);
    release_memory(fi);
}

static void clear_run(FmwInstance *fi) {
    fi->mode = M_INSTANTIATED;
    fi->time = fi->start_time = fi->last_successful_time = 0.0;
    fi->stop_time = fi->tolerance = 0.0;
    fi->stop_defined = fi->tolerance_defined = fi->terminated = 0;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    FmwInstance probe, *fi;
    const FmwModel *model = &fmw_model;
    size_t length;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions) return NULL;                       /* no logger to tell */
    memset(&probe, 0, sizeof probe);                   /* logs until the instance exists */
    probe.cb = *functions;
    probe.name = (char *)(instanceName && *instanceName ? instanceName : "?");
    probe.function = "fmi2Instantiate";
    if (!functions->allocateMemory || !functions->freeMemory) {
        fail(&probe, "the callbacks allocateMemory and freeMemory are required");
        return NULL;
    }
    if (!instanceName || !*instanceName) { fail(&probe, "instanceName is NULL or empty"); return NULL; }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        fail(&probe, "fmuType %d is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)", (int)fmuType);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, FMW_GUID) != 0) {
        fail(&probe, "GUID %s is not this FMU's %s (a modelDescription.xml of another build?)",
             fmuGUID ? fmuGUID : "(NULL)", FMW_GUID);
        return NULL;
    }
    if (fmuType == fmi2CoSimulation ? !model->do_step
                                    : !model->get_states || !model->set_states || !model->derivatives ||
                                      (model->n_event_indicators > 0 && !model->event_indicators)) {
        fail(&probe, "the model does not implement %s", fmuType == fmi2CoSimulation ? "Co-Simulation" : "Model Exchange");
        return NULL;
    }
    fi = (FmwInstance *)functions->allocateMemory(1, sizeof *fi);
    if (!fi) { fail(&probe, "out of memory"); return NULL; }
    memset(fi, 0, sizeof *fi);
    fi->cb = *functions;
    fi->function = "fmi2Instantiate";
    length = strlen(instanceName);
    fi->name = (char *)functions->allocateMemory(length + 1, 1);
    fi->m = functions->allocateMemory(1, model->model_size ? model->model_size : 1);
    fi->magic = INSTANCE_MAGIC;
    if (!fi->name || !fi->m) {
        fail(&probe, "out of memory");
        release(fi);
        return NULL;
    }
    memcpy(fi->name, instanceName, length + 1);
    memset(fi->m, 0, model->model_size ? model->model_size : 1);
    fi->type = fmuType;
    fi->debug = loggingOn ? FMW_LOG_EVENTS : 0;
    clear_run(fi);
    if (model->instantiate && model_status(fi, model->instantiate(fi, fi->m), 0) == fmi2Error) {
        if (model->free) model->free(fi, fi->m);
        release(fi);
        return NULL;
    }
    fmw_log(fi, fmi2OK, "instantiated for %s (build %s)",
            fmuType == fmi2CoSimulation ? "Co-Simulation" : "Model Exchange", FMW_BUILD_TAG);
    return fi;
}

void fmi2FreeInstance(fmi2Component c) {
    FmwInstance *fi = enter(c, "fmi2FreeInstance", M_ANY, ANY_TYPE);
    if (!fi) return;
    if (fmw_model.free) fmw_model.free(fi, fi->m);
    release(fi);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    FmwInstance *fi = enter(c, "fmi2SetupExperiment", M_INSTANTIATED, ANY_TYPE);
    if (!fi) return fmi2Error;
    if (toleranceDefined && !(isfinite(tolerance) && tolerance > 0))
        return fail(fi, "tolerance %g is not a positive number", tolerance);
    if (!isfinite(startTime)) return fail(fi, "startTime is not finite");
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        return fail(fi, "stopTime %.17g is not a number >= startTime %.17g", stopTime, startTime);
    if (fmw_model.setup) {
        fmi2Status s = model_status(fi, fmw_model.setup(fi, fi->m, startTime, toleranceDefined ? tolerance : -1.0,
                                                        stopTimeDefined ? stopTime : startTime - 1.0), 0);
        if (s == fmi2Error || s == fmi2Discard) return fmi2Error;
    }
    fi->tolerance_defined = toleranceDefined != 0;
    fi->tolerance = tolerance;
    fi->stop_defined = stopTimeDefined != 0;
    fi->stop_time = stopTime;
    fi->start_time = fi->time = fi->last_successful_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    FmwInstance *fi = enter(c, "fmi2EnterInitializationMode", M_INSTANTIATED, ANY_TYPE);
    if (!fi) return fmi2Error;
    fi->mode = M_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    FmwInstance *fi = enter(c, "fmi2ExitInitializationMode", M_INIT, ANY_TYPE);
    fmi2Status s = fmi2OK;
    if (!fi) return fmi2Error;
    if (fmw_model.exit_init) {
        s = model_status(fi, fmw_model.exit_init(fi, fi->m), 1);
        if (s == fmi2Discard) { fi->mode = M_ERROR; s = fmi2Error; }
        if (s == fmi2Error) return s;
    }
    fi->mode = fi->type == fmi2ModelExchange ? M_EVENT : M_STEP_COMPLETE;
    fi->last_successful_time = fi->time;
    return s;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    FmwInstance *fi = enter(c, "fmi2Terminate", M_EVENT | M_CONT | M_STEP_COMPLETE | M_STEP_FAILED, ANY_TYPE);
    if (!fi) return fmi2Error;
    fi->mode = M_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    FmwInstance *fi = enter(c, "fmi2Reset", M_ANY, ANY_TYPE);
    fmi2Status s = fmi2OK;
    if (!fi) return fmi2Error;
    clear_run(fi);
    if (fmw_model.reset) {
        s = model_status(fi, fmw_model.reset(fi, fi->m), 1);
    } else {
        if (fmw_model.free) fmw_model.free(fi, fi->m);
        memset(fi->m, 0, fmw_model.model_size ? fmw_model.model_size : 1);
        if (fmw_model.instantiate) s = model_status(fi, fmw_model.instantiate(fi, fi->m), 1);
    }
    if (s == fmi2Discard) { fi->mode = M_ERROR; s = fmi2Error; }
    return s;
}

/* ------------------------------------------------------------------ variables */

#define GETTER(NAME, FTYPE, CTYPE, FIELD, TYPENAME)                                                        \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, FTYPE value[]) {            \
        FmwInstance *fi = enter(c, #NAME, M_GET, ANY_TYPE);                                                 \
        fmi2Status status = fmi2OK;                                                                        \
        size_t i;                                                                                          \
        if (!fi || !arrays(fi, nvr, vr, value)) return fmi2Error;                                          \
        for (i = 0; i < nvr; i++) {                                                                        \
            CTYPE v = 0;                                                                                   \
            fmi2Status s = fmw_model.FIELD ? model_status(fi, fmw_model.FIELD(fi, fi->m, vr[i], &v), 0)    \
                                           : fail(fi, "no " TYPENAME " variable has value reference %u",   \
                                                  (unsigned)vr[i]);                                        \
            value[i] = (FTYPE)v;    /* also on an error: a model may say why and still give a value */     \
            status = worse(status, s);                                                                     \
        }                                                                                                  \
        return status;                                                                                     \
    }

GETTER(fmi2GetReal, fmi2Real, double, get_real, "Real")
GETTER(fmi2GetInteger, fmi2Integer, int, get_integer, "Integer")
GETTER(fmi2GetBoolean, fmi2Boolean, int, get_boolean, "Boolean")

#define SETTER(NAME, FTYPE, FIELD, TYPENAME, CHECK, CONVERT)                                               \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const FTYPE value[]) {      \
        FmwInstance *fi = enter(c, #NAME, M_SET, ANY_TYPE);                                                 \
        fmi2Status status = fmi2OK;                                                                        \
        size_t i;                                                                                          \
        if (!fi || !arrays(fi, nvr, vr, value)) return fmi2Error;                                          \
        for (i = 0; i < nvr; i++) {                                                                        \
            fmi2Status s;                                                                                  \
            CHECK                                                                                          \
            s = fmw_model.FIELD ? model_status(fi, fmw_model.FIELD(fi, fi->m, vr[i], CONVERT(value[i])), 0) \
                                : fail(fi, "no " TYPENAME " variable has value reference %u", (unsigned)vr[i]); \
            if (s == fmi2Error || s == fmi2Discard) return s;                                              \
            status = worse(status, s);                                                                     \
        }                                                                                                  \
        return status;                                                                                     \
    }

#define FINITE_CHECK                                                                                       \
    if (!fmw_model.nonfinite_reals && !isfinite(value[i]))                                                 \
        return fail(fi, "value[%lu] for value reference %u is not finite", (unsigned long)i, (unsigned)vr[i]);
#define NO_CHECK
#define AS_IS(x) (x)
#define AS_BOOLEAN(x) ((x) ? 1 : 0)

SETTER(fmi2SetReal, fmi2Real, set_real, "Real", FINITE_CHECK, AS_IS)
SETTER(fmi2SetInteger, fmi2Integer, set_integer, "Integer", NO_CHECK, AS_IS)
SETTER(fmi2SetBoolean, fmi2Boolean, set_boolean, "Boolean", NO_CHECK, AS_BOOLEAN)

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    FmwInstance *fi = enter(c, "fmi2GetString", M_GET, ANY_TYPE);
    if (!fi || !arrays(fi, nvr, vr, value)) return fmi2Error;
    if (nvr > 0) return fail(fi, "no String variable has value reference %u", (unsigned)vr[0]);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    FmwInstance *fi = enter(c, "fmi2SetString", M_SET, ANY_TYPE);
    if (!fi || !arrays(fi, nvr, vr, value)) return fmi2Error;
    if (nvr > 0) return fail(fi, "no String variable has value reference %u", (unsigned)vr[0]);
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    FmwInstance *fi = enter(c, "fmi2GetDirectionalDerivative", M_ANY, ANY_TYPE);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    if (!fi) return fmi2Error;
    return fail(fi, "not provided (providesDirectionalDerivative=\"false\")");
}

/* ------------------------------------------------------------------ FMU states */

static void put_u32(unsigned char *p, uint32_t v) {
    int i;
    for (i = 0; i < 4; i++) p[i] = (unsigned char)(v >> (8 * i));
}
static void put_u64(unsigned char *p, uint64_t v) {
    int i;
    for (i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i));
}
static void put_f64(unsigned char *p, double v) {
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    put_u64(p, bits);
}
static uint32_t get_u32(const unsigned char *p) {
    uint32_t v = 0;
    int i;
    for (i = 3; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}
static uint64_t get_u64(const unsigned char *p) {
    uint64_t v = 0;
    int i;
    for (i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}
static double get_f64(const unsigned char *p) {
    uint64_t bits = get_u64(p);
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
}
static uint64_t fnv1a(const unsigned char *p, size_t n) {
    uint64_t h = 14695981039346656037ull;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 1099511628211ull; }
    return h;
}

/* Layout: magic[8] format:u32 state_version:u32 (len:u32 bytes)x3 [identifier guid tag]
           type:u32 mode:u32 flags:u32 time start stop tolerance last:f64x5 model_len:u64 model[]
           checksum:u64 (FNV-1a of all bytes before it). Little-endian. */
static const char *const IDENTITY[3] = {FMW_MODEL_IDENTIFIER, FMW_GUID, FMW_BUILD_TAG};
#define WRAPPER_PART (3 * 4 + 5 * 8 + 8)

static size_t header_size(void) {
    size_t n = 8 + 4 + 4, k;
    for (k = 0; k < 3; k++) n += 4 + strlen(IDENTITY[k]);
    return n;
}

static size_t model_part_size(const FmwInstance *fi) {
    return fmw_model.state_size ? fmw_model.state_size(fi->m) : fmw_model.model_size;
}

static size_t blob_size(const FmwInstance *fi) { return header_size() + WRAPPER_PART + model_part_size(fi) + 8; }

static void write_blob(const FmwInstance *fi, unsigned char *out, size_t size) {
    unsigned char *p = out;
    size_t k, model_size = model_part_size(fi);
    memcpy(p, BLOB_MAGIC, 8); p += 8;
    put_u32(p, BLOB_FORMAT); p += 4;
    put_u32(p, fmw_model.state_version); p += 4;
    for (k = 0; k < 3; k++) {
        size_t len = strlen(IDENTITY[k]);
        put_u32(p, (uint32_t)len); p += 4;
        memcpy(p, IDENTITY[k], len); p += len;
    }
    put_u32(p, (uint32_t)fi->type); p += 4;
    put_u32(p, fi->mode); p += 4;
    put_u32(p, (uint32_t)(fi->stop_defined | fi->tolerance_defined << 1 | fi->terminated << 2)); p += 4;
    put_f64(p, fi->time); p += 8;
    put_f64(p, fi->start_time); p += 8;
    put_f64(p, fi->stop_time); p += 8;
    put_f64(p, fi->tolerance); p += 8;
    put_f64(p, fi->last_successful_time); p += 8;
    put_u64(p, (uint64_t)model_size); p += 8;
    if (fmw_model.serialize) fmw_model.serialize(fi->m, p);
    else memcpy(p, fi->m, model_size);
    p += model_size;
    put_u64(p, fnv1a(out, (size_t)(p - out)));
    (void)size;
}

/* Checks a blob; on success model_part and model_size locate the model's part. Logs why it refuses. */
static int check_blob(const FmwInstance *fi, const unsigned char *in, size_t size,
                      const unsigned char **model_part, size_t *model_size) {
    static const char *const what[3] = {"model", "GUID", "build"};
    const unsigned char *p = in, *end = in + size;
    size_t k;
    uint64_t length;
    if (size < 8 + 8 || memcmp(in, BLOB_MAGIC, 8) != 0) {
        fail(fi, "not a serialized FMU state of this project's native FMUs (no " BLOB_MAGIC " header)");
        return 0;
    }
    p += 8;
    if (get_u32(p) != BLOB_FORMAT) {
        fail(fi, "serialized state format %u, this FMU reads format %u", (unsigned)get_u32(p), BLOB_FORMAT);
        return 0;
    }
    p += 4;
    if (get_u32(p) != fmw_model.state_version) {
        fail(fi, "serialized by model state version %u, this FMU has version %u", (unsigned)get_u32(p),
             fmw_model.state_version);
        return 0;
    }
    p += 4;
    for (k = 0; k < 3; k++) {
        size_t len, ours = strlen(IDENTITY[k]);
        if ((size_t)(end - p) < 4) goto truncated;
        len = get_u32(p); p += 4;
        if ((size_t)(end - p) < len) goto truncated;
        if (len != ours || memcmp(p, IDENTITY[k], len) != 0) {
            char theirs[81];                   /* foreign bytes: printable ASCII only in the message */
            size_t i, shown = len < 80 ? len : 80;
            for (i = 0; i < shown; i++) theirs[i] = p[i] >= 0x20 && p[i] < 0x7F ? (char)p[i] : '?';
            theirs[shown] = '\0';
            fail(fi, "the state was serialized by %s '%s%s', this FMU is %s '%s'", what[k], theirs,
                 len > shown ? "..." : "", what[k], IDENTITY[k]);
            return 0;
        }
        p += len;
    }
    if ((size_t)(end - p) < WRAPPER_PART + 8) goto truncated;
    length = get_u64(p + WRAPPER_PART - 8);
    if (length != (uint64_t)(size_t)(end - p) - WRAPPER_PART - 8) {
        fail(fi, "the serialized state has %lu bytes, its header says %lu", (unsigned long)size,
             (unsigned long)(header_size() + WRAPPER_PART + length + 8));
        return 0;
    }
    if (fnv1a(in, size - 8) != get_u64(end - 8)) {
        fail(fi, "the serialized state is damaged (checksum mismatch)");
        return 0;
    }
    if (get_u32(p) != (uint32_t)fi->type) {
        fail(fi, "a state of a %s instance cannot be set in a %s instance",
             get_u32(p) == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation",
             fi->type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
        return 0;
    }
    switch (get_u32(p + 4)) {
    case M_INSTANTIATED: case M_INIT: case M_EVENT: case M_CONT: case M_STEP_COMPLETE: case M_STEP_FAILED:
    case M_TERMINATED: case M_ERROR: break;
    default: fail(fi, "the serialized state has an unknown FMI state %u", (unsigned)get_u32(p + 4)); return 0;
    }
    if (!fmw_model.deserialize && length != fmw_model.model_size) {
        fail(fi, "the model part has %lu bytes, this model has %lu", (unsigned long)length,
             (unsigned long)fmw_model.model_size);
        return 0;
    }
    *model_part = p + WRAPPER_PART;
    *model_size = (size_t)length;
    return 1;
truncated:
    fail(fi, "the serialized state is truncated (%lu bytes)", (unsigned long)size);
    return 0;
}

static fmi2Status apply_blob(FmwInstance *fi, const unsigned char *in, size_t size) {
    const unsigned char *model_part, *p = in + header_size();
    size_t model_size;
    unsigned flags;
    if (!check_blob(fi, in, size, &model_part, &model_size)) return fmi2Error;
    if (fmw_model.deserialize) {
        fmi2Status s = model_status(fi, fmw_model.deserialize(fi, fi->m, model_part, model_size), 0);
        if (s == fmi2Error || s == fmi2Discard) return fmi2Error;
    } else {
        memcpy(fi->m, model_part, model_size);
    }
    fi->mode = get_u32(p + 4);
    flags = get_u32(p + 8);
    fi->stop_defined = (flags & 1u) != 0;
    fi->tolerance_defined = (flags & 2u) != 0;
    fi->terminated = (flags & 4u) != 0;
    fi->time = get_f64(p + 12);
    fi->start_time = get_f64(p + 20);
    fi->stop_time = get_f64(p + 28);
    fi->tolerance = get_f64(p + 36);
    fi->last_successful_time = get_f64(p + 44);
    return fmi2OK;
}

static FmwState *state_of(const FmwInstance *fi, fmi2FMUstate state) {
    FmwState *s = (FmwState *)state;
    if (!s) { fail(fi, "FMUstate is NULL"); return NULL; }
    if (s->magic != STATE_MAGIC) { fail(fi, "FMUstate is not a state of this FMU (or was freed)"); return NULL; }
    return s;
}

static FmwState *new_state(const FmwInstance *fi, size_t size) {
    FmwState *s = (FmwState *)fi->cb.allocateMemory(1, sizeof(FmwState) + size);
    if (!s) { fail(fi, "out of memory for an FMU state of %lu bytes", (unsigned long)size); return NULL; }
    s->magic = STATE_MAGIC;
    s->capacity = s->size = size;
    return s;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    FmwInstance *fi = enter(c, "fmi2GetFMUstate", M_STATE_FUNCTIONS, ANY_TYPE);
    FmwState *s;
    size_t size;
    if (!fi) return fmi2Error;
    if (!FMUstate) return fail(fi, "FMUstate is NULL");
    size = blob_size(fi);
    if (*FMUstate) {                         /* a state this instance returned before: reused */
        if (!(s = state_of(fi, *FMUstate))) return fmi2Error;
        if (s->capacity < size) {
            FmwState *bigger = new_state(fi, size);
            if (!bigger) return fmi2Error;
            s->magic = FREED_MAGIC;
            fi->cb.freeMemory(s);
            s = bigger;
        }
    } else if (!(s = new_state(fi, size))) {
        return fmi2Error;
    }
    s->size = size;
    write_blob(fi, s->bytes, size);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    FmwInstance *fi = enter(c, "fmi2SetFMUstate", M_STATE_FUNCTIONS, ANY_TYPE);
    FmwState *s;
    if (!fi || !(s = state_of(fi, FMUstate))) return fmi2Error;
    return apply_blob(fi, s->bytes, s->size);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    FmwInstance *fi = enter(c, "fmi2FreeFMUstate", M_STATE_FUNCTIONS, ANY_TYPE);
    FmwState *s;
    if (!fi) return fmi2Error;
    if (!FMUstate) return fail(fi, "FMUstate is NULL");
    if (!*FMUstate) return fmi2OK;
    if (!(s = state_of(fi, *FMUstate))) return fmi2Error;
    s->magic = FREED_MAGIC;
    fi->cb.freeMemory(s);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    FmwInstance *fi = enter(c, "fmi2SerializedFMUstateSize", M_STATE_FUNCTIONS, ANY_TYPE);
    FmwState *s;
    if (!fi) return fmi2Error;
    if (!size) return fail(fi, "size is NULL");
    if (!(s = state_of(fi, FMUstate))) return fmi2Error;
    *size = s->size;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    FmwInstance *fi = enter(c, "fmi2SerializeFMUstate", M_STATE_FUNCTIONS, ANY_TYPE);
    FmwState *s;
    if (!fi || !(s = state_of(fi, FMUstate))) return fmi2Error;
    if (!serializedState) return fail(fi, "serializedState is NULL");
    if (size < s->size)
        return fail(fi, "the buffer has %lu bytes, the state needs %lu (fmi2SerializedFMUstateSize)",
                    (unsigned long)size, (unsigned long)s->size);
    memcpy(serializedState, s->bytes, s->size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    FmwInstance *fi = enter(c, "fmi2DeSerializeFMUstate", M_STATE_FUNCTIONS, ANY_TYPE);
    const unsigned char *model_part;
    size_t model_size;
    FmwState *s;
    if (!fi) return fmi2Error;
    if (!serializedState) return fail(fi, "serializedState is NULL");
    if (!FMUstate) return fail(fi, "FMUstate is NULL");
    if (!check_blob(fi, (const unsigned char *)serializedState, size, &model_part, &model_size)) return fmi2Error;
    if (!(s = new_state(fi, size))) return fmi2Error;     /* *FMUstate is not read: it may be uninitialized */
    memcpy(s->bytes, serializedState, size);
    *FMUstate = s;
    return fmi2OK;
}

/* ------------------------------------------------------------------ Model Exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    FmwInstance *fi = enter(c, "fmi2EnterEventMode", M_EVENT | M_CONT, ME_ONLY);
    if (!fi) return fmi2Error;
    fi->mode = M_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo) {
    FmwInstance *fi = enter(c, "fmi2NewDiscreteStates", M_EVENT, ME_ONLY);
    fmi2Status s = fmi2OK;
    if (!fi) return fmi2Error;
    if (!eventInfo) return fail(fi, "eventInfo is NULL");
    memset(eventInfo, 0, sizeof *eventInfo);
    if (fmw_model.event_update) {
        s = model_status(fi, fmw_model.event_update(fi, fi->m, fi->time, eventInfo), 1);
        if (s == fmi2Error) return s;
    }
    if (eventInfo->terminateSimulation) fi->terminated = 1;
    return s;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    FmwInstance *fi = enter(c, "fmi2EnterContinuousTimeMode", M_EVENT, ME_ONLY);
    if (!fi) return fmi2Error;
    fi->mode = M_CONT;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    FmwInstance *fi = enter(c, "fmi2CompletedIntegratorStep", M_CONT, ME_ONLY);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!fi) return fmi2Error;
    if (!enterEventMode || !terminateSimulation) return fail(fi, "enterEventMode or terminateSimulation is NULL");
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    FmwInstance *fi = enter(c, "fmi2SetTime", M_EVENT | M_CONT, ME_ONLY);
    if (!fi) return fmi2Error;
    if (!isfinite(time)) return fail(fi, "time is not finite");
    fi->time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    FmwInstance *fi = enter(c, "fmi2SetContinuousStates", M_CONT, ME_ONLY);
    size_t i;
    if (!fi || !sized(fi, "continuous states", nx, fmw_model.n_states, x)) return fmi2Error;
    for (i = 0; i < nx; i++)
        if (!isfinite(x[i])) return fail(fi, "x[%lu] is not finite", (unsigned long)i);
    if (nx == 0) return fmi2OK;
    return model_status(fi, fmw_model.set_states(fi, fi->m, x), 0);
}

#define ME_ARRAY_GETTER(NAME, WHAT, COUNT, CALL, FATAL)                                                    \
    fmi2Status NAME(fmi2Component c, fmi2Real out[], size_t n) {                                           \
        FmwInstance *fi = enter(c, #NAME, M_INIT | M_EVENT | M_CONT | M_TERMINATED | M_ERROR, ME_ONLY);   \
        fmi2Status s;                                                                                      \
        if (!fi || !sized(fi, WHAT, n, COUNT, out)) return fmi2Error;                                      \
        if (n == 0) return fmi2OK;                                                                         \
        s = model_status(fi, CALL, FATAL);                                                                 \
        return s;                                                                                          \
    }

ME_ARRAY_GETTER(fmi2GetContinuousStates, "continuous states", fmw_model.n_states,
                fmw_model.get_states(fi, fi->m, out), 0)
ME_ARRAY_GETTER(fmi2GetDerivatives, "derivatives", fmw_model.n_states,
                fmw_model.derivatives(fi, fi->m, fi->time, out), 1)
ME_ARRAY_GETTER(fmi2GetEventIndicators, "event indicators", fmw_model.n_event_indicators,
                fmw_model.event_indicators(fi, fi->m, fi->time, out), 1)

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    FmwInstance *fi = enter(c, "fmi2GetNominalsOfContinuousStates",
                            M_INSTANTIATED | M_INIT | M_EVENT | M_CONT | M_TERMINATED | M_ERROR, ME_ONLY);
    size_t i;
    if (!fi || !sized(fi, "nominals of continuous states", nx, fmw_model.n_states, x_nominal)) return fmi2Error;
    if (fmw_model.nominals) return model_status(fi, fmw_model.nominals(fi, fi->m, x_nominal), 0);
    for (i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    FmwInstance *fi = enter(c, "fmi2SetRealInputDerivatives", M_ANY, CS_ONLY);
    (void)vr; (void)nvr; (void)order; (void)value;
    if (!fi) return fmi2Error;
    return fail(fi, "not supported (canInterpolateInputs=\"false\")");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    FmwInstance *fi = enter(c, "fmi2GetRealOutputDerivatives", M_ANY, CS_ONLY);
    (void)vr; (void)nvr; (void)order; (void)value;
    if (!fi) return fmi2Error;
    return fail(fi, "not supported (maxOutputDerivativeOrder=\"0\")");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    FmwInstance *fi = enter(c, "fmi2DoStep", M_STEP_COMPLETE, CS_ONLY);
    double t = currentCommunicationPoint, h = communicationStepSize;
    int terminate = 0;
    fmi2Status s;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!fi) return fmi2Error;
    if (!isfinite(t) || !isfinite(h) || !(h > 0))
        return fail(fi, "currentCommunicationPoint %g and communicationStepSize %g: finite, and a step > 0", t, h);
    if (fabs(t - fi->time) > 1e-9 * (1.0 + fabs(fi->time)))
        return fail(fi, "currentCommunicationPoint %.17g is not the FMU's time %.17g", t, fi->time);
    if (fi->stop_defined && t + h > fi->stop_time + 1e-9 * (1.0 + fabs(fi->stop_time)))
        return fail(fi, "a step to %.17g goes past stopTime %.17g", t + h, fi->stop_time);
    fi->step_end = NAN;
    s = model_status(fi, fmw_model.do_step(fi, fi->m, t, h, &terminate), 1);
    if (s == fmi2Error) return s;
    if (s == fmi2Discard) {
        fi->mode = M_STEP_FAILED;
        fi->time = fi->last_successful_time = isnan(fi->step_end) ? t : fi->step_end;
        return s;
    }
    fi->time = fi->last_successful_time = terminate && !isnan(fi->step_end) ? fi->step_end : t + h;
    if (terminate) {
        fi->terminated = 1;
        fi->mode = M_STEP_FAILED;
        fmw_log(fi, fmi2Discard, "the model asks to terminate the simulation at t = %.17g", fi->time);
        return fmi2Discard;
    }
    return s;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    FmwInstance *fi = enter(c, "fmi2CancelStep", M_ANY, CS_ONLY);
    if (!fi) return fmi2Error;
    return fail(fi, "no step is in progress (fmi2DoStep is synchronous: canRunAsynchronuously=\"false\")");
}

static int status_kind(FmwInstance *fi, fmi2StatusKind s) {
    if ((int)s < (int)fmi2DoStepStatus || (int)s > (int)fmi2Terminated) {
        fail(fi, "unknown status kind %d", (int)s);
        return 0;
    }
    return 1;
}

static fmi2Status no_status(FmwInstance *fi, fmi2StatusKind s) {
    static const char *const kinds[] = {"fmi2DoStepStatus", "fmi2PendingStatus", "fmi2LastSuccessfulTime", "fmi2Terminated"};
    fmw_log(fi, fmi2Discard, "%s is not available from this function (no asynchronous steps)", kinds[(int)s]);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    FmwInstance *fi = enter(c, "fmi2GetStatus", M_STATUS, CS_ONLY);
    if (!fi || !status_kind(fi, s)) return fmi2Error;
    if (!value) return fail(fi, "value is NULL");
    return no_status(fi, s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    FmwInstance *fi = enter(c, "fmi2GetRealStatus", M_STATUS, CS_ONLY);
    if (!fi || !status_kind(fi, s)) return fmi2Error;
    if (!value) return fail(fi, "value is NULL");
    if (s != fmi2LastSuccessfulTime) return no_status(fi, s);
    *value = fi->last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    FmwInstance *fi = enter(c, "fmi2GetIntegerStatus", M_STATUS, CS_ONLY);
    if (!fi || !status_kind(fi, s)) return fmi2Error;
    if (!value) return fail(fi, "value is NULL");
    return no_status(fi, s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    FmwInstance *fi = enter(c, "fmi2GetBooleanStatus", M_STATUS, CS_ONLY);
    if (!fi || !status_kind(fi, s)) return fmi2Error;
    if (!value) return fail(fi, "value is NULL");
    if (s != fmi2Terminated) return no_status(fi, s);
    *value = fi->terminated ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    FmwInstance *fi = enter(c, "fmi2GetStringStatus", M_STATUS, CS_ONLY);
    if (!fi || !status_kind(fi, s)) return fmi2Error;
    if (!value) return fail(fi, "value is NULL");
    return no_status(fi, s);
}
