/* What a GNTVehicle build fixes: the structural data of one vehicle file, generated as a C source by
 * fmu_packaging/native_build.py (fmu_packaging/native_data.py writes it) and compiled into the FMU.
 *
 * Everything a user can change is a parameter value here, checked again at fmi2ExitInitializationMode;
 * nothing is precomputed from it. The value vector `defaults` is the packed parameter array of
 * build/native/gnt_fmu/model.h (values [0, n_packed)) followed by the settings that are FMU parameters
 * but not model parameters: initial.x, initial.y, initial.psi[0..N], initial.omega_r0, initial.omega_l0,
 * integrator.rtol, integrator.atol (from slot_initial on). Structural (not parameters, as in the Python
 * backend): the number of trailers, the hitch geometry L and Lh, the height map, the terrain areas and
 * the smoothing length.
 *
 * Value references are those of the Python backend: the 6 inputs, the outputs in
 * gnt_fmu.variables.output_variables order, the parameters in parameter_variables order; the native FMU
 * adds its continuous states and their derivatives after them (Model Exchange). */
#ifndef GNT_VEHICLE_DATA_H
#define GNT_VEHICLE_DATA_H

#include <stddef.h>

/* check_order entry of the LuGre rule mu_c <= mu_s of terrain.lugre (gnt_fmu.surfaces.lugre_overrides) */
#define GNT_CHECK_LUGRE_ORDER (-1)

typedef struct {
    const char *name;        /* the vehicle file's key path, e.g. "segment[2].m" */
    const char *unit;        /* FMI unit, "1" for none */
    int slot;                /* index in the value vector */
    int rule;                /* FMW_RULE_* of fmw_text.h (gnt_fmu/keys.py, gnt_kit.config_files.number) */
    double min, max;         /* declared bounds (model description) */
} gnt_parameter_info;

typedef struct {
    const char *name, *unit;
    double min, max;         /* declared bounds */
} gnt_input_info;

typedef struct {
    int n_segments;          /* N + 1 */
    int friction;            /* GNT_ROLLING or GNT_LUGRE (model.h) */
    int n_states, n_outputs;
    size_t n_packed;         /* length of the packed parameter array (model.h) */
    size_t n_values;         /* n_packed + n_segments + 6 */
    const double *defaults;  /* n_values: the vehicle file's values */
    int slot_initial;        /* initial.x, then initial.y, psi[0..N], omega_r0, omega_l0 */
    int slot_rtol, slot_atol;
    int slot_mu_s, slot_mu_c;                 /* terrain.lugre outside every area */
    int n_parameters;
    const gnt_parameter_info *parameters;     /* value-reference order */
    int n_checks;
    const int *check_order;  /* parameter indices in vehicle_from_dict's order; GNT_CHECK_LUGRE_ORDER */
    const gnt_input_info *inputs;             /* 6, INPUT_NAMES order */
    const char *const *output_names;          /* n_outputs, output_variables order */
    const unsigned char *output_depends;      /* n_outputs: bit k = direct feedthrough of input k */
    unsigned vr_outputs, vr_parameters, vr_states, vr_derivatives;   /* first value reference of each */
} gnt_vehicle_data_t;

extern const gnt_vehicle_data_t gnt_vehicle_data;

#endif
