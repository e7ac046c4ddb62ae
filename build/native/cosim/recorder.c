/* results.csv as the co-simulation goes. Mirrors cosim/recorder.py (ResultsRecorder: write, sample, stopped)
   and writes the same bytes: the header as ",".join(columns), rows with "\r\n" line ends (as csv.writer
   wrote them), every value as Python's repr(float) (the shortest text that reads back to the same double).

   Rows are kept in a preallocated block of doubles and formatted when the block is full, when a second of
   wall time has passed since the last flush (a long run can be watched and plotted as it goes), at a
   failure (the rows up to it stay on disk) and at the end. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "master.h"

#define BLOCK_ROWS 512               /* rows held before they are formatted and written */
#define FLUSH_WALL_S 1.0             /* at most this long between flushes while rows arrive [s] */
#define REPR_SIZE 32

struct CmRecorder {
    CmRun *run;
    FILE *file;
    size_t width;                    /* values per row: time and every output */
    double *block;                   /* BLOCK_ROWS x width */
    size_t rows;                     /* rows in the block */
    char *line;                      /* one formatted row */
    double last_flush;               /* cm_clock() */
};

/* The digits and the decimal exponent of the shortest decimal that reads back as `value` (> 0, finite):
   %.14e, %.15e, %.16e in turn (15, 16, 17 significant digits; 17 always read back). The correctly rounded
   string of the first length that reads back is the shortest and nearest one (Python's repr), and one of
   15 digits carries any shorter one as trailing zeros. */
static size_t shortest_digits(double value, char *digits, int *exponent) {
    char text[REPR_SIZE];
    size_t n = 0, k;
    int precision;
    char *e;
    for (precision = 14; precision < 16; precision++) {
        snprintf(text, sizeof text, "%.*e", precision, value);
        if (strtod(text, NULL) == value) break;
    }
    if (precision == 16) snprintf(text, sizeof text, "%.16e", value);
    e = strchr(text, 'e');
    *exponent = atoi(e + 1);
    for (k = 0; text + k < e; k++)
        if (text[k] != '.') digits[n++] = text[k];
    while (n > 1 && digits[n - 1] == '0') n--;
    digits[n] = '\0';
    return n;
}

/* Python's repr(float(value)) into `out` (at most REPR_SIZE bytes): "nan", "inf", "-0.0", "1.0", "0.0001",
   "1e-05", "1e+16", "123.456": positional when -4 <= exponent < 16, else d.ddde+XX. */
size_t cm_format_repr(double value, char *out) {
    char digits[REPR_SIZE];
    size_t n, used = 0;
    int exponent, point, k;
    if (isnan(value)) return (size_t)sprintf(out, "nan");
    if (signbit(value)) out[used++] = '-';
    value = fabs(value);
    if (isinf(value)) return used + (size_t)sprintf(out + used, "inf");
    if (value == 0.0) return used + (size_t)sprintf(out + used, "0.0");
    n = shortest_digits(value, digits, &exponent);
    point = exponent + 1;                         /* digits before the decimal point */
    if (point > -4 && point <= 16) {
        if (point <= 0) {
            used += (size_t)sprintf(out + used, "0.");
            for (k = 0; k < -point; k++) out[used++] = '0';
            used += (size_t)sprintf(out + used, "%s", digits);
        } else if ((size_t)point >= n) {
            used += (size_t)sprintf(out + used, "%s", digits);
            for (k = 0; k < point - (int)n; k++) out[used++] = '0';
            used += (size_t)sprintf(out + used, ".0");
        } else {
            used += (size_t)sprintf(out + used, "%.*s.%s", point, digits, digits + point);
        }
        return used;
    }
    out[used++] = digits[0];
    if (n > 1) used += (size_t)sprintf(out + used, ".%s", digits + 1);
    return used + (size_t)sprintf(out + used, "e%c%02d", exponent < 0 ? '-' : '+', abs(exponent));
}

static void write_header(CmRecorder *r) {
    size_t k, j;
    fputs("time", r->file);
    for (k = 0; k < r->run->n_fmus; k++) {
        const CmComponent *c = &r->run->fmus[k];
        for (j = 0; j < c->n_real + c->n_bool + c->n_int; j++) {
            char *cell = malloc(strlen(c->name) + strlen(c->output_names[j]) + 2);
            if (!cell) continue;
            sprintf(cell, "%s.%s", c->name, c->output_names[j]);
            fputc(',', r->file);
            fputs(cell, r->file);
            free(cell);
        }
    }
    fputs("\r\n", r->file);
}

/* ResultsRecorder.__enter__: the file and its header. NULL (run->message says why) when it cannot be written. */
CmRecorder *cm_recorder_open(CmRun *run) {
    CmRecorder *r = calloc(1, sizeof *r);
    if (!r) return NULL;
    r->run = run;
    r->width = 1 + run->n_outputs;
    r->block = malloc(BLOCK_ROWS * r->width * sizeof *r->block);
    r->line = malloc(r->width * (REPR_SIZE + 1) + 3);
    r->file = fopen(run->results, "wb");                 /* binary: the "\r\n" of csv.writer as they are */
    if (!r->block || !r->line || !r->file) {
        snprintf(run->message, sizeof run->message, "cannot write the results file %s", run->results);
        if (r->file) fclose(r->file);
        free(r->block);
        free(r->line);
        free(r);
        return NULL;
    }
    write_header(r);
    fflush(r->file);                                     /* the header on disk before the first step */
    r->last_flush = cm_clock();
    return r;
}

/* Format and write the rows of the block, and flush the file. 0, or CM_EXIT_SYSTEM. */
static int flush(CmRecorder *r) {
    size_t row, k;
    for (row = 0; row < r->rows; row++) {
        const double *values = r->block + row * r->width;
        size_t used = 0;
        for (k = 0; k < r->width; k++) {
            if (k) r->line[used++] = ',';
            used += cm_format_repr(values[k], r->line + used);
        }
        r->line[used++] = '\r';
        r->line[used++] = '\n';
        fwrite(r->line, 1, used, r->file);
    }
    r->rows = 0;
    r->last_flush = cm_clock();
    if (fflush(r->file) != 0 || ferror(r->file)) {
        snprintf(r->run->message, sizeof r->run->message, "writing the results file %s failed", r->run->results);
        return CM_EXIT_SYSTEM;
    }
    return 0;
}

/* ResultsRecorder.write: a row at t (time, then every output in the FMUs' order). */
int cm_recorder_write(CmRecorder *r, double t, const double *outputs) {
    double *row = r->block + r->rows * r->width;
    row[0] = t;
    memcpy(row + 1, outputs, r->run->n_outputs * sizeof *outputs);
    r->rows++;
    r->run->rows++;
    if (r->rows == BLOCK_ROWS || cm_clock() - r->last_flush >= FLUSH_WALL_S) return flush(r);
    return 0;
}

/* ResultsRecorder.sample: after step number `steps_done` (1, 2, ...), a row when an output interval is
   complete and at the last step. */
int cm_recorder_sample(CmRecorder *r, long steps_done, const double *outputs) {
    if (steps_done % r->run->every == 0 || steps_done == r->run->n_steps)
        return cm_recorder_write(r, (double)steps_done * r->run->h, outputs);
    return 0;
}

/* ResultsRecorder.stopped: an FMU failed in the step from t: the last values read, at t, on disk now. */
int cm_recorder_stopped(CmRecorder *r, double t, const double *outputs) {
    int status = cm_recorder_write(r, t, outputs);
    return status ? status : flush(r);
}

/* ResultsRecorder.__exit__: the rest of the rows, then the file closed. */
int cm_recorder_close(CmRecorder *r) {
    int status = flush(r);
    if (fclose(r->file) != 0 && !status) {
        snprintf(r->run->message, sizeof r->run->message, "closing the results file %s failed", r->run->results);
        status = CM_EXIT_SYSTEM;
    }
    free(r->block);
    free(r->line);
    free(r);
    return status;
}
