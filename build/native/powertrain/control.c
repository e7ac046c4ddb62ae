/* Torque allocation for one communication step: C mirror of powertrain/control.py (see control.h). The
 * Python's closures (charge_ok, terminal, bus_voltage_at) are a context record and static functions; the
 * bisections take the Python's number of steps, so the plan is the Python's bit for bit. */
#include <math.h>
#include <string.h>

#include "control.h"

static double py_max(double a, double b) { return b > a ? b : a; }
static double py_min(double a, double b) { return b < a ? b : a; }

/* ------------------------------------------------------------------ Plan */

void pt_plan_clear(pt_plan *plan) { memset(plan, 0, sizeof *plan); }

double pt_plan_lost(const pt_plan *plan, int cause)
{
    return plan->lost_wheel[0][cause - 1] + plan->lost_wheel[1][cause - 1];
}

int pt_plan_regen_limited(const pt_plan *plan)
{
    int s;
    for (s = 0; s < 2; s++)
        if (plan->braking[s] && PT_NONE < plan->cause[s] && plan->cause[s] <= PT_SOC_CEILING)
            return 1;
    return plan->cause[0] == PT_OVERSPEED || plan->cause[1] == PT_OVERSPEED;
}

int pt_plan_torque_limited(const pt_plan *plan)
{
    return plan->cause[0] >= PT_DRIVE_MOTOR_CURRENT || plan->cause[1] >= PT_DRIVE_MOTOR_CURRENT;
}

const char *pt_cause_text(int cause)
{
    switch (cause) {
    case PT_SPEED_FLOOR: return "regeneration limited by the speed floor (back-EMF below resistive and brush drops)";
    case PT_MOTOR_CURRENT: return "regeneration limited by the motor current limit";
    case PT_CHOPPER_CURRENT: return "regeneration limited by the chopper current limit";
    case PT_CHARGE_LIMIT: return "regeneration limited by the battery charge acceptance";
    case PT_SOC_CEILING: return "regeneration off: battery at its SOC ceiling";
    case PT_OVERSPEED:
        return "overspeed: the back-EMF exceeds the chopper's voltage range, the current is not controlled";
    case PT_DRIVE_MOTOR_CURRENT: return "drive torque limited by the motor current limit";
    case PT_DRIVE_CHOPPER_CURRENT: return "drive torque limited by the chopper current limit";
    case PT_DRIVE_VOLTAGE: return "drive torque limited by the chopper voltage (duty x battery voltage)";
    case PT_DISCHARGE_LIMIT: return "drive torque limited by the battery discharge current";
    case PT_VOLTAGE_FLOOR: return "drive torque limited by the battery voltage floor";
    case PT_SOC_FLOOR: return "drive torque off: battery at its SOC floor";
    default: return NULL;
    }
}

/* ------------------------------------------------------------------ helpers of the allocation */

/* _regen_wheel_torque: |wheel torque| [N m] with a generating current of the given magnitude */
static double regen_wheel_torque(double magnitude, double sign, double w_m, const pt_motor *m, const pt_gearbox *g)
{
    return fabs(pt_wheel_torque(pt_motor_torque(-sign * magnitude, w_m, m), w_m, g));
}

void pt_bus_draw(const pt_powertrain *pt, const double currents[2], const double omega[2], double *p0, double *k)
{
    const pt_motor *m = &pt->motor;
    const pt_chopper *c = &pt->chopper;
    int s;
    *p0 = pt->P_aux_W + 2.0 * c->P_quiescent_W;
    *k = 0.0;
    for (s = 0; s < 2; s++) {
        const double i = currents[s];
        *p0 += pt_steady_voltage(i, pt->gearbox.ratio * omega[s], m) * i + c->R_on_ohm * i * i;
        *k += fabs(i) * c->t_sw_s * c->f_sw_Hz;
    }
}

double pt_scale(pt_limit_fn ok, void *context, double lo, double hi)
{
    int k;
    if (ok(context, hi))
        return hi;
    for (k = 0; k < 50; k++) {
        const double mid = 0.5 * (lo + hi);
        if (ok(context, mid))
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

double pt_hold_weight(double w, double cmd)
{
    double speed;
    if (cmd >= 0.0)
        return 0.0;
    speed = py_min(py_max(2.0 - 2.0 * fabs(w) / PT_STANDSTILL_RAD_S, 0.0), 1.0);
    return speed * py_min(-cmd / PT_HOLD_TORQUE_NM, 1.0);
}

double pt_duty_current_bound(double v_max, double w_m, double sign, const pt_motor *m)
{
    const double back_emf = m->kt_Nm_per_A * sign * w_m;    /* against the current; helping it of the other sign */
    return py_max(v_max - back_emf - m->V_brush_V, 0.0) / m->Ra_ohm;
}

double pt_tightest_discharge_limit(pt_limit_fn current_ok, pt_limit_fn voltage_ok, void *context, int *cause)
{
    const double by_current = pt_scale(current_ok, context, 0.0, 1.0);
    const double by_voltage = pt_scale(voltage_ok, context, 0.0, 1.0);
    *cause = by_current < by_voltage ? PT_DISCHARGE_LIMIT : PT_VOLTAGE_FLOOR;
    return by_current < by_voltage ? by_current : by_voltage;
}

/* ------------------------------------------------------------------ _make_plan */

/* what _make_plan's closures see */
typedef struct {
    const pt_powertrain *pt;
    const pt_pack *pack;
    const double *omega;
    pt_plan *plan;
    double magnitude[2], sign[2], requested[2];
    double emf, accept;
    int driving[2];          /* _limit_duty_on_the_loaded_bus: the driving wheels */
} Allocation;

/* currents(scale_brake, scale_drive) */
static void currents(const Allocation *a, double scale_brake, double scale_drive, double out[2])
{
    int s;
    for (s = 0; s < 2; s++)
        out[s] = a->plan->braking[s] ? -a->sign[s] * a->magnitude[s] * scale_brake
                                     : a->sign[s] * a->magnitude[s] * scale_drive;
}

/* pack.terminal(emf, *bus_draw(pt, the currents, omega)) */
static int terminal_of(const Allocation *a, const double i[2], double *v, double *current)
{
    double p0, k;
    pt_bus_draw(a->pt, i, a->omega, &p0, &k);
    return pt_pack_terminal(a->pack, a->emf, p0, k, v, current);
}

static int charge_ok(void *context, double s)
{
    const Allocation *a = (const Allocation *)context;
    double i[2], v, current;
    currents(a, s, 1.0, i);
    terminal_of(a, i, &v, &current);
    return current >= -a->accept;
}

static int discharge_current_ok(void *context, double s)
{
    const Allocation *a = (const Allocation *)context;
    double i[2], v, current;
    int feasible;
    currents(a, 1.0, s, i);
    feasible = terminal_of(a, i, &v, &current);
    return feasible && current <= a->pt->battery.I_discharge_max_A;
}

static int discharge_voltage_ok(void *context, double s)
{
    const Allocation *a = (const Allocation *)context;
    double i[2], v, current;
    int feasible;
    currents(a, 1.0, s, i);
    feasible = terminal_of(a, i, &v, &current);
    return feasible && v >= a->pack->V_min;
}

/* _cut_regen: scale the generating currents, the regenerative torque they lose to `cause` */
static void cut_regen(Allocation *a, double scale, int cause)
{
    const pt_motor *m = &a->pt->motor;
    const pt_gearbox *g = &a->pt->gearbox;
    int s;
    for (s = 0; s < 2; s++)
        if (a->plan->braking[s] && a->magnitude[s] > 0) {
            const double w_m = g->ratio * a->omega[s];
            a->plan->lost_wheel[s][cause - 1] += (regen_wheel_torque(a->magnitude[s], a->sign[s], w_m, m, g)
                                                  - regen_wheel_torque(a->magnitude[s] * scale, a->sign[s], w_m, m, g)
                                                  ) * fabs(a->omega[s]);
            a->magnitude[s] *= scale;
            a->plan->cause[s] = cause;
        }
}

/* One wheel's request and its current bounds (the first loop of _make_plan). */
static void wheel_request(Allocation *a, int s, double cmd, int holding)
{
    const pt_powertrain *pt = a->pt;
    const pt_motor *m = &pt->motor;
    const pt_gearbox *g = &pt->gearbox;
    const pt_chopper *c = &pt->chopper;
    const double w = a->omega[s], w_m = g->ratio * w;
    const double i_req = (pt_motor_torque_for(cmd, w, g) + pt_motor_friction(w_m, m)) / m->kt_Nm_per_A;
    /* braking = the motor generates; a request below the drive's own drag is met by motoring the difference */
    const int generating = i_req * w < 0.0;
    const int braking = (cmd * w < 0.0 && fabs(w) > 0.5 * PT_STANDSTILL_RAD_S && generating) || holding;
    double bounds[3], amount;
    int causes[3], n = 0, k;
    a->plan->braking[s] = braking;
    if (holding) {
        a->sign[s] = 1.0;
        amount = 0.0;
        a->plan->cause[s] = PT_SPEED_FLOOR;             /* nothing to regenerate at standstill */
    } else if (braking) {
        a->sign[s] = copysign(1.0, w);
        amount = -a->sign[s] * i_req;                   /* generating: > 0 by the test above */
        causes[0] = PT_SPEED_FLOOR, bounds[0] = pt_regeneration_floor_current(w_m, m, c->R_on_ohm);
        causes[1] = PT_MOTOR_CURRENT, bounds[1] = m->I_max_A;
        causes[2] = PT_CHOPPER_CURRENT, bounds[2] = c->I_max_A;
        n = 3;
    } else {
        a->sign[s] = copysign(1.0, i_req);
        amount = fabs(i_req);
        causes[0] = PT_DRIVE_MOTOR_CURRENT, bounds[0] = m->I_max_A;
        causes[1] = PT_DRIVE_CHOPPER_CURRENT, bounds[1] = c->I_max_A;
        causes[2] = PT_DRIVE_VOLTAGE;                    /* at the EMF: the sag comes later */
        bounds[2] = pt_duty_current_bound(c->duty_max * a->emf, w_m, a->sign[s], m);
        n = 3;
    }
    for (k = 0; k < n; k++)
        if (amount > bounds[k]) {
            if (braking)
                a->plan->lost_wheel[s][causes[k] - 1] += (regen_wheel_torque(amount, a->sign[s], w_m, m, g)
                                                          - regen_wheel_torque(bounds[k], a->sign[s], w_m, m, g))
                                                         * fabs(w);
            a->plan->cause[s] = causes[k];               /* the tightest (last) cut is the one that binds */
            amount = bounds[k];
        }
    a->magnitude[s] = amount;
}

/* battery limits on charging (regeneration) */
static void charging_limits(Allocation *a, double soc)
{
    const pt_pack *pack = a->pack;
    double scale;
    if (!((a->plan->braking[0] && a->magnitude[0] > 0) || (a->plan->braking[1] && a->magnitude[1] > 0)))
        return;
    if (soc >= a->pt->battery.soc_max) {
        cut_regen(a, 0.0, PT_SOC_CEILING);
        return;
    }
    a->accept = pt_pack_charge_limit(pack, soc);
    if (pack->R0 > 0)
        a->accept = py_min(a->accept, py_max(pack->V_max - a->emf, 0.0) / pack->R0);    /* voltage ceiling */
    scale = pt_scale(charge_ok, a, 0.0, 1.0);
    if (scale < 1.0)
        cut_regen(a, scale, PT_CHARGE_LIMIT);
}

/* battery limits on discharging (driving) */
static void discharging_limits(Allocation *a, double soc)
{
    double scale;
    int cause, s;
    if (!((!a->plan->braking[0] && a->magnitude[0] > 0) || (!a->plan->braking[1] && a->magnitude[1] > 0)))
        return;
    if (soc <= a->pt->battery.soc_min) {
        scale = 0.0;
        cause = PT_SOC_FLOOR;
    } else {
        scale = pt_tightest_discharge_limit(discharge_current_ok, discharge_voltage_ok, a, &cause);
    }
    if (scale < 1.0)
        for (s = 0; s < 2; s++)
            if (!a->plan->braking[s] && a->magnitude[s] > 0) {
                a->magnitude[s] *= scale;
                a->plan->cause[s] = cause;
            }
}

/* bus_voltage_at(v) of _limit_duty_on_the_loaded_bus: the currents a(v) are left in magnitude */
static double bus_voltage_at(Allocation *a, double v)
{
    const pt_powertrain *pt = a->pt;
    double i[2], v_bus, current;
    int s;
    for (s = 0; s < 2; s++)
        if (a->driving[s])
            a->magnitude[s] = py_min(a->requested[s], pt_duty_current_bound(pt->chopper.duty_max * v,
                                                                             pt->gearbox.ratio * a->omega[s],
                                                                             a->sign[s], &pt->motor));
    currents(a, 1.0, 1.0, i);
    terminal_of(a, i, &v_bus, &current);
    return v_bus;
}

/* _limit_duty_on_the_loaded_bus: the bridge applies at most duty_max times the terminal voltage, which sags
   under the load; V_bus(a(V)) - V falls in V, so its one root is found by bisection in [0, V_bus(a(0))] */
static void limit_duty_on_the_loaded_bus(Allocation *a)
{
    double i[2], v, current, lo, hi;
    int s, k, held = 1;
    for (s = 0; s < 2; s++) {
        a->driving[s] = !a->plan->braking[s] && a->magnitude[s] > 0.0;
        a->requested[s] = a->magnitude[s];
    }
    if (!a->driving[0] && !a->driving[1])
        return;
    currents(a, 1.0, 1.0, i);
    terminal_of(a, i, &v, &current);
    bus_voltage_at(a, v);                         /* at the requests' own voltage */
    for (s = 0; s < 2; s++)
        if (a->driving[s] && a->magnitude[s] != a->requested[s])
            held = 0;
    if (held)
        return;                                   /* the requests hold at the voltage they leave: the root */
    lo = 0.0;
    hi = py_max(bus_voltage_at(a, 0.0), 0.0);
    for (k = 0; k < 80; k++) {                    /* 2^-80 of the bracket: round-off */
        const double mid = 0.5 * (lo + hi);
        if (bus_voltage_at(a, mid) > mid)
            lo = mid;
        else
            hi = mid;
    }
    bus_voltage_at(a, lo);                        /* the currents at the root (from below: within limits) */
    for (s = 0; s < 2; s++)
        if (a->driving[s] && a->magnitude[s] < a->requested[s] * (1.0 - 1e-12))
            a->plan->cause[s] = PT_DRIVE_VOLTAGE;
}

/* _make_plan: the allocation with the wheels flagged in hold held on the friction brakes */
static void make_plan_holding(const pt_powertrain *pt, const pt_pack *pack, const double omega[2],
                              const double tau_cmd[2], double soc, double v1, double v2, const int hold[2],
                              pt_plan *plan)
{
    const pt_motor *m = &pt->motor;
    const pt_gearbox *g = &pt->gearbox;
    Allocation a;
    int s;
    memset(&a, 0, sizeof a);
    pt_plan_clear(plan);
    a.pt = pt;
    a.pack = pack;
    a.omega = omega;
    a.plan = plan;
    a.emf = pt_pack_ocv(pack, soc) - v1 - v2;
    for (s = 0; s < 2; s++)
        wheel_request(&a, s, tau_cmd[s], hold[s]);
    charging_limits(&a, soc);
    discharging_limits(&a, soc);
    limit_duty_on_the_loaded_bus(&a);
    currents(&a, 1.0, 1.0, plan->i_ref);
    if (soc <= pt->battery.soc_min)              /* an empty pack is flagged even without a drive request */
        for (s = 0; s < 2; s++)
            if (!plan->braking[s])
                plan->cause[s] = PT_SOC_FLOOR;
    for (s = 0; s < 2; s++)       /* beyond the duty range the bridge cannot hold the current (model.motor_voltage) */
        if (m->kt_Nm_per_A * fabs(g->ratio * omega[s]) + m->V_brush_V > pt->chopper.duty_max * a.emf)
            plan->cause[s] = PT_OVERSPEED;
    for (s = 0; s < 2; s++)
        if (plan->braking[s]) {
            const double w_m = g->ratio * omega[s];
            const double delivered = fabs(pt_wheel_torque(pt_motor_torque(plan->i_ref[s], w_m, m), w_m, g));
            plan->tau_brake[s] = py_max(fabs(tau_cmd[s]) - delivered, 0.0);
            if (hold[s])                          /* held at standstill: all brake power, lost to the speed floor */
                plan->lost_wheel[s][PT_SPEED_FLOOR - 1] = plan->tau_brake[s] * fabs(omega[s]);
        }
}

void pt_make_plan(const pt_powertrain *pt, const pt_pack *pack, const double omega[2], const double tau_cmd[2],
                  double soc, double v1, double v2, pt_plan *plan)
{
    const double weights[2] = {pt_hold_weight(omega[0], tau_cmd[0]), pt_hold_weight(omega[1], tau_cmd[1])};
    int held_flags[2], moving_flags[2], s, c;
    pt_plan moving;
    for (s = 0; s < 2; s++) {
        held_flags[s] = weights[s] > 0.0;
        moving_flags[s] = weights[s] == 1.0;
    }
    if ((weights[0] == 0.0 || weights[0] == 1.0) && (weights[1] == 0.0 || weights[1] == 1.0)) {
        make_plan_holding(pt, pack, omega, tau_cmd, soc, v1, v2, moving_flags, plan);
        return;
    }
    make_plan_holding(pt, pack, omega, tau_cmd, soc, v1, v2, held_flags, plan);
    make_plan_holding(pt, pack, omega, tau_cmd, soc, v1, v2, moving_flags, &moving);
    for (s = 0; s < 2; s++) {
        const double x = weights[s];
        plan->i_ref[s] = x * plan->i_ref[s] + (1.0 - x) * moving.i_ref[s];
        plan->tau_brake[s] = x * plan->tau_brake[s] + (1.0 - x) * moving.tau_brake[s];
        for (c = 0; c < PT_N_REGEN; c++)          /* blended as the brake torque is */
            plan->lost_wheel[s][c] = x * plan->lost_wheel[s][c] + (1.0 - x) * moving.lost_wheel[s][c];
        if (x < 0.5) {
            plan->braking[s] = moving.braking[s];
            plan->cause[s] = moving.cause[s];
        }
    }
}
