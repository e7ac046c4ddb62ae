/* gnt-cosim-master RUN_DESCRIPTION: the co-simulation master in C, stepping FMI 2.0 Co-Simulation FMUs
   with no Python in the loop (the FMUs may embed one: a pythonfmu FMU starts its interpreter in here).

   Mirrors cosim/master.py (run, _steps) and cosim/progress.py; see master.h for the other files. Written
   for and run by cosim/native_master.py, which writes the run description and reads the outcome this
   prints on stdout:

       status   completed | failed | error
       t        the time reached [s] (of the failure; 0 when instantiation or initialization failed)
       steps    communication steps done
       rows     rows in results.csv (0: not written, as when initialization failed)
       wall     wall time from instantiation to the end [s]
       stepping wall time of the communication steps [s] (master._steps: no set-up)
       busy     <fmu> <wall time inside its FMI calls while stepping [s]>      one line per FMU
       message
       <the message, verbatim, to the end of the output>

   Exit status: 0 completed, 1 an FMU failed (the run stopped; results.csv holds the rows up to the
   failure, and the row at its time), 2 a bad run description, 3 a library or the results file that
   cannot be used. The progress bar (if asked for) goes to stderr. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <fcntl.h>
#include <io.h>
#endif

#include "master.h"

#ifdef __clang__      /* gcc contracts nothing under -std=c99 */
#pragma STDC FP_CONTRACT OFF
#endif

typedef struct {
    double t_end, start, last;
    int enabled;
} Progress;

/* progress.Progress.__call__: silent for the first 2 s, then at most twice a second, and once at the end. */
static void show(Progress *p, double t, int done) {
    double now = cm_clock() - p->start, frac, eta;
    int k, bar;
    if (!p->enabled || (now < 2.0 && !done) || (now - p->last < 0.5 && !done)) return;
    p->last = now;
    frac = t / p->t_end < 1.0 ? t / p->t_end : 1.0;
    eta = frac > 0 ? now / frac - now : NAN;
    bar = (int)(30 * frac);
    fputs("\r[", stderr);
    for (k = 0; k < 30; k++) fputc(k < bar ? '#' : ' ', stderr);
    fprintf(stderr, "] t = %8.2f / %g s  %5.1f %%  elapsed %6.1f s  eta %6.1f s%s", t, p->t_end, 100 * frac, now,
            eta, done ? "\n" : "");
    fflush(stderr);
}

typedef struct {
    int status;        /* CM_EXIT_* */
    double t;          /* reached */
    long steps;
    double stepping;   /* wall time of the steps [s] */
} Outcome;

#define PROGRESS_EVERY_STEPS 64      /* master.PROGRESS_EVERY_STEPS: the progress bar looks at the clock this often */

/* master._steps: the communication steps from the initialized FMUs, each recorded; stops at a failure. */
static Outcome steps(CmRun *run, CmOutputs *o) {
    Outcome out = {0, 0.0, 0, 0.0};
    Progress progress = {0.0, 0.0, 0.0, 0};
    CmRecorder *recorder = cm_recorder_open(run);
    long k;
    int closing;
    size_t j;
    double start_steps;
    for (j = 0; j < run->n_fmus; j++) run->fmus[j].busy_s = 0.0;   /* from here on: the cost per step */
    start_steps = cm_clock();
    progress.t_end = run->t_end;
    progress.start = cm_clock();
    progress.enabled = run->progress;
    if (!recorder) {
        out.status = CM_EXIT_SYSTEM;
        return out;
    }
    out.status = cm_recorder_write(recorder, 0.0, o->current);
    for (k = 0; k < run->n_steps && !out.status; k++) {
        double t = (double)k * run->h;
        out.status = cm_step(run, o, t);
        if (out.status == CM_EXIT_FMU_FAILED) {        /* o->current: the outputs at t; record them, stop */
            out.t = t;
            out.steps = k;
            cm_recorder_stopped(recorder, t, o->current);
            break;
        }
        if (!out.status) out.status = cm_recorder_sample(recorder, k + 1, o->current);
        if (k % PROGRESS_EVERY_STEPS == 0) show(&progress, (double)(k + 1) * run->h, 0);
    }
    if (!out.status) {
        out.stepping = cm_clock() - start_steps;
        out.t = (double)run->n_steps * run->h;
        out.steps = run->n_steps;
        show(&progress, out.t, 1);
    }
    closing = cm_recorder_close(recorder);
    if (!out.status) out.status = closing;
    return out;
}

/* master.run: instantiate in ORDER, initialize, step; every FMU closed at the end. */
static Outcome run_cosim(CmRun *run) {
    Outcome out = {0, 0.0, 0, 0.0};
    CmOutputs o;
    double *space = calloc(3 * run->n_outputs + 3, sizeof *space);
    size_t k;
    if (!space) {
        snprintf(run->message, sizeof run->message, "out of memory for %zu outputs", run->n_outputs);
        out.status = CM_EXIT_SYSTEM;
        return out;
    }
    o.current = space;
    o.next = space + run->n_outputs + 1;
    o.previous = space + 2 * (run->n_outputs + 1);
    for (k = 0; k < run->n_fmus && !out.status; k++) out.status = cm_instantiate(run, &run->fmus[k]);
    if (!out.status) out.status = cm_initialize(run, &o);
    if (!out.status) out = steps(run, &o);       /* else nothing recorded yet: t = 0, no step */
    for (k = 0; k < run->n_fmus; k++) cm_close(&run->fmus[k]);
    free(space);
    return out;
}

static void report(const CmRun *run, const Outcome *out, double wall) {
    char text[32];
    size_t k;
    const char *status = out->status == CM_EXIT_COMPLETED ? "completed"
                         : out->status == CM_EXIT_FMU_FAILED ? "failed" : "error";
    printf("status\t%s\n", status);
    cm_format_repr(out->t, text);
    printf("t\t%s\nsteps\t%ld\nrows\t%ld\n", text, out->steps, run->rows);
    cm_format_repr(wall, text);
    printf("wall\t%s\n", text);
    cm_format_repr(out->stepping, text);
    printf("stepping\t%s\n", text);
    for (k = 0; k < run->n_fmus; k++) {
        cm_format_repr(run->fmus[k].busy_s, text);
        printf("busy\t%s\t%s\n", run->fmus[k].name, text);
    }
    printf("message\n%s", out->status == CM_EXIT_COMPLETED ? "completed" : run->message);
    fflush(stdout);
}

int main(int argc, char **argv) {
    static CmRun run;                  /* static: its message buffer is large */
    Outcome out = {0, 0.0, 0, 0.0};
    double start;
#ifdef _WIN32
    _setmode(_fileno(stdout), _O_BINARY);    /* the report's bytes as written: no "\r\n" in the message */
#endif
    if (argc != 2) {
        fprintf(stderr, "usage: %s RUN_DESCRIPTION (written by cosim/native_master.py)\n", argv[0]);
        return CM_EXIT_BAD_DESCRIPTION;
    }
    out.status = cm_read_description(argv[1], &run);
    start = cm_clock();
    if (!out.status) out = run_cosim(&run);
    report(&run, &out, cm_clock() - start);
    cm_free_description(&run);
    return out.status;
}
