/* Component laws of the electric drive: C mirror of powertrain/components.py (function by function).
 *
 * Sign conventions (SI): motor current i > 0 and motor torque > 0 drive the wheel forward; I_batt > 0
 * discharges the pack; every loss >= 0. Each function works on one operating point. The records hold the
 * powertrain file's values (powertrain/config.py: Motor, Gearbox, Chopper, Battery) in SI units; the pack
 * (pt_pack) is derived from the battery's cell values as Pack.__init__ derives it.
 *
 * C99, libc and libm only, no mutable global or static data. */
#ifndef PT_COMPONENTS_H
#define PT_COMPONENTS_H

#define PT_OCV_MAX 64            /* points of the OCV(SOC) table a build may have */

typedef struct {
    double Ra_ohm, La_H, kt_Nm_per_A, V_brush_V, I_brush_A, T_coulomb_Nm, b_viscous_Nm_s, w_coulomb_rad_s, I_max_A;
} pt_motor;

typedef struct {
    double ratio, eta_forward, eta_backward;     /* motor speed / wheel speed; efficiencies [1] */
} pt_gearbox;

typedef struct {
    double R_on_ohm, f_sw_Hz, t_sw_s, duty_max, I_max_A, P_quiescent_W, tau_current_s;
} pt_chopper;

typedef struct {                 /* cell values (config.Battery) */
    int cells_series, cells_parallel, n_ocv;
    double capacity_Ah;
    double ocv_soc[PT_OCV_MAX], ocv_V[PT_OCV_MAX];     /* SOC grid [1], cell OCV [V] */
    double R0_ohm, R1_ohm, C1_F, R2_ohm, C2_F, coulombic_efficiency;
    double soc_min, soc_max, soc_initial, V_cell_min_V, V_cell_max_V, I_discharge_max_A, I_charge_max_A;
    double soc_taper_start;
} pt_battery;

typedef struct {                 /* components.Pack: the pack from the cells */
    const pt_battery *b;
    double R0, R1, C1, R2, C2;   /* Ohm, F */
    double capacity_C;           /* A s */
    double ocv[PT_OCV_MAX];      /* pack OCV on b->ocv_soc [V] */
    double V_min, V_max;         /* V */
} pt_pack;

typedef struct {                 /* config.Lumped: the dissertation's chain (eq. 2.8, 3.1) */
    double eta_battery, eta_inverter, eta_motor, eta_transmission, eta_regen, torque_max_Nm, power_max_W;
} pt_lumped;

#define PT_MAP_MAX 128           /* points per axis of an efficiency map a build may have */

typedef struct {                 /* config.EfficiencyMap; the arrays point into the packed parameters */
    int n_speed, n_torque;
    const double *speed_rad_s, *torque_Nm, *efficiency, *torque_max_Nm;   /* efficiency: row-major, speed rows */
    double base_torque_Nm, base_speed_rad_s;
} pt_map;

enum { PT_PHYSICAL = 0, PT_MAP = 1, PT_LUMPED = 2 };

typedef struct {                 /* config.Powertrain (sections a mode does not use are zero) */
    int mode;                    /* PT_PHYSICAL, PT_MAP, PT_LUMPED */
    double P_aux_W;
    pt_motor motor;
    pt_gearbox gearbox;
    pt_chopper chopper;
    pt_battery battery;
    pt_map map;
    pt_lumped lumped;
} pt_powertrain;

/* motor: brush_drop [V], motor_friction [N m], motor_torque [N m], motor_loss [W], steady_voltage [V] */
double pt_brush_drop(double i, const pt_motor *m);
double pt_motor_friction(double w_m, const pt_motor *m);
double pt_motor_torque(double i, double w_m, const pt_motor *m);
double pt_motor_loss(double i, double w_m, const pt_motor *m);
/* the same with the tanh terms given (brush = brush_drop(i), friction = motor_friction(w_m)): a stepper holds
   those fixed by a step */
double pt_motor_torque_of(double i, double friction, const pt_motor *m);
double pt_motor_loss_of(double i, double w_m, double brush, double friction, const pt_motor *m);
double pt_steady_voltage(double i, double w_m, const pt_motor *m);
/* regeneration_floor_current [A] (60 bisections, as the Python) and regeneration_floor_speed [rad/s] */
double pt_regeneration_floor_current(double w_m, const pt_motor *m, double r_on);
double pt_regeneration_floor_speed(const pt_motor *m, const pt_gearbox *g);

/* gearbox: wheel_torque and its inverse motor_torque_for [N m] */
double pt_wheel_torque(double tau_m, double w_m, const pt_gearbox *g);
double pt_motor_torque_for(double tau_w, double omega_w, const pt_gearbox *g);

/* chopper: chopper_losses (conduction, switching) [W]; voltage_window [V] */
void pt_chopper_losses(double i, double v_bus, const pt_chopper *c, double *conduction, double *switching);
void pt_voltage_window(int braking, double omega_w, double v_bus, const pt_chopper *c, double *lo, double *hi);

/* numpy.interp(x, xp, fp) for increasing xp of n >= 1 points, bit for bit (numpy's arr_interp) */
double pt_np_interp(double x, const double *xp, const double *fp, int n);

/* battery: Pack and its methods */
void pt_pack_init(pt_pack *p, const pt_battery *b);
double pt_pack_ocv(const pt_pack *p, double soc);
double pt_pack_charge_limit(const pt_pack *p, double soc);
/* terminal voltage *v [V] and current *i [A] for a load p0 + k V [W]; returns feasible (0: voltage collapse) */
int pt_pack_terminal(const pt_pack *p, double emf, double p0, double k, double *v, double *i);
double pt_pack_chemical_current(const pt_pack *p, double current);
double pt_pack_loss(const pt_pack *p, double current, double v1, double v2, double ocv);
void pt_pack_rc_rates(const pt_pack *p, double current, double v1, double v2, double *d1, double *d2);
double pt_pack_stored_rc_energy(const pt_pack *p, double v1, double v2);

#endif
