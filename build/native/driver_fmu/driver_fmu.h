/* Driver as a native FMU (Co-Simulation only): the data of one instance and the checks.
 *
 *   driver_fmu.c   the FmwModel of build/native/fmi2/fmw_model.h over the C driver (build/native/gnt_driver/):
 *                  variables, initialization, steps, FMU states (fmu_packaging/driver_slave.py on slave_base.py)
 *   checks.c       parameter and input rules with the Python backend's messages, numbers printed as Python does
 *
 * The driver file's structural data is driver_fmu_data (driver_fmu_data.h, generated per build). Everything
 * of an instance is in its DriverFmu, which holds no pointer but the driver's to the const tables (the FMU
 * state is serialized field by field): two instances run in two threads. */
#ifndef DRIVER_FMU_H
#define DRIVER_FMU_H

#include <stddef.h>

#include "driver_fmu_data.h"
#include "fmw_model.h"
#include "fmw_text.h"
#include "model.h"

typedef struct {
    /* what the environment sets */
    double gain[GNT_N_GAINS];              /* the controller.* parameters, value-reference order */
    double u_set[DRIVER_N_INPUTS];         /* inputs as set (v0, w0, x0, y0, psi0) */
    double u_valid[DRIVER_N_INPUTS];       /* the last inputs that passed their rules: outputs use them */
    double start_time;                     /* s, fmi2SetupExperiment's */
    /* the driver built from gain (DriverSlave._build): its state and the command of the last step */
    int built;
    gnt_driver driver;
    int has_command;                       /* 0 before the first step: outputs command from the inputs */
    double command[2];                     /* N m, right and left */
    /* outputs, computed when read (ProjectSlave._outputs_dirty): not state */
    int out_valid;
    double out[DRIVER_N_OUTPUTS];
    int cycle_done;
} DriverFmu;

/* The problem of input k at value u ("v0 = nan: must be finite", "... above its bound max = 1000 m/s"), as
   ProjectSlave._bound_problems; 0 if it keeps its rules. */
int driver_input_problem(int k, double u, char *buf, size_t len);

/* The [controller] rules of driver_from_dict on the parameter values, each problem logged as an error
   ("parameter controller.mass_kg = -1: must be > 0"). Returns the number of problems. */
int driver_check_parameters(FmwInstance *fi, const double gain[GNT_N_GAINS]);

#endif
