/* What the project's small C test hosts share (build/native/fmi2/example/host.c,
   build/native/gnt_vehicle/host.c): loading an FMU's library on Linux and Windows (fmw_library.h, shared with the
   co-simulation master build/native/cosim/), a logger that counts
   errors, and the LOAD/CHECK macros of their main(). A test tool, never part of an FMU. */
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

#define LOAD(type, var, name)                                                   \
    type *var;                                                                  \
    do {                                                                        \
        void *p = symbol(lib, name);                                            \
        if (!p) { fprintf(stderr, "missing %s\n", name); return 2; }           \
        memcpy(&var, &p, sizeof p);                                             \
    } while (0)

#define CHECK(call)                                                             \
    do {                                                                        \
        fmi2Status s_ = (call);                                                 \
        if (s_ != fmi2OK) { fprintf(stderr, "%s -> %d\n", #call, (int)s_); return 3; } \
    } while (0)

#endif
