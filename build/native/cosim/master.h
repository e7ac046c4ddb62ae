/* The compiled co-simulation master: what its files share.

   The files mirror the Python master's (cosim/), one for one:
     components.c      cosim/components.py   FMU instances, every FMI call guarded and timed, the log tail
     coupling.c        cosim/coupling.py     initialization, exchange, Gauss-Seidel with mid-step
                                             extrapolation, Jacobi
     recorder.c        cosim/recorder.py     results.csv (Python's repr of every value, CSV as csv.writer),
                                             formatted and written by a writer thread
     run_description.c cosim/native_master.py  reads the run description that Python writes
     master.c          cosim/master.py (run, _steps) and cosim/progress.py
   and threads.c (threads.h), the lock and thread of the recorder's writer over pthreads or Win32.

   Nothing of the co-simulation's structure is in C: the FMUs, their outputs and inputs, the parameters,
   the connections and which of them are extrapolated all come from the run description, which
   cosim/native_master.py writes from cosim.coupling's CONNECTIONS, EXTRAPOLATED and ORDER. */
#ifndef CM_MASTER_H
#define CM_MASTER_H

#include <stddef.h>

#include "fmi2Functions.h"

#define CM_LOG_KEEP 8            /* messages of an FMU's log kept for a failure message (components._log_tail) */
#define CM_MESSAGE_SIZE 16384    /* longest failure message */

/* Exit status of the master (cosim/native_master.py maps each to its Python outcome) */
enum { CM_EXIT_COMPLETED = 0, CM_EXIT_FMU_FAILED = 1, CM_EXIT_BAD_DESCRIPTION = 2, CM_EXIT_SYSTEM = 3 };

typedef struct {
    int status;
    char *message;
} CmLogEntry;

typedef struct {
    /* from the run description */
    char *name, *identifier, *guid, *library, *resources;
    size_t n_real, n_bool, n_int;                    /* outputs: Reals, then Booleans, then Integers */
    fmi2ValueReference *real_vr, *bool_vr, *int_vr;
    char **output_names;                             /* n_real + n_bool + n_int, in that order */
    size_t n_in;                                     /* connected inputs, in the connections' order */
    fmi2ValueReference *in_vr;
    char **in_names;
    size_t offset;                                   /* of this FMU's outputs in the run's output arrays */

    /* the instance */
    void *lib;
    fmi2Component instance;
    fmi2CallbackFunctions callbacks;                 /* kept alive with the instance */
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization_mode;
    fmi2ExitInitializationModeTYPE *exit_initialization_mode;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2GetIntegerTYPE *get_integer;
    fmi2DoStepTYPE *do_step;

    /* work space, allocated once */
    double *in_value;
    fmi2Boolean *bool_buf;
    fmi2Integer *int_buf;
    CmLogEntry log[CM_LOG_KEEP];                     /* a ring: the last CM_LOG_KEEP messages */
    size_t n_logged;
    double busy_s;                                   /* wall time inside this FMU's calls */
} CmComponent;

typedef struct {
    size_t src, out;            /* source FMU and the index of its output (in its output order) */
    size_t dst, input;          /* destination FMU and the index of its input */
    int extrapolated;           /* cosim.coupling.EXTRAPOLATED: to mid-step for the destination */
} CmConnection;

typedef struct {
    size_t fmu, first, count;   /* one fmi2SetReal of `count` parameters from index `first` */
} CmParameterGroup;

typedef struct {
    double t_end, h;            /* [s] */
    long n_steps, every;        /* communication steps; steps between results rows */
    int jacobi, progress;
    int writer_thread;          /* results.csv formatted on a thread of its own (1, the default) or inline */
    char *results;              /* results.csv */
    size_t n_fmus, n_outputs;   /* FMUs in cosim.coupling.ORDER; every output of every FMU */
    CmComponent *fmus;
    size_t n_conn;
    CmConnection *conn;
    size_t n_param, n_groups;
    fmi2ValueReference *param_vr;
    double *param_value;
    char **param_names;
    CmParameterGroup *groups;
    long rows;                       /* results rows recorded (0: results.csv not written) */
    char message[CM_MESSAGE_SIZE];   /* why the run stopped (an FMU's failure, a bad description, ...) */
} CmRun;

/* run_description.c */
int cm_read_description(const char *path, CmRun *run);   /* CM_EXIT_*; run->message says why not */
void cm_free_description(CmRun *run);

/* components.c */
double cm_clock(void);                                   /* a monotonic wall clock [s] */
int cm_instantiate(CmRun *run, CmComponent *c);          /* CM_EXIT_* */
void cm_close(CmComponent *c);
int cm_check(CmRun *run, CmComponent *c, double t, const char *what, fmi2Status status, double since);
int cm_read(CmRun *run, CmComponent *c, double t, double *outputs);
int cm_set_reals(CmRun *run, CmComponent *c, double t, const char *what, size_t n, const fmi2ValueReference *vr,
                 const double *values);
int cm_do_step(CmRun *run, CmComponent *c, double t, double h);

/* coupling.c */
typedef struct {
    double *current, *next, *previous;   /* every output at t_k, being computed for t_{k+1}, at t_{k-1} */
} CmOutputs;
int cm_initialize(CmRun *run, CmOutputs *o);
int cm_step(CmRun *run, CmOutputs *o, double t);

/* recorder.c */
typedef struct CmRecorder CmRecorder;
CmRecorder *cm_recorder_open(CmRun *run);
int cm_recorder_write(CmRecorder *r, double t, const double *outputs);
int cm_recorder_sample(CmRecorder *r, long steps_done, const double *outputs);
int cm_recorder_stopped(CmRecorder *r, double t, const double *outputs);
int cm_recorder_close(CmRecorder *r);
size_t cm_format_repr(double value, char *out);          /* Python's repr(float): at most 32 bytes */

#endif
