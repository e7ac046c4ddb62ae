/* Text that every native FMU's messages share with the Python backend, word for word (fmw_text.c):
 *
 *   - numbers as Python prints them: repr(float), gnt_kit.config_files.fmt and format(v, "g");
 *   - the rule of gnt_kit.config_files.number ("must be finite", "must be > 0", "must be >= 0");
 *   - ProjectSlave._bound_problems: "name = value unit: below its bound min = ..." for a parameter or input;
 *   - the parameter report of ProjectSlave._build_checked: each problem logged as an error, and the
 *     "was this parameter named already" test of its pass over the declared bounds.
 *
 * One file in the wrapper's folder, compiled into every native FMU (fmu_packaging/native_toolchain.py
 * wrapper_files), so that the three FMUs cannot drift apart in how they print a number. */
#ifndef FMW_TEXT_H
#define FMW_TEXT_H

#include <stddef.h>

#include "fmw_model.h"

/* Python's repr(float) (shortest round trip), gnt_kit.config_files.fmt and format(v, "g"), into buf;
   each returns buf. */
const char *fmw_py_repr(double v, char *buf, size_t len);
const char *fmw_py_fmt(double v, char *buf, size_t len);
const char *fmw_py_g(double v, char *buf, size_t len);

/* The rule of a key (gnt_kit.config_files.number), the codes the builds generate into each FMU's data
   (fmu_packaging/native_fmu.py RULES); FMW_RULE_NONE: a value without a key rule. */
enum { FMW_RULE_NONE = 0, FMW_RULE_FINITE = 1, FMW_RULE_POSITIVE = 2, FMW_RULE_NONNEGATIVE = 3 };

/* What number() says of v under rule ("must be finite", "must be > 0", "must be >= 0"), NULL if v keeps it.
   Every code, FMW_RULE_NONE too, asks for a finite value. */
const char *fmw_number_rule(int rule, double v);

/* ProjectSlave._bound_problems for one value: "name = value: rule" into buf (the unit "1" not shown), 1; 0 if
   the value is finite and within [min, max]. */
int fmw_bound_problem(const char *name, const char *unit, double min, double max, double value, char *buf,
                      size_t len);

/* The parameter problems said so far: fmw_report logs "parameter <message>" as fmi2Error and keeps the
   message for fmw_mentioned ("name =" in an earlier message); start with {fi, NULL, 0, 0, 0}, end with
   fmw_report_free. */
typedef struct {
    FmwInstance *fi;
    char *said;
    size_t used, size;
    int problems;
} FmwReport;

void fmw_report(FmwReport *r, const char *message);
int fmw_mentioned(const FmwReport *r, const char *name);
void fmw_report_free(FmwReport *r);

#endif
