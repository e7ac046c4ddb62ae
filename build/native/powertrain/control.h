/* Torque allocation for one communication step (quasi-static): C mirror of powertrain/control.py.
 *
 * Given the wheel speeds and the torque each wheel is asked for, decide the motor current references, the
 * friction-brake torques and which limit acted (cause codes below). A braking request is met first by the
 * motor as a generator within, in this order, the speed floor, the motor current limit, the chopper current
 * limit, the battery's charge acceptance (with its voltage ceiling) and the SOC ceiling; each reduction of
 * regenerative wheel torque is attributed to the limit that caused it (lost_wheel [W]). A driving request is
 * cut by the motor and chopper current limits, the chopper voltage (duty) limit on the loaded bus, the
 * battery discharge current, the voltage floor and the SOC floor. At standstill the friction brakes hold a
 * wheel asked to brake, blended with the moving allocation (hold_weight). Wheel index 0 is right, 1 left. */
#ifndef PT_CONTROL_H
#define PT_CONTROL_H

#include "components.h"

/* cause codes (control.py): regeneration limits, then driving limits */
enum {
    PT_NONE = 0, PT_SPEED_FLOOR = 1, PT_MOTOR_CURRENT = 2, PT_CHOPPER_CURRENT = 3, PT_CHARGE_LIMIT = 4,
    PT_SOC_CEILING = 5, PT_OVERSPEED = 6, PT_DRIVE_MOTOR_CURRENT = 11, PT_DRIVE_CHOPPER_CURRENT = 12,
    PT_DRIVE_VOLTAGE = 13, PT_DISCHARGE_LIMIT = 14, PT_VOLTAGE_FLOOR = 15, PT_SOC_FLOOR = 16
};
#define PT_N_REGEN 5                 /* REGEN_LIMITS: causes 1..5, lost_wheel[s][cause - 1] */
#define PT_MAX_CAUSE 16
#define PT_STANDSTILL_RAD_S 0.01     /* below it a positive request drives and a negative one holds */
#define PT_HOLD_TORQUE_NM 0.1        /* a smaller negative request at standstill is only partly held */

typedef struct {                     /* control.Plan, per wheel; tau_wheel: the quasi-static modes' torques */
    double i_ref[2];                 /* A */
    int braking[2];
    double tau_brake[2];             /* N m, friction-brake magnitude */
    int cause[2];
    double lost_wheel[2][PT_N_REGEN];   /* W of regenerative wheel power each limit took */
    double tau_wheel[2];             /* N m (0 in physical mode, as getattr(plan, "tau_wheel", [0, 0])) */
} pt_plan;

/* Plan() and its properties lost (W per limit, both wheels), regen_limited, torque_limited */
void pt_plan_clear(pt_plan *plan);
double pt_plan_lost(const pt_plan *plan, int cause);
int pt_plan_regen_limited(const pt_plan *plan);
int pt_plan_torque_limited(const pt_plan *plan);
/* CAUSE_TEXT (NULL for an unknown code) */
const char *pt_cause_text(int cause);

/* bus_draw: quasi-static load on the battery, P = p0 + k V_bus */
void pt_bus_draw(const pt_powertrain *pt, const double currents[2], const double omega[2], double *p0, double *k);
/* hold_weight [0, 1] */
double pt_hold_weight(double w, double cmd);
/* duty_current_bound [A] */
double pt_duty_current_bound(double v_max, double w_m, double sign, const pt_motor *m);

/* _scale: the largest s in [lo, hi] with ok(s) (monotonic), by the Python's 50 bisections */
typedef int (*pt_limit_fn)(void *context, double s);
double pt_scale(pt_limit_fn ok, void *context, double lo, double hi);
/* tightest_discharge_limit: scale and cause (DISCHARGE_LIMIT or VOLTAGE_FLOOR) */
double pt_tightest_discharge_limit(pt_limit_fn current_ok, pt_limit_fn voltage_ok, void *context, int *cause);

/* make_plan (physical mode), from the wheel speeds omega [rad/s], the requests tau_cmd [N m] and the
   battery state soc [1], v1, v2 [V] */
void pt_make_plan(const pt_powertrain *pt, const pt_pack *pack, const double omega[2], const double tau_cmd[2],
                  double soc, double v1, double v2, pt_plan *plan);

#endif
