/* Component laws of the electric drive: C mirror of powertrain/components.py (see components.h). Each
 * expression keeps the Python's order of operations, so the results are the Python's bit for bit (with the
 * same libm). */
#include <math.h>

#include "components.h"

/* Python's max(a, b) and min(a, b): the first argument unless the second is strictly beyond it */
static double py_max(double a, double b) { return b > a ? b : a; }

/* ------------------------------------------------------------------ motor */

/* brush_drop: V_b tanh(i / I_b) [V], smooth through zero current */
double pt_brush_drop(double i, const pt_motor *m) { return m->V_brush_V * tanh(i / m->I_brush_A); }

/* motor_friction: Coulomb (smooth sign) + viscous [N m] at the motor shaft */
double pt_motor_friction(double w_m, const pt_motor *m)
{
    return m->T_coulomb_Nm * tanh(w_m / m->w_coulomb_rad_s) + m->b_viscous_Nm_s * w_m;
}

/* motor_torque: kt i - friction(w_m) [N m] (ke = kt in SI); _of: with friction = motor_friction(w_m) given */
double pt_motor_torque_of(double i, double friction, const pt_motor *m) { return m->kt_Nm_per_A * i - friction; }

double pt_motor_torque(double i, double w_m, const pt_motor *m)
{
    return pt_motor_torque_of(i, pt_motor_friction(w_m, m), m);
}

/* motor_loss: copper, brush and friction losses [W]; _of: with brush = brush_drop(i), friction =
   motor_friction(w_m) given */
double pt_motor_loss_of(double i, double w_m, double brush, double friction, const pt_motor *m)
{
    return m->Ra_ohm * i * i + brush * i + friction * w_m;
}

double pt_motor_loss(double i, double w_m, const pt_motor *m)
{
    return pt_motor_loss_of(i, w_m, pt_brush_drop(i, m), pt_motor_friction(w_m, m), m);
}

/* steady_voltage: Ra i + V_brush(i) + ke w_m [V] */
double pt_steady_voltage(double i, double w_m, const pt_motor *m)
{
    return m->Ra_ohm * i + pt_brush_drop(i, m) + m->kt_Nm_per_A * w_m;
}

/* regeneration_floor_current: the largest |i| [A] with (Ra + R_on) |i| + V_b tanh(|i|/I_b) <= ke |w_m|, by the
   Python's 60 bisections (the back-EMF must beat the resistive and brush drops to push power into the bus) */
double pt_regeneration_floor_current(double w_m, const pt_motor *m, double r_on)
{
    const double emf = m->kt_Nm_per_A * fabs(w_m), resistance = m->Ra_ohm + r_on;
    double lo = 0.0, hi = emf / resistance;
    int k;
    for (k = 0; k < 60; k++) {
        const double mid = 0.5 * (lo + hi);
        if (resistance * mid + m->V_brush_V * tanh(mid / m->I_brush_A) > emf)
            hi = mid;
        else
            lo = mid;
    }
    return lo;
}

/* regeneration_floor_speed: V_b / (ke G) [rad/s] at the wheel */
double pt_regeneration_floor_speed(const pt_motor *m, const pt_gearbox *g)
{
    return m->V_brush_V / (m->kt_Nm_per_A * g->ratio);
}

/* ------------------------------------------------------------------ gearbox */

/* wheel_torque: the efficiency multiplies the power in its direction */
double pt_wheel_torque(double tau_m, double w_m, const pt_gearbox *g)
{
    if (tau_m * w_m >= 0.0)                            /* the motor drives the wheel */
        return g->ratio * g->eta_forward * tau_m;
    return g->ratio * tau_m / g->eta_backward;         /* the wheel drives the motor */
}

/* motor_torque_for: the inverse of wheel_torque */
double pt_motor_torque_for(double tau_w, double omega_w, const pt_gearbox *g)
{
    if (tau_w * omega_w >= 0.0)
        return tau_w / (g->ratio * g->eta_forward);
    return tau_w * g->eta_backward / g->ratio;
}

/* ------------------------------------------------------------------ chopper */

/* chopper_losses: R_on i^2 and V_bus |i| t_sw f_sw [W] */
void pt_chopper_losses(double i, double v_bus, const pt_chopper *c, double *conduction, double *switching)
{
    *conduction = c->R_on_ohm * i * i;
    *switching = v_bus * fabs(i) * c->t_sw_s * c->f_sw_Hz;
}

/* voltage_window: +-duty_max V_bus; while braking only the motion's sign (no plugging) */
void pt_voltage_window(int braking, double omega_w, double v_bus, const pt_chopper *c, double *lo, double *hi)
{
    const double v_max = c->duty_max * v_bus;
    if (!braking) {
        *lo = -v_max;
        *hi = v_max;
    } else if (omega_w > 0) {
        *lo = 0.0;
        *hi = v_max;
    } else {
        *lo = -v_max;
        *hi = 0.0;
    }
}

/* ------------------------------------------------------------------ numpy.interp */

/* numpy's arr_interp for one x (numpy/_core/src/multiarray/compiled_base.c): held at the ends, the interval
   with xp[j] <= x < xp[j+1], the knot's value when x is on it, slope (x - xp[j]) + fp[j] in between */
double pt_np_interp(double x, const double *xp, const double *fp, int n)
{
    int lo = 0, hi = n - 1;
    double slope, value;
    if (isnan(x))
        return x;
    if (x > xp[n - 1])
        return fp[n - 1];
    if (x < xp[0])
        return fp[0];
    if (n == 1 || x == xp[n - 1])
        return fp[n - 1];
    while (hi - lo > 1) {                    /* xp[lo] <= x < xp[hi] */
        const int mid = (lo + hi) / 2;
        if (x < xp[mid])
            hi = mid;
        else
            lo = mid;
    }
    if (xp[lo] == x)
        return fp[lo];
    slope = (fp[lo + 1] - fp[lo]) / (xp[lo + 1] - xp[lo]);
    value = slope * (x - xp[lo]) + fp[lo];
    if (isnan(value)) {                      /* numpy: try the other end; equal values give that value */
        value = slope * (x - xp[lo + 1]) + fp[lo + 1];
        if (isnan(value) && fp[lo] == fp[lo + 1])
            value = fp[lo];
    }
    return value;
}

/* ------------------------------------------------------------------ battery pack */

/* Pack.__init__: Ns series, Np parallel cells */
void pt_pack_init(pt_pack *p, const pt_battery *b)
{
    const double ns = b->cells_series, np_ = b->cells_parallel;
    int k;
    p->b = b;
    p->R0 = ns * b->R0_ohm / np_;
    p->R1 = ns * b->R1_ohm / np_;
    p->C1 = b->C1_F * np_ / ns;
    p->R2 = ns * b->R2_ohm / np_;
    p->C2 = b->C2_F * np_ / ns;
    p->capacity_C = b->capacity_Ah * 3600.0 * np_;      /* Battery.capacity_C */
    for (k = 0; k < b->n_ocv; k++)
        p->ocv[k] = b->ocv_V[k] * ns;
    p->V_min = ns * b->V_cell_min_V;
    p->V_max = ns * b->V_cell_max_V;
}

/* Pack.ocv: linear in the OCV(SOC) table, held at its ends [V] */
double pt_pack_ocv(const pt_pack *p, double soc) { return pt_np_interp(soc, p->b->ocv_soc, p->ocv, p->b->n_ocv); }

/* Pack.charge_limit: I_charge_max, tapering linearly to 0 at soc_max [A] */
double pt_pack_charge_limit(const pt_pack *p, double soc)
{
    const pt_battery *b = p->b;
    if (soc >= b->soc_max)
        return 0.0;
    if (soc <= b->soc_taper_start || b->soc_max <= b->soc_taper_start)
        return b->I_charge_max_A;
    return b->I_charge_max_A * (b->soc_max - soc) / (b->soc_max - b->soc_taper_start);
}

/* Pack.terminal: V I = p0 + k V with V = emf - R0 I; beyond the maximum-power point (voltage collapse) that
   point, with feasible 0 */
int pt_pack_terminal(const pt_pack *p, double emf, double p0, double k, double *v, double *i)
{
    double a, disc;
    if (p->R0 == 0.0) {
        *v = emf;
        *i = p0 / emf + k;
        return 1;
    }
    a = emf + k * p->R0;
    disc = a * a - 4.0 * p->R0 * (p0 + k * emf);
    *i = (a - sqrt(py_max(disc, 0.0))) / (2.0 * p->R0);
    *v = emf - p->R0 * *i;
    return disc >= 0.0;
}

/* Pack.chemical_current: all of a discharge, eta_c of a charge [A] */
double pt_pack_chemical_current(const pt_pack *p, double current)
{
    return current >= 0.0 ? current : p->b->coulombic_efficiency * current;
}

/* Pack.loss: R0, RC-resistor and coulombic losses [W] */
double pt_pack_loss(const pt_pack *p, double current, double v1, double v2, double ocv)
{
    double loss = p->R0 * current * current + (p->R1 > 0 ? v1 * v1 / p->R1 : 0.0);
    loss += p->R2 > 0 ? v2 * v2 / p->R2 : 0.0;
    if (current < 0.0)
        loss += (1.0 - p->b->coulombic_efficiency) * ocv * -current;
    return loss;
}

/* Pack.rc_rates: dV1/dt, dV2/dt [V/s] (a pair with R = 0 is absent) */
void pt_pack_rc_rates(const pt_pack *p, double current, double v1, double v2, double *d1, double *d2)
{
    *d1 = p->R1 > 0 ? current / p->C1 - v1 / (p->R1 * p->C1) : 0.0;
    *d2 = p->R2 > 0 ? current / p->C2 - v2 / (p->R2 * p->C2) : 0.0;
}

/* Pack.stored_rc_energy [J] */
double pt_pack_stored_rc_energy(const pt_pack *p, double v1, double v2)
{
    return 0.5 * p->C1 * v1 * v1 + (p->R2 > 0 ? 0.5 * p->C2 * v2 * v2 : 0.0);
}
