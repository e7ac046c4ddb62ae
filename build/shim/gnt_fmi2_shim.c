/*
 * gnt_fmi2_shim.c - the FMI 2.0 Co-Simulation entry points of a gnt-fmu FMU.
 *
 * pythonfmu's stock wrapper (libpythonfmu-export.so, shipped in the FMU as
 * <id>_pythonfmu.so) runs the Python slave, but on its own it
 *   - does not link libpython, so a C, Rust or Java host fails with
 *     "undefined symbol: _Py_NoneStruct";
 *   - turns every Python exception into fmi2Fatal (and may crash on the next
 *     call), and can return no fmi2Error at all;
 *   - forwards log messages only when the instance was created with logging on.
 * This shim sits in front of it (it is binaries/linux64/<id>.so):
 *   1. If the process has no Python yet, it loads the libpython the FMU was
 *      built with (resources/gnt_fmu_python.txt, or $GNT_FMU_LIBPYTHON and
 *      $GNT_FMU_PYTHON) with RTLD_GLOBAL, starts the interpreter once with that
 *      Python's executable (so a virtual environment's pyvenv.cfg is honoured)
 *      and releases the GIL. It never loads a second libpython into a process
 *      that already has one, and never finalizes an interpreter it did not start.
 *   2. It loads the stock wrapper with RTLD_LOCAL and forwards every call.
 *   3. After every call it reads and clears the slave's status (a private value
 *      reference, not in the model description) and returns the worse of the
 *      two statuses, so a problem the slave reports becomes fmi2Discard or fmi2Error.
 *   4. It always creates the wrapper with logging on and filters itself:
 *      warnings and errors always reach the master's logger, the rest only when
 *      the master asked for logging (fmi2Instantiate / fmi2SetDebugLogging).
 *   5. fmi2GetBooleanStatus(fmi2Terminated) and fmi2GetRealStatus
 *      (fmi2LastSuccessfulTime) answer after a Discard.
 * Built by build/gnt_vehicle.py with the machine's C compiler against the
 * headers of the Python the FMU is built with:
 *   cc -shared -fPIC -O2 -I<python include> -I<fmi2 headers> -o <id>.so gnt_fmi2_shim.c -ldl
 */
#define _GNU_SOURCE
#include <Python.h>
#include <dlfcn.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"

/* private value references of the slave (not in the model description) */
#define STATUS_VR 0x7FFFFFF0u       /* Integer: status of the last call, read and cleared */
#define TERMINATED_VR 0x7FFFFFF1u   /* Integer: 1 once the slave cannot continue (jackknife, error) */
#define TIME_VR 0x7FFFFFF2u         /* Real: the slave's current time [s] */
#define MSG_MAX 4096

/* ------------------------------------------------------------------ wrapper */
typedef struct {
    void *handle;
    fmi2GetTypesPlatformTYPE *GetTypesPlatform;
    fmi2GetVersionTYPE *GetVersion;
    fmi2SetDebugLoggingTYPE *SetDebugLogging;
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2ResetTYPE *Reset;
    fmi2GetRealTYPE *GetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2GetBooleanTYPE *GetBoolean;
    fmi2GetStringTYPE *GetString;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetBooleanTYPE *SetBoolean;
    fmi2SetStringTYPE *SetString;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
    fmi2DoStepTYPE *DoStep;
    void (*finalizePythonInterpreter)(void);
} Wrapper;

static Wrapper W;
static char model_identifier[256];      /* from this library's file name: <id>.so */
static int python_started_here = 0;
static int live_instances = 0;
static int any_dead = 0;                /* a wrapper instance failed fatally: never unload it */
static char load_error[MSG_MAX];

/* ----------------------------------------------------------------- instance */
typedef struct {
    fmi2Component inner;
    fmi2CallbackFunctions user;      /* the master's callbacks */
    fmi2CallbackFunctions to_inner;  /* ours: same memory functions, our logger */
    fmi2Boolean logging_on;
    int all_categories;
    char categories[MSG_MAX];        /* "|cat1|cat2|" when filtered */
    char *instance_name;
    fmi2Boolean dead;                /* the wrapper returned fmi2Fatal: never call it again */
} Instance;

/* Pass a finished text to the master's logger; '%' doubled since the logger takes a format string. */
static void forward(const fmi2CallbackFunctions *cb, fmi2String name, fmi2Status status, fmi2String category,
                    const char *text) {
    char escaped[2 * MSG_MAX];
    size_t j = 0;
    for (size_t i = 0; text[i] && j + 2 < sizeof escaped; i++) {
        escaped[j++] = text[i];
        if (text[i] == '%') escaped[j++] = '%';
    }
    escaped[j] = '\0';
    cb->logger(cb->componentEnvironment, name ? name : "", status, category, escaped);
}

static void report(const fmi2CallbackFunctions *cb, fmi2String name, fmi2Status status, const char *fmt, ...) {
    if (cb == NULL || cb->logger == NULL) return;
    char text[MSG_MAX];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    forward(cb, name, status, status >= fmi2Error ? "logStatusError" : "logAll", text);
}

static int category_enabled(const Instance *inst, fmi2String category) {
    if (inst->all_categories || category == NULL) return 1;
    char key[512];
    snprintf(key, sizeof key, "|%s|", category);
    return strstr(inst->categories, key) != NULL;
}

/* The wrapper's logger: format, filter, forward (message text escaped for printf-style loggers). */
static void shim_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    Instance *inst = (Instance *)env;
    if (inst == NULL || inst->user.logger == NULL) return;
    if (status < fmi2Warning && !(inst->logging_on && category_enabled(inst, category))) return;
    char text[MSG_MAX];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message ? message : "", args);
    va_end(args);
    forward(&inst->user, name, status, category, text);
}

/* --------------------------------------------------------- python start-up */
static void trim(char *s) {
    size_t n = strlen(s);
    while (n && (s[n - 1] == '\n' || s[n - 1] == '\r' || s[n - 1] == ' ')) s[--n] = '\0';
}

static int read_config(const char *resources, char *libpython, char *executable, char *version) {
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/gnt_fmu_python.txt", resources);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(load_error, sizeof load_error, "cannot read %s", path);
        return 0;
    }
    char line[PATH_MAX + 32];
    while (fgets(line, sizeof line, f)) {
        trim(line);
        if (strncmp(line, "libpython=", 10) == 0) snprintf(libpython, PATH_MAX, "%s", line + 10);
        else if (strncmp(line, "executable=", 11) == 0) snprintf(executable, PATH_MAX, "%s", line + 11);
        else if (strncmp(line, "version=", 8) == 0) snprintf(version, 64, "%s", line + 8);
    }
    fclose(f);
    const char *env = getenv("GNT_FMU_LIBPYTHON");
    if (env && *env) snprintf(libpython, PATH_MAX, "%s", env);
    env = getenv("GNT_FMU_PYTHON");
    if (env && *env) snprintf(executable, PATH_MAX, "%s", env);
    return 1;
}

#define LOAD_PY(name) typeof(&name) p_##name = (typeof(&name))dlsym(py, #name); \
    if (p_##name == NULL) { snprintf(load_error, sizeof load_error, "%s: no symbol %s", libpython, #name); return 0; }

/* "3.11.7" -> 3, 11 */
static int major_minor(const char *version, int *major, int *minor) {
    return sscanf(version ? version : "", "%d.%d", major, minor) == 2;
}

/* A Python host: its interpreter must be the minor version the FMU was built for (the FMU's
   packages and the wrapper run in it). Checked before anything is loaded. */
static int check_host_python(const char *resources) {
    char libpython[PATH_MAX] = "", executable[PATH_MAX] = "", version[64] = "";
    if (!read_config(resources, libpython, executable, version)) return 0;
    const char *(*host_version)(void) = (const char *(*)(void))dlsym(RTLD_DEFAULT, "Py_GetVersion");
    int want_major, want_minor, have_major, have_minor;
    if (host_version == NULL || !major_minor(version, &want_major, &want_minor)) return 1;
    if (!major_minor(host_version(), &have_major, &have_minor)) return 1;
    if (want_major != have_major || want_minor != have_minor) {
        snprintf(load_error, sizeof load_error,
                 "this process runs Python %d.%d (%.12s), but the FMU was built for Python %d.%d (%s, "
                 "resources/gnt_fmu_python.txt): load it from a Python %d.%d host, or from a non-Python host",
                 have_major, have_minor, host_version(), want_major, want_minor, version, want_major, want_minor);
        return 0;
    }
    return 1;
}

static int start_python(const char *resources) {
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL)    /* a Python host, or started before */
        return python_started_here || check_host_python(resources);
    char libpython[PATH_MAX] = "", executable[PATH_MAX] = "", version[64] = "";
    if (!read_config(resources, libpython, executable, version)) return 0;
    if (access(executable, X_OK) != 0) {   /* else Python starts without its prefix and finds no packages */
        snprintf(load_error, sizeof load_error,
                 "the Python executable %s (resources/gnt_fmu_python.txt, or $GNT_FMU_PYTHON) does not exist "
                 "or is not executable: install the Python the FMU was built with there, or set GNT_FMU_PYTHON",
                 executable);
        return 0;
    }
    void *py = dlopen(libpython, RTLD_NOW | RTLD_GLOBAL);
    if (py == NULL) {
        snprintf(load_error, sizeof load_error,
                 "cannot load the Python runtime %s (%s); install the Python the FMU was built with, "
                 "or set GNT_FMU_LIBPYTHON and GNT_FMU_PYTHON", libpython, dlerror());
        return 0;
    }
    LOAD_PY(Py_GetVersion)
    int want_major = 0, want_minor = 0, have_major = -1, have_minor = -1;
    major_minor(version, &want_major, &want_minor);
    major_minor(p_Py_GetVersion(), &have_major, &have_minor);
    if (want_major != have_major || want_minor != have_minor) {   /* the C API is stable within a minor */
        snprintf(load_error, sizeof load_error, "%s is Python %.20s, the FMU was built for Python %d.%d",
                 libpython, p_Py_GetVersion(), want_major, want_minor);
        return 0;
    }
    LOAD_PY(PyConfig_InitPythonConfig)
    LOAD_PY(PyConfig_SetBytesString)
    LOAD_PY(Py_InitializeFromConfig)
    LOAD_PY(PyConfig_Clear)
    LOAD_PY(PyStatus_Exception)
    LOAD_PY(PyEval_SaveThread)
    PyConfig config;
    p_PyConfig_InitPythonConfig(&config);
    config.install_signal_handlers = 0;     /* the host owns its signals */
    config.parse_argv = 0;
    PyStatus status = p_PyConfig_SetBytesString(&config, &config.executable, executable);
    if (!p_PyStatus_Exception(status)) status = p_PyConfig_SetBytesString(&config, &config.program_name, executable);
    if (!p_PyStatus_Exception(status)) status = p_Py_InitializeFromConfig(&config);
    p_PyConfig_Clear(&config);
    if (p_PyStatus_Exception(status)) {
        snprintf(load_error, sizeof load_error, "starting Python %s failed: %s", executable,
                 status.err_msg ? status.err_msg : "unknown error");
        return 0;
    }
    p_PyEval_SaveThread();                  /* release the GIL: the wrapper takes it per call */
    python_started_here = 1;
    return 1;
}

/* Destroy the wrapper's interpreter state (its static std::shared_ptr<PyState>) while the wrapper
   is intact. The stock wrapper resets that shared_ptr in a library destructor; its C++ symbols are
   STB_GNU_UNIQUE, so glibc never unloads it and, at process exit, the static's own destructor (run
   by exit's __cxa_atexit handlers) comes first and the library destructor then releases the freed
   control block a second time: heap corruption that aborts the host at exit ("corrupted
   double-linked list", seen in later frees such as libgfortran's). Resetting it here first leaves
   an empty shared_ptr to both. It never calls Python in a Python host (the wrapper finalizes only
   an interpreter its own thread started, and it never starts one: the host's or ours exists). */
static void reset_wrapper_state(void) {
    if (W.handle && W.finalizePythonInterpreter) W.finalizePythonInterpreter();
}

static void at_exit(void) { reset_wrapper_state(); }

#define LOAD_W(field, symbol) W.field = dlsym(W.handle, symbol); \
    if (W.field == NULL) { snprintf(load_error, sizeof load_error, "wrapper lacks %s", symbol); return 0; }

/* The wrapper sits next to this library in the unzipped FMU: <fmu>/binaries/linux64/<id>_pythonfmu.so.
   Its directory comes from the resource location of this instantiation, not from where this
   library was loaded: a host may unzip the same FMU again into a directory that reuses the file
   identity of an earlier, deleted copy, and the loader then hands back the earlier copy's path. */
static int load_wrapper(const char *resources) {
    if (W.handle) return 1;
    Dl_info info;
    if (!dladdr((void *)&load_wrapper, &info) || info.dli_fname == NULL) {
        snprintf(load_error, sizeof load_error, "cannot locate the shim library");
        return 0;
    }
    const char *base = strrchr(info.dli_fname, '/');
    base = base ? base + 1 : info.dli_fname;
    snprintf(model_identifier, sizeof model_identifier, "%s", base);
    char *dot = strrchr(model_identifier, '.');
    if (dot) *dot = '\0';
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/../binaries/linux64/%s", resources, base);
    size_t n = strlen(path);
    if (n > 3 && strcmp(path + n - 3, ".so") == 0) path[n - 3] = '\0';
    strncat(path, "_pythonfmu.so", sizeof path - strlen(path) - 1);
    W.handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (W.handle == NULL) {
        snprintf(load_error, sizeof load_error, "cannot load %s: %s", path, dlerror());
        return 0;
    }
    LOAD_W(GetTypesPlatform, "fmi2GetTypesPlatform") LOAD_W(GetVersion, "fmi2GetVersion")
    LOAD_W(SetDebugLogging, "fmi2SetDebugLogging") LOAD_W(Instantiate, "fmi2Instantiate")
    LOAD_W(FreeInstance, "fmi2FreeInstance") LOAD_W(SetupExperiment, "fmi2SetupExperiment")
    LOAD_W(EnterInitializationMode, "fmi2EnterInitializationMode")
    LOAD_W(ExitInitializationMode, "fmi2ExitInitializationMode") LOAD_W(Terminate, "fmi2Terminate")
    LOAD_W(Reset, "fmi2Reset") LOAD_W(GetReal, "fmi2GetReal") LOAD_W(GetInteger, "fmi2GetInteger")
    LOAD_W(GetBoolean, "fmi2GetBoolean") LOAD_W(GetString, "fmi2GetString") LOAD_W(SetReal, "fmi2SetReal")
    LOAD_W(SetInteger, "fmi2SetInteger") LOAD_W(SetBoolean, "fmi2SetBoolean") LOAD_W(SetString, "fmi2SetString")
    LOAD_W(GetFMUstate, "fmi2GetFMUstate") LOAD_W(SetFMUstate, "fmi2SetFMUstate")
    LOAD_W(FreeFMUstate, "fmi2FreeFMUstate") LOAD_W(SerializedFMUstateSize, "fmi2SerializedFMUstateSize")
    LOAD_W(SerializeFMUstate, "fmi2SerializeFMUstate") LOAD_W(DeSerializeFMUstate, "fmi2DeSerializeFMUstate")
    LOAD_W(DoStep, "fmi2DoStep")
    W.finalizePythonInterpreter = (void (*)(void))dlsym(W.handle, "finalizePythonInterpreter");
    static int exit_handler_registered = 0;
    if (!exit_handler_registered) {        /* registered after the wrapper: runs before its statics die */
        atexit(at_exit);
        exit_handler_registered = 1;
    }
    return 1;
}

/* In a Python host, unload the wrapper with the last instance, as a stock pythonfmu FMU is
   unloaded by its host: a master that loads FMUs again and again must not collect copies. An
   interpreter this shim started stays, with its wrapper, for the life of the process (numpy
   cannot be imported again after Py_Finalize). */
static void release_wrapper(void) {
    if (live_instances > 0 || python_started_here || any_dead || W.handle == NULL) return;
    reset_wrapper_state();
    dlclose(W.handle);
    memset(&W, 0, sizeof W);
}

/* resourceLocation -> "/a/b/resources": file:///a/b, file://localhost/a/b, file:/a/b (FMI 2.0 allows
   the authority to be present or omitted), percent-decoded; a plain path is taken as it is */
static void resource_dir(fmi2String location, char *out, size_t size) {
    const char *p = location ? location : "";
    if (strncmp(p, "file:", 5) == 0) {
        p += 5;
        if (strncmp(p, "//", 2) == 0) {
            p += 2;
            if (strncmp(p, "localhost", 9) == 0) p += 9;
        }
    }
    size_t j = 0;
    for (size_t i = 0; p[i] && j + 1 < size; i++) {
        if (p[i] == '%' && p[i + 1] && p[i + 2]) {
            char hex[3] = {p[i + 1], p[i + 2], 0};
            out[j++] = (char)strtol(hex, NULL, 16);
            i += 2;
        } else {
            out[j++] = p[i];
        }
    }
    out[j] = '\0';
    while (j > 1 && out[j - 1] == '/') out[--j] = '\0';
}

/* ------------------------------------------------------------ status merging */
static fmi2Status checked(Instance *inst, fmi2Status status) {
    if (status == fmi2Fatal) {
        inst->dead = fmi2True;
        any_dead = 1;
        report(&inst->user, inst->instance_name, fmi2Error,
               "the Python slave failed fatally; this instance cannot be used any more (free it)");
        return fmi2Error;
    }
    fmi2Integer slave = 0;
    fmi2ValueReference vr = STATUS_VR;
    if (inst->inner && W.GetInteger(inst->inner, &vr, 1, &slave) == fmi2OK && slave > (fmi2Integer)status)
        status = (fmi2Status)(slave > fmi2Error ? fmi2Error : slave);
    return status;
}

#define INSTANCE(c) Instance *inst = (Instance *)(c); \
    if (inst == NULL) return fmi2Error; \
    if (inst->dead) { report(&inst->user, inst->instance_name, fmi2Error, \
        "%s: the instance failed fatally before and cannot be used", __func__); return fmi2Error; }

/* ------------------------------------------------------------ FMI functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean loggingOn) {
    if (type != fmi2CoSimulation) {
        report(callbacks, name, fmi2Error, "fmi2Instantiate: this FMU supports Co-Simulation only");
        return NULL;
    }
    if (callbacks == NULL || callbacks->logger == NULL) return NULL;     /* required by FMI 2.0 */
    char resources[PATH_MAX], location_for_wrapper[PATH_MAX + 8];
    resource_dir(location, resources, sizeof resources);
    /* the stock wrapper strips exactly "file://": give it that form */
    snprintf(location_for_wrapper, sizeof location_for_wrapper, "file://%s", resources);
    if (!start_python(resources) || !load_wrapper(resources)) {
        report(callbacks, name, fmi2Error, "fmi2Instantiate: %s", load_error);
        return NULL;
    }
    Instance *inst = calloc(1, sizeof *inst);
    if (inst == NULL) return NULL;
    inst->user = *callbacks;
    inst->to_inner = *callbacks;
    inst->to_inner.logger = shim_logger;
    inst->to_inner.componentEnvironment = inst;
    inst->logging_on = loggingOn;
    inst->all_categories = 1;
    inst->instance_name = strdup(name ? name : "");
    inst->inner = W.Instantiate(name, type, guid, location_for_wrapper, &inst->to_inner, visible, fmi2True);
    if (inst->inner == NULL) {
        report(callbacks, name, fmi2Error, "fmi2Instantiate: the Python slave could not be created "
               "(see the messages above; numpy and scipy must be importable by %s)", "the FMU's Python");
        free(inst->instance_name);
        free(inst);
        release_wrapper();
        return NULL;
    }
    live_instances++;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return;
    if (!inst->dead && inst->inner) W.FreeInstance(inst->inner);
    free(inst->instance_name);
    free(inst);
    live_instances--;
    release_wrapper();
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    INSTANCE(c)
    inst->logging_on = loggingOn;
    inst->all_categories = (n == 0);
    inst->categories[0] = '\0';
    for (size_t i = 0; i < n; i++) {
        size_t used = strlen(inst->categories);
        snprintf(inst->categories + used, sizeof inst->categories - used, "|%s|", categories[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    INSTANCE(c)
    return checked(inst, W.SetupExperiment(inst->inner, tolDef, tol, start, stopDef, stop));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    INSTANCE(c)
    return checked(inst, W.EnterInitializationMode(inst->inner));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    INSTANCE(c)
    return checked(inst, W.ExitInitializationMode(inst->inner));
}

fmi2Status fmi2Terminate(fmi2Component c) {
    INSTANCE(c)
    return checked(inst, W.Terminate(inst->inner));
}

fmi2Status fmi2Reset(fmi2Component c) {
    INSTANCE(c)
    return checked(inst, W.Reset(inst->inner));
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    INSTANCE(c)
    return checked(inst, W.GetReal(inst->inner, vr, n, v));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    INSTANCE(c)
    return checked(inst, W.GetInteger(inst->inner, vr, n, v));
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    INSTANCE(c)
    return checked(inst, W.GetBoolean(inst->inner, vr, n, v));
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    INSTANCE(c)
    return checked(inst, W.GetString(inst->inner, vr, n, v));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    INSTANCE(c)
    return checked(inst, W.SetReal(inst->inner, vr, n, v));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    INSTANCE(c)
    return checked(inst, W.SetInteger(inst->inner, vr, n, v));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    INSTANCE(c)
    return checked(inst, W.SetBoolean(inst->inner, vr, n, v));
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    INSTANCE(c)
    return checked(inst, W.SetString(inst->inner, vr, n, v));
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    INSTANCE(c)
    return checked(inst, W.GetFMUstate(inst->inner, state));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    INSTANCE(c)
    return checked(inst, W.SetFMUstate(inst->inner, state));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    INSTANCE(c)
    return checked(inst, W.FreeFMUstate(inst->inner, state));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    INSTANCE(c)
    return checked(inst, W.SerializedFMUstateSize(inst->inner, state, size));
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    INSTANCE(c)
    return checked(inst, W.SerializeFMUstate(inst->inner, state, bytes, size));
}

/* Every state this FMU serializes starts with "gnt-fmu state 1 <modelIdentifier> <build tag>\n" (the
   slave writes it; the slave also checks the build tag). Anything else is refused here, before the
   wrapper (which would turn the slave's failure into fmi2Fatal and drop the instance). */
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    INSTANCE(c)
    char header[320];
    int n = snprintf(header, sizeof header, "gnt-fmu state 1 %s ", model_identifier);
    if (bytes == NULL || size < (size_t)n || memcmp(bytes, header, (size_t)n) != 0) {
        report(&inst->user, inst->instance_name, fmi2Error, "fmi2DeSerializeFMUstate: the %zu bytes are not a "
               "state serialized by a %s FMU (they do not start with '%s'); no state was created", size,
               model_identifier, header);
        return fmi2Error;
    }
    return checked(inst, W.DeSerializeFMUstate(inst->inner, bytes, size, state));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    INSTANCE(c)
    return checked(inst, W.DoStep(inst->inner, t, h, noSetPrior));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    INSTANCE(c)
    report(&inst->user, inst->instance_name, fmi2Error, "fmi2CancelStep: doStep never returns fmi2Pending here");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    INSTANCE(c)
    (void)s;
    (void)value;
    return fmi2Discard;                     /* doStep never returns fmi2Pending */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    INSTANCE(c)
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    fmi2ValueReference vr = TIME_VR;
    return checked(inst, W.GetReal(inst->inner, &vr, 1, value));
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    INSTANCE(c)
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    INSTANCE(c)
    if (s != fmi2Terminated) return fmi2Discard;
    fmi2ValueReference vr = TERMINATED_VR;
    fmi2Integer terminated = 0;
    fmi2Status status = checked(inst, W.GetInteger(inst->inner, &vr, 1, &terminated));
    *value = terminated ? fmi2True : fmi2False;
    return status;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    INSTANCE(c)
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    INSTANCE(c)
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    report(&inst->user, inst->instance_name, fmi2Error, "fmi2GetDirectionalDerivative: not provided "
           "(providesDirectionalDerivative = false)");
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    INSTANCE(c)
    (void)vr; (void)n; (void)order; (void)v;
    report(&inst->user, inst->instance_name, fmi2Error, "fmi2SetRealInputDerivatives: not supported "
           "(canInterpolateInputs = false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    INSTANCE(c)
    (void)vr; (void)n; (void)order; (void)v;
    report(&inst->user, inst->instance_name, fmi2Error, "fmi2GetRealOutputDerivatives: not supported "
           "(maxOutputDerivativeOrder = 0)");
    return fmi2Error;
}
