/* The powertrain model: C mirror of powertrain/model.py (see model.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"

static double py_max(double a, double b) { return b > a ? b : a; }

/* ------------------------------------------------------------------ the packed parameters */

size_t pt_packed_size(int n_ocv, int n_speed, int n_torque)
{
    return PT_P_HEADER + 2 * (size_t)n_ocv + (size_t)n_speed + (size_t)n_torque + (size_t)n_speed * n_torque
           + (size_t)n_speed;
}

static void unpack_records(pt_powertrain *pt, const double *p)
{
    const double *m = p + PT_P_MOTOR, *g = p + PT_P_GEARBOX, *c = p + PT_P_CHOPPER, *l = p + PT_P_LUMPED;
    const double *b = p + PT_P_BATTERY;
    pt->mode = (int)p[PT_P_MODE];
    pt->P_aux_W = p[PT_P_AUX];
    pt->motor = (pt_motor){m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]};
    pt->gearbox = (pt_gearbox){g[0], g[1], g[2]};
    pt->chopper = (pt_chopper){c[0], c[1], c[2], c[3], c[4], c[5], c[6]};
    pt->lumped = (pt_lumped){l[0], l[1], l[2], l[3], l[4], l[5], l[6]};
    pt->battery.cells_series = (int)b[0];
    pt->battery.cells_parallel = (int)b[1];
    pt->battery.capacity_Ah = b[2];
    pt->battery.R0_ohm = b[3];
    pt->battery.R1_ohm = b[4];
    pt->battery.C1_F = b[5];
    pt->battery.R2_ohm = b[6];
    pt->battery.C2_F = b[7];
    pt->battery.coulombic_efficiency = b[8];
    pt->battery.soc_min = b[9];
    pt->battery.soc_max = b[10];
    pt->battery.soc_initial = b[11];
    pt->battery.V_cell_min_V = b[12];
    pt->battery.V_cell_max_V = b[13];
    pt->battery.I_discharge_max_A = b[14];
    pt->battery.I_charge_max_A = b[15];
    pt->battery.soc_taper_start = b[16];
}

int pt_drive_init(pt_drive *d, const double *packed, size_t n, char *err, size_t len)
{
    pt_powertrain *pt = &d->pt;
    int n_ocv, n_speed, n_torque, k;
    const double *tables;
    memset(d, 0, sizeof *d);
    if (n < PT_P_HEADER || packed[PT_P_VERSION] != PT_PARAMS_VERSION)
        return snprintf(err, len, "not a packed powertrain of version %d (%lu values)", PT_PARAMS_VERSION,
                        (unsigned long)n), -1;
    n_ocv = (int)packed[PT_P_N_OCV];
    n_speed = (int)packed[PT_P_N_SPEED];
    n_torque = (int)packed[PT_P_N_TORQUE];
    if (n_ocv < 2 || n_ocv > PT_OCV_MAX || n_speed < 0 || n_speed > PT_MAP_MAX || n_torque < 0 ||
        n_torque > PT_MAP_MAX || n != pt_packed_size(n_ocv, n_speed, n_torque))
        return snprintf(err, len, "table sizes %d (OCV), %d x %d (map) do not fit %lu values", n_ocv, n_speed,
                        n_torque, (unsigned long)n), -1;
    unpack_records(pt, packed);
    if (pt->mode < PT_PHYSICAL || pt->mode > PT_LUMPED || (pt->mode == PT_MAP && (n_speed < 2 || n_torque < 2)) ||
        pt->battery.cells_series < 1 || pt->battery.cells_parallel < 1)
        return snprintf(err, len, "mode %d with a %d x %d map and %d x %d cells", pt->mode, n_speed, n_torque,
                        pt->battery.cells_series, pt->battery.cells_parallel), -1;
    tables = packed + PT_P_HEADER;
    pt->battery.n_ocv = n_ocv;
    for (k = 0; k < n_ocv; k++) {
        pt->battery.ocv_soc[k] = tables[k];
        pt->battery.ocv_V[k] = tables[n_ocv + k];
    }
    tables += 2 * n_ocv;
    pt->map.n_speed = n_speed;
    pt->map.n_torque = n_torque;
    pt->map.speed_rad_s = tables;
    pt->map.torque_Nm = tables + n_speed;
    pt->map.efficiency = tables + n_speed + n_torque;
    pt->map.torque_max_Nm = tables + n_speed + n_torque + (size_t)n_speed * n_torque;
    pt->map.base_torque_Nm = packed[PT_P_BASE_TORQUE];
    pt->map.base_speed_rad_s = packed[PT_P_BASE_SPEED];
    pt_pack_init(&d->pack, &pt->battery);
    pt_qs_init(&d->qs, pt, &d->pack);
    return 0;
}

/* ------------------------------------------------------------------ physical mode */

/* motor_voltage: feed-forward plus proportional current control, saturated at the duty range (braking: never
   against the motion). Asked beyond the range on the back-EMF's side (overspeed), the bridge is off: the
   freewheeling diodes clamp the terminals to the battery rails. */
void pt_motor_voltage(double i, double w_m, double i_ref, int braking, double omega, double v_bus, const pt_motor *m,
                      const pt_chopper *c, double gain, double brush_ref, double brush, double *coefficient,
                      double *offset)
{
    const double emf = m->kt_Nm_per_A * w_m;
    const double v_cmd = m->Ra_ohm * i_ref + brush_ref + emf + gain * (i_ref - i);   /* FF + P */
    double lo, hi;
    pt_voltage_window(braking, omega, v_bus, c, &lo, &hi);
    *coefficient = 0.0;
    *offset = 0.0;
    if (lo <= v_cmd && v_cmd <= hi) {
        *offset = v_cmd;
        return;
    }
    if ((v_cmd > hi && emf > hi) || (v_cmd < lo && emf < lo)) {                                    /* bridge off */
        const double v_off = m->Ra_ohm * i + brush + emf - gain * i;
        if (v_off > v_bus)
            *coefficient = 1.0;
        else if (v_off < -v_bus)
            *coefficient = -1.0;
        else
            *offset = v_off;
        return;
    }
    *coefficient = (v_cmd > hi ? hi : lo) / v_bus;                                                  /* duty limit */
}

/* The smooth-sign terms that the plan and the wheel speeds fix. The Python evaluates brush_drop(i_ref) and
   motor_friction(w_m) where each is used (three times per motor and point); here once per step, the same
   values: tanh is most of a point's cost. */
void pt_drive_hold(const pt_drive *d, const double omega[2], const pt_plan *plan, pt_held *held)
{
    int s;
    for (s = 0; s < 2; s++) {
        held->brush_ref[s] = pt_brush_drop(plan->i_ref[s], &d->pt.motor);
        held->friction[s] = pt_motor_friction(d->pt.gearbox.ratio * omega[s], &d->pt.motor);
    }
}

/* PhysicalDrive.point: the bus voltage sets the duty limit and the load sets the bus voltage (two passes) */
static void physical_point(const pt_drive *d, const double *x, const double omega[2], const pt_plan *plan,
                           const pt_held *held, pt_point *p)
{
    const pt_powertrain *pt = &d->pt;
    const pt_pack *pack = &d->pack;
    const pt_motor *m = &pt->motor;
    const pt_gearbox *g = &pt->gearbox;
    const pt_chopper *c = &pt->chopper;
    const double soc = x[4], v1 = x[2], v2 = x[3];
    const double ocv = pt_pack_ocv(pack, soc), emf = ocv - v1 - v2, gain = m->La_H / c->tau_current_s;
    double v_bus = emf, current = 0.0, forms[2][2], chem;
    const double brush[2] = {pt_brush_drop(x[0], m), pt_brush_drop(x[1], m)};     /* each used three times */
    int pass, s, feasible = 1;
    for (pass = 0; pass < 2; pass++) {
        double p0 = pt->P_aux_W + 2.0 * c->P_quiescent_W, k = 0.0;
        for (s = 0; s < 2; s++) {
            const double i = x[s];
            pt_motor_voltage(i, g->ratio * omega[s], plan->i_ref[s], plan->braking[s], omega[s], v_bus, m, c, gain,
                             held->brush_ref[s], brush[s], &forms[s][0], &forms[s][1]);
            p0 += forms[s][1] * i + c->R_on_ohm * i * i;
            k += forms[s][0] * i + fabs(i) * c->t_sw_s * c->f_sw_Hz;
        }
        feasible = pt_pack_terminal(pack, emf, p0, k, &v_bus, &current);
    }
    p->P_wheel = 0.0;
    p->P_loss_motor = 0.0;
    p->P_loss_chopper = 2.0 * c->P_quiescent_W;
    p->P_loss_gear = 0.0;
    for (s = 0; s < 2; s++) {
        const double i = x[s], w_m = g->ratio * omega[s], volts = forms[s][0] * v_bus + forms[s][1];
        const double tau_m = pt_motor_torque_of(i, held->friction[s], m);
        double conduction, switching;
        p->i[s] = i;
        p->di[s] = (volts - m->Ra_ohm * i - brush[s] - m->kt_Nm_per_A * w_m) / m->La_H;
        p->tau_wheel[s] = pt_wheel_torque(tau_m, w_m, g);
        p->P_wheel += p->tau_wheel[s] * omega[s];
        p->P_loss_motor += pt_motor_loss_of(i, w_m, brush[s], held->friction[s], m);
        p->P_loss_gear += tau_m * w_m - p->tau_wheel[s] * omega[s];
        pt_chopper_losses(i, v_bus, c, &conduction, &switching);
        p->P_loss_chopper += 0.0 + conduction + switching;          /* sum() of the pair, from 0 */
    }
    chem = pt_pack_chemical_current(pack, current);
    p->V_batt = v_bus;
    p->I_batt = current;
    p->P_batt = v_bus * current;
    p->P_loss_batt = pt_pack_loss(pack, current, v1, v2, ocv);
    p->P_chem = ocv * chem;
    p->ocv = ocv;
    p->feasible = feasible;
    pt_pack_rc_rates(pack, current, v1, v2, &p->rates[0], &p->rates[1]);
    p->rates[2] = -chem / pack->capacity_C;
}

/* ------------------------------------------------------------------ quasi-static modes */

/* QuasiStaticDrive.point */
static void quasistatic_point(const pt_drive *d, const double *x, const double omega[2], const pt_plan *plan,
                              pt_point *p)
{
    const pt_quasistatic *q = &d->qs;
    const pt_pack *pack = &d->pack;
    const double soc = x[4], v1 = x[2], v2 = x[3];
    double lumped_batt = 0.0, load, v, i, ocv, chem;
    int s, feasible;
    memset(p, 0, sizeof *p);
    for (s = 0; s < 2; s++) {
        const pt_qs_draw draw = pt_qs_drive(q, plan->tau_wheel[s], omega[s]);
        p->tau_wheel[s] = plan->tau_wheel[s];
        p->P_wheel += plan->tau_wheel[s] * omega[s];
        p->P_loss_motor += draw.loss;
        p->P_loss_gear += draw.gear;
        lumped_batt += draw.batt;
    }
    load = pt_qs_load(q, plan->tau_wheel, omega);
    feasible = pt_qs_battery(q, load, soc, v1, v2, &v, &i);
    ocv = pt_pack_ocv(pack, soc);
    if (d->pt.mode == PT_LUMPED) {     /* an ideal source at OCV behind eta_battery: V = OCV, I = P_terminal / OCV */
        double drawn, aux_loss;
        pt_qs_aux(q, &drawn, &aux_loss);
        chem = load;
        p->P_loss_batt = lumped_batt + aux_loss;
        p->rates[0] = p->rates[1] = 0.0;
        p->rates[2] = -(chem / ocv) / pack->capacity_C;
        p->P_batt = chem - p->P_loss_batt;
        i = p->P_batt / ocv;
    } else {
        const double ichem = pt_pack_chemical_current(pack, i);
        chem = ocv * ichem;
        p->P_loss_batt = pt_pack_loss(pack, i, v1, v2, ocv);
        pt_pack_rc_rates(pack, i, v1, v2, &p->rates[0], &p->rates[1]);
        p->rates[2] = -ichem / pack->capacity_C;
        p->P_batt = v * i;
    }
    p->V_batt = v;
    p->I_batt = i;
    p->P_chem = chem;
    p->ocv = ocv;
    p->feasible = feasible;
}

/* ------------------------------------------------------------------ the drive by its mode */

void pt_drive_point_held(const pt_drive *d, const double *x, const double omega[2], const pt_plan *plan,
                         const pt_held *held, pt_point *p)
{
    if (d->pt.mode == PT_PHYSICAL)
        physical_point(d, x, omega, plan, held, p);
    else
        quasistatic_point(d, x, omega, plan, p);
}

void pt_drive_point(const pt_drive *d, const double *x, const double omega[2], const pt_plan *plan, pt_point *p)
{
    pt_held held;
    pt_drive_hold(d, omega, plan, &held);
    pt_drive_point_held(d, x, omega, plan, &held, p);
}

void pt_drive_plan(const pt_drive *d, const double omega[2], const double tau_cmd[2], double soc, double v1,
                   double v2, pt_plan *plan)
{
    if (d->pt.mode == PT_PHYSICAL)
        pt_make_plan(&d->pt, &d->pack, omega, tau_cmd, soc, v1, v2, plan);
    else
        pt_qs_plan(&d->qs, omega, tau_cmd, soc, v1, v2, plan);
}

void pt_drive_rhs(const pt_drive *d, const double *x, const double omega[2], const pt_plan *plan, double *dx)
{
    pt_held held;
    pt_drive_hold(d, omega, plan, &held);
    pt_drive_rhs_held(d, x, omega, plan, &held, dx);
}

void pt_drive_rhs_held(const pt_drive *d, const double *x, const double omega[2], const pt_plan *plan,
                       const pt_held *held, double *dx)
{
    pt_point p;
    pt_drive_point_held(d, x, omega, plan, held, &p);
    dx[0] = p.di[0];
    dx[1] = p.di[1];
    dx[2] = p.rates[0];
    dx[3] = p.rates[1];
    dx[4] = p.rates[2];
    dx[5] = p.P_chem;
    dx[6] = py_max(-p.P_chem, 0.0);
    dx[7] = p.P_wheel;
    dx[8] = p.P_loss_motor;
    dx[9] = p.P_loss_chopper;
    dx[10] = p.P_loss_gear;
    dx[11] = p.P_loss_batt;
    dx[12] = d->pt.P_aux_W;
}

double pt_drive_stored_energy(const pt_drive *d, const double *x)
{
    if (d->pt.mode == PT_PHYSICAL)
        return 0.5 * d->pt.motor.La_H * (x[0] * x[0] + x[1] * x[1]) + pt_pack_stored_rc_energy(&d->pack, x[2], x[3]);
    return d->pt.mode == PT_MAP ? pt_pack_stored_rc_energy(&d->pack, x[2], x[3]) : 0.0;
}

void pt_initial_state(const pt_drive *d, double *x)
{
    memset(x, 0, PT_NX * sizeof(double));
    x[4] = d->pt.battery.soc_initial;
}

void pt_outputs(const pt_drive *d, const double *x, const double omega[2], const pt_plan *plan,
                const double e_lost[PT_N_REGEN], double stored0, double *out)
{
    pt_point p;
    int k;
    pt_drive_point(d, x, omega, plan, &p);
    out[0] = p.tau_wheel[0];
    out[1] = p.tau_wheel[1];
    out[2] = plan->tau_brake[0];
    out[3] = plan->tau_brake[1];
    out[4] = p.V_batt;
    out[5] = p.I_batt;
    out[6] = x[4];
    out[7] = p.P_batt;
    out[8] = p.P_loss_motor;
    out[9] = p.P_loss_chopper;
    out[10] = p.P_loss_gear;
    out[11] = p.P_loss_batt;
    out[12] = d->pt.P_aux_W;
    out[13] = p.P_wheel;
    out[14] = p.i[0];
    out[15] = p.i[1];
    out[16] = p.ocv;
    for (k = 0; k < PT_NX - PT_N_STATE; k++)           /* ENERGY_NAMES */
        out[17 + k] = x[PT_N_STATE + k];
    out[25] = pt_drive_stored_energy(d, x) - stored0;
    for (k = 0; k < PT_N_REGEN; k++)
        out[26 + k] = e_lost[k];
    out[31] = pt_plan_regen_limited(plan);
    out[32] = pt_plan_torque_limited(plan);
    out[33] = plan->cause[0];
    out[34] = plan->cause[1];
}
