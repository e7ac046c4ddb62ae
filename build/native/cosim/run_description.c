/* The run description that cosim/native_master.py writes (format there, in `describe`): one record a
   line, fields separated by tabs, numbers as Python's repr (strtod reads them back to the same double).
   Every record is checked; a bad one is CM_EXIT_BAD_DESCRIPTION with the line number, the field and the
   rule in run->message. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "master.h"

#define MAX_FIELDS 8
#define FORMAT "gnt-cosim-run"
#define FORMAT_VERSION "1"

typedef struct {
    CmRun *run;
    const char *path;
    long line;
    int started, ended;
    size_t cap_out, cap_in;          /* capacities of the current FMU's arrays */
    size_t cap_conn, cap_param, cap_groups, cap_fmus;
} Parser;

static int bad(Parser *p, const char *format, ...) {
    va_list ap;
    int used = snprintf(p->run->message, sizeof p->run->message, "%s, line %ld: ", p->path, p->line);
    va_start(ap, format);
    if (used > 0 && (size_t)used < sizeof p->run->message)
        vsnprintf(p->run->message + used, sizeof p->run->message - (size_t)used, format, ap);
    va_end(ap);
    return CM_EXIT_BAD_DESCRIPTION;
}

static char *copy_text(const char *text) {
    size_t n = strlen(text) + 1;
    char *out = malloc(n);
    if (out) memcpy(out, text, n);
    return out;
}

/* Grow `*array` (of `size`-byte items) to hold `need` items. */
static int reserve(void **array, size_t *cap, size_t need, size_t size) {
    void *grown;
    size_t n = *cap ? *cap : 8;
    if (need <= *cap) return 0;
    while (n < need) n *= 2;
    if (!(grown = realloc(*array, n * size))) return -1;
    memset((char *)grown + *cap * size, 0, (n - *cap) * size);
    *array = grown;
    *cap = n;
    return 0;
}

static int number(Parser *p, const char *text, const char *what, double *out) {
    char *end;
    errno = 0;
    *out = strtod(text, &end);
    if (end == text || *end || errno == ERANGE) return bad(p, "%s = '%s': must be a number", what, text);
    return 0;
}

static int whole(Parser *p, const char *text, const char *what, long low, long *out) {
    char *end;
    errno = 0;
    *out = strtol(text, &end, 10);
    if (end == text || *end || errno == ERANGE || *out < low)
        return bad(p, "%s = '%s': must be a whole number >= %ld", what, text, low);
    return 0;
}

static int value_reference(Parser *p, const char *text, const char *what, fmi2ValueReference *out) {
    long vr;
    int status = whole(p, text, what, 0, &vr);
    if (!status && (unsigned long)vr > 0xffffffffUL) return bad(p, "%s = '%s': beyond 32 bits", what, text);
    *out = (fmi2ValueReference)vr;
    return status;
}

static long fmu_index(const CmRun *run, const char *name) {
    size_t k;
    for (k = 0; k < run->n_fmus; k++)
        if (!strcmp(run->fmus[k].name, name)) return (long)k;
    return -1;
}

static CmComponent *current_fmu(Parser *p) {
    return p->run->n_fmus ? &p->run->fmus[p->run->n_fmus - 1] : NULL;
}

/* fmu <name> <modelIdentifier> <guid> <library path> <resource URI> */
static int record_fmu(Parser *p, char **f) {
    CmRun *run = p->run;
    CmComponent *c;
    if (fmu_index(run, f[1]) >= 0) return bad(p, "fmu %s: named twice", f[1]);
    if (reserve((void **)&run->fmus, &p->cap_fmus, run->n_fmus + 1, sizeof *run->fmus))
        return bad(p, "out of memory");
    c = &run->fmus[run->n_fmus++];
    p->cap_out = p->cap_in = 0;
    c->name = copy_text(f[1]);
    c->identifier = copy_text(f[2]);
    c->guid = copy_text(f[3]);
    c->library = copy_text(f[4]);
    c->resources = copy_text(f[5]);
    return 0;
}

/* output <real|boolean|integer> <value reference> <name>: Reals first, then Booleans, then Integers */
static int record_output(Parser *p, char **f) {
    CmComponent *c = current_fmu(p);
    size_t n;
    fmi2ValueReference vr;
    int status;
    if (!c) return bad(p, "output before any fmu record");
    if ((status = value_reference(p, f[2], "output value reference", &vr))) return status;
    n = c->n_real + c->n_bool + c->n_int;
    if (reserve((void **)&c->output_names, &p->cap_out, n + 1, sizeof *c->output_names)
        || !(c->real_vr = realloc(c->real_vr, (n + 1) * sizeof vr)) || !(c->bool_vr = realloc(c->bool_vr, (n + 1) * sizeof vr))
        || !(c->int_vr = realloc(c->int_vr, (n + 1) * sizeof vr)))
        return bad(p, "out of memory");
    if (!strcmp(f[1], "real")) {
        if (c->n_bool || c->n_int) return bad(p, "output %s: Real outputs come before Boolean and Integer ones", f[3]);
        c->real_vr[c->n_real++] = vr;
    } else if (!strcmp(f[1], "boolean")) {
        if (c->n_int) return bad(p, "output %s: Boolean outputs come before Integer ones", f[3]);
        c->bool_vr[c->n_bool++] = vr;
    } else if (!strcmp(f[1], "integer")) {
        c->int_vr[c->n_int++] = vr;
    } else {
        return bad(p, "output type = '%s': must be real, boolean or integer", f[1]);
    }
    c->output_names[n] = copy_text(f[3]);
    return 0;
}

/* input <value reference> <name>: the FMU's connected inputs */
static int record_input(Parser *p, char **f) {
    CmComponent *c = current_fmu(p);
    int status;
    if (!c) return bad(p, "input before any fmu record");
    if (reserve((void **)&c->in_names, &p->cap_in, c->n_in + 1, sizeof *c->in_names)
        || !(c->in_vr = realloc(c->in_vr, (c->n_in + 1) * sizeof *c->in_vr)))
        return bad(p, "out of memory");
    if ((status = value_reference(p, f[1], "input value reference", &c->in_vr[c->n_in]))) return status;
    c->in_names[c->n_in++] = copy_text(f[2]);
    return 0;
}

/* parameter <fmu> <value reference> <value> <name>: consecutive records of one FMU are one fmi2SetReal */
static int record_parameter(Parser *p, char **f) {
    CmRun *run = p->run;
    long fmu = fmu_index(run, f[1]);
    size_t k = run->n_param;
    int status;
    if (fmu < 0) return bad(p, "parameter %s: no fmu record named '%s' before it", f[4], f[1]);
    if (reserve((void **)&run->param_vr, &p->cap_param, k + 1, sizeof *run->param_vr)
        || !(run->param_value = realloc(run->param_value, p->cap_param * sizeof *run->param_value))
        || !(run->param_names = realloc(run->param_names, p->cap_param * sizeof *run->param_names)))
        return bad(p, "out of memory");
    if ((status = value_reference(p, f[2], "parameter value reference", &run->param_vr[k]))) return status;
    if ((status = number(p, f[3], f[4], &run->param_value[k]))) return status;
    run->param_names[k] = copy_text(f[4]);
    run->n_param++;
    if (run->n_groups && run->groups[run->n_groups - 1].fmu == (size_t)fmu) {
        run->groups[run->n_groups - 1].count++;
        return 0;
    }
    if (reserve((void **)&run->groups, &p->cap_groups, run->n_groups + 1, sizeof *run->groups))
        return bad(p, "out of memory");
    run->groups[run->n_groups].fmu = (size_t)fmu;
    run->groups[run->n_groups].first = k;
    run->groups[run->n_groups].count = 1;
    run->n_groups++;
    return 0;
}

static long find_name(char **names, size_t n, const char *name) {
    size_t k;
    for (k = 0; k < n; k++)
        if (!strcmp(names[k], name)) return (long)k;
    return -1;
}

/* connection <from fmu> <output> <to fmu> <input> <extrapolated 0|1> */
static int record_connection(Parser *p, char **f) {
    CmRun *run = p->run;
    long src = fmu_index(run, f[1]), dst = fmu_index(run, f[3]), out, input;
    CmConnection *e;
    if (src < 0 || dst < 0) return bad(p, "connection: no fmu record named '%s'", src < 0 ? f[1] : f[3]);
    out = find_name(run->fmus[src].output_names, run->fmus[src].n_real, f[2]);
    input = find_name(run->fmus[dst].in_names, run->fmus[dst].n_in, f[4]);
    if (out < 0) return bad(p, "connection: '%s' is not a Real output of %s", f[2], f[1]);
    if (input < 0) return bad(p, "connection: '%s' is not an input record of %s", f[4], f[3]);
    if (strcmp(f[5], "0") && strcmp(f[5], "1")) return bad(p, "connection extrapolated = '%s': must be 0 or 1", f[5]);
    if (reserve((void **)&run->conn, &p->cap_conn, run->n_conn + 1, sizeof *run->conn))
        return bad(p, "out of memory");
    e = &run->conn[run->n_conn++];
    e->src = (size_t)src;
    e->out = (size_t)out;
    e->dst = (size_t)dst;
    e->input = (size_t)input;
    e->extrapolated = f[5][0] == '1';
    return 0;
}

static int finite_positive(Parser *p, const char *text, const char *what, double *out) {
    int status = number(p, text, what, out);
    if (!status && !(isfinite(*out) && *out > 0.0)) return bad(p, "%s = %s: must be finite and > 0", what, text);
    return status;
}

/* A 0/1 setting: a whole number, anything but 0 on. */
static int switch_setting(Parser *p, const char *text, const char *what, int *out) {
    long on;
    int status = whole(p, text, what, 0, &on);
    *out = on != 0;
    return status;
}

/* the settings: t_end, step, steps, output_every, coupling, results, progress, writer_thread */
static int record_setting(Parser *p, char **f, int n) {
    CmRun *run = p->run;
    const char *key = f[0];
    if (n != 2) return bad(p, "%s: needs one value (found %d)", key, n - 1);
    if (!strcmp(key, "t_end")) return finite_positive(p, f[1], "t_end", &run->t_end);
    if (!strcmp(key, "step")) return finite_positive(p, f[1], "step", &run->h);
    if (!strcmp(key, "steps")) return whole(p, f[1], "steps", 0, &run->n_steps);
    if (!strcmp(key, "output_every")) return whole(p, f[1], "output_every", 1, &run->every);
    if (!strcmp(key, "progress")) return switch_setting(p, f[1], "progress", &run->progress);
    if (!strcmp(key, "writer_thread")) return switch_setting(p, f[1], "writer_thread", &run->writer_thread);
    if (!strcmp(key, "results")) {
        free(run->results);
        run->results = copy_text(f[1]);
        return 0;
    }
    if (!strcmp(key, "coupling")) {
        if (!strcmp(f[1], "jacobi")) run->jacobi = 1;
        else if (!strcmp(f[1], "gauss-seidel")) run->jacobi = 0;
        else return bad(p, "coupling = '%s': must be gauss-seidel or jacobi", f[1]);
        return 0;
    }
    return bad(p, "unknown record '%s'", key);
}

static int record(Parser *p, char **f, int n) {
    static const struct { const char *key; int fields; int (*read)(Parser *, char **); } RECORDS[] = {
        {"fmu", 6, record_fmu}, {"output", 4, record_output}, {"input", 3, record_input},
        {"parameter", 5, record_parameter}, {"connection", 6, record_connection}};
    size_t k;
    if (p->ended) return bad(p, "a record after 'end'");
    if (!p->started) {
        if (n != 2 || strcmp(f[0], FORMAT) || strcmp(f[1], FORMAT_VERSION))
            return bad(p, "must begin with '" FORMAT "\t" FORMAT_VERSION "' (a run description of this master)");
        p->started = 1;
        return 0;
    }
    if (!strcmp(f[0], "end")) {
        p->ended = 1;
        return 0;
    }
    for (k = 0; k < sizeof RECORDS / sizeof RECORDS[0]; k++) {
        if (strcmp(f[0], RECORDS[k].key)) continue;
        if (n != RECORDS[k].fields) return bad(p, "%s: needs %d fields (found %d)", f[0], RECORDS[k].fields - 1, n - 1);
        return RECORDS[k].read(p, f);
    }
    return record_setting(p, f, n);
}

/* Split `line` at tabs (in place) into at most MAX_FIELDS fields; the number of fields. */
static int split(char *line, char **fields) {
    int n = 0;
    char *at = line;
    for (;;) {
        char *tab = strchr(at, '\t');
        if (n == MAX_FIELDS) return n + 1;
        fields[n++] = at;
        if (!tab) return n;
        *tab = '\0';
        at = tab + 1;
    }
}

/* Everything a run needs is there and consistent (the records only check themselves). */
static int complete(Parser *p) {
    CmRun *run = p->run;
    size_t k;
    if (!p->ended) return bad(p, "no 'end' record: the description is incomplete");
    if (!run->t_end || !run->h || !run->every || !run->results || !run->n_fmus)
        return bad(p, "t_end, step, output_every, results and at least one fmu record are required");
    run->n_outputs = 0;
    for (k = 0; k < run->n_fmus; k++) {
        CmComponent *c = &run->fmus[k];
        c->offset = run->n_outputs;
        run->n_outputs += c->n_real + c->n_bool + c->n_int;
    }
    return 0;
}

int cm_read_description(const char *path, CmRun *run) {
    Parser p;
    FILE *file = fopen(path, "rb");
    char line[65536];
    int status = 0;
    memset(&p, 0, sizeof p);
    p.run = run;
    p.path = path;
    run->writer_thread = 1;                          /* the default when the record is left out */
    if (!file) {
        snprintf(run->message, sizeof run->message, "cannot read the run description %s", path);
        return CM_EXIT_BAD_DESCRIPTION;
    }
    while (!status && fgets(line, sizeof line, file)) {
        char *fields[MAX_FIELDS + 1];
        size_t len = strlen(line);
        int n;
        p.line++;
        if (len && line[len - 1] != '\n' && !feof(file)) status = bad(&p, "longer than %zu bytes", sizeof line - 1);
        while (len && (line[len - 1] == '\n' || line[len - 1] == '\r')) line[--len] = '\0';
        if (status || !len || line[0] == '#') continue;
        n = split(line, fields);
        status = n > MAX_FIELDS ? bad(&p, "more than %d fields", MAX_FIELDS) : record(&p, fields, n);
    }
    fclose(file);
    return status ? status : complete(&p);
}

static void free_names(char **names, size_t n) {
    size_t k;
    if (!names) return;
    for (k = 0; k < n; k++) free(names[k]);
    free(names);
}

void cm_free_description(CmRun *run) {
    size_t k;
    for (k = 0; k < run->n_fmus; k++) {
        CmComponent *c = &run->fmus[k];
        free(c->name);
        free(c->identifier);
        free(c->guid);
        free(c->library);
        free(c->resources);
        free(c->real_vr);
        free(c->bool_vr);
        free(c->int_vr);
        free(c->in_vr);
        free_names(c->output_names, c->n_real + c->n_bool + c->n_int);
        free_names(c->in_names, c->n_in);
    }
    free(run->fmus);
    free(run->conn);
    free(run->param_vr);
    free(run->param_value);
    free_names(run->param_names, run->n_param);
    free(run->groups);
    free(run->results);
    memset(run, 0, sizeof *run);
}
