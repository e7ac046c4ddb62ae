/* Parameter and input rules of Driver.fmu with the Python backend's messages, word for word:
 *
 *   - parameters (fmi2ExitInitializationMode): gnt_driver.config.driver_from_dict's [controller] checks, in
 *     CONTROLLER order: gnt_kit.config_files.number's rule ("controller.mass_kg = -1: must be > 0"), then the
 *     declared range ("controller.mass_kg = 1e+300: must lie in [0, 10000000]"). ProjectSlave._build_checked's
 *     pass over the declared bounds adds nothing here: the bounds are the same Key's min and max, and every
 *     value outside them was named by these messages already;
 *   - inputs (fmi2DoStep): ProjectSlave._bound_problems, finite and within the declared bounds.
 *
 * Numbers are printed as Python prints them, and the bounds worded, by the wrapper's build/native/fmi2/fmw_text.c
 * (shared by every native FMU). */
#include <stdio.h>

#include "driver_fmu.h"

#define MESSAGE 512

/* ------------------------------------------------------------------ inputs */

int driver_input_problem(int k, double u, char *buf, size_t len)
{
    const driver_input_info *in = &driver_fmu_data.inputs[k];
    return fmw_bound_problem(in->name, in->unit, in->min, in->max, u, buf, len);
}

/* ------------------------------------------------------------------ parameters */

/* The problem of one [controller] value (config_files.number's rule, then config's range), or 0. */
static int parameter_problem(const driver_parameter_info *p, double v, char *buf, size_t len)
{
    char a[40], lo[40], hi[40];
    const char *rule = fmw_number_rule(p->rule, v);
    if (rule)
        return snprintf(buf, len, "%s = %s: %s", p->name, fmw_py_fmt(v, a, sizeof a), rule), 1;
    if (!(p->min <= v && v <= p->max))
        return snprintf(buf, len, "%s = %s: must lie in [%s, %s]", p->name, fmw_py_fmt(v, a, sizeof a),
                        fmw_py_fmt(p->min, lo, sizeof lo), fmw_py_fmt(p->max, hi, sizeof hi)), 1;
    return 0;
}

int driver_check_parameters(FmwInstance *fi, const double gain[GNT_N_GAINS])
{
    char text[MESSAGE];
    int k, problems = 0;
    for (k = 0; k < GNT_N_GAINS; k++)
        if (parameter_problem(&driver_fmu_data.parameters[k], gain[k], text, sizeof text)) {
            fmw_log(fi, fmi2Error, "parameter %s", text);
            problems++;
        }
    return problems;
}
