/* What a Driver.fmu build fixes: the driver file's structural data, generated as a C source
 * (driver_fmu_data.c) by fmu_packaging/native_driver.py and compiled into the FMU.
 *
 * Structural, as in the Python backend (fmu_packaging/recipes.py _driver: "cycle and route are structural"):
 * the cycle, the route with its arc-length table, the yaw-rate and the open-loop torque profiles. The
 * controller gains are parameters: `defaults` holds the file's values (DriverSpec's defaults where the
 * file has none), checked again at fmi2ExitInitializationMode with the rules of gnt_driver.config.CONTROLLER.
 *
 * Value references are the Python backend's (fmu_packaging.model_description.slave_scalars): the 5 inputs
 * (gnt_driver.variables.INPUTS: v0, w0, x0, y0, psi0), the 4 Real outputs (OUTPUTS: tau_cmd_r, tau_cmd_l,
 * v_ref, distance), the Boolean output cycle_done, then the parameters controller.* in CONTROLLER order. */
#ifndef DRIVER_FMU_DATA_H
#define DRIVER_FMU_DATA_H

#include "model.h"

#define DRIVER_N_INPUTS 5
#define DRIVER_N_OUTPUTS 4

typedef struct {
    const char *name;        /* the driver file's key path, e.g. "controller.mass_kg" */
    const char *unit;        /* FMI unit */
    int rule;                /* FMW_RULE_* of fmw_text.h (gnt_kit.config_files.number) */
    double min, max;         /* the declared range: config's "must lie in [min, max]" and the model description */
} driver_parameter_info;

typedef struct {
    const char *name, *unit;
    double min, max;         /* declared bounds (gnt_driver.variables) */
} driver_input_info;

typedef struct {
    gnt_driver_tables tables;
    const double *defaults;                        /* GNT_N_GAINS, CONTROLLER order */
    const driver_parameter_info *parameters;       /* GNT_N_GAINS, value-reference order */
    const driver_input_info *inputs;               /* DRIVER_N_INPUTS */
    const char *const *output_names;               /* DRIVER_N_OUTPUTS, then the Boolean's name */
    unsigned vr_outputs, vr_boolean, vr_parameters; /* first value reference of each */
} driver_fmu_data_t;

extern const driver_fmu_data_t driver_fmu_data;

#endif
