/* Quasi-static drive modes: C mirror of powertrain/quasistatic.py (see quasistatic.h). */
#include <math.h>
#include <string.h>

#include "quasistatic.h"

static double py_max(double a, double b) { return b > a ? b : a; }
static double py_min(double a, double b) { return b < a ? b : a; }
static double np_sign(double v) { return v > 0.0 ? 1.0 : v < 0.0 ? -1.0 : v == 0.0 ? 0.0 : v; }

/* QuasiStaticDrive.__init__ (map mode): the grids in SI, the envelope at the speeds >= 0 */
void pt_qs_init(pt_quasistatic *q, const pt_powertrain *pt, const pt_pack *pack)
{
    const pt_map *em = &pt->map;
    int k;
    memset(q, 0, sizeof *q);
    q->pt = pt;
    q->pack = pack;
    if (pt->mode != PT_MAP)
        return;
    for (k = 0; k < em->n_speed; k++)
        q->speed[k] = em->speed_rad_s[k] * em->base_speed_rad_s;
    for (k = 0; k < em->n_torque; k++)
        q->torque[k] = em->torque_Nm[k] * em->base_torque_Nm;
    for (k = 0; k < em->n_speed; k++)
        if (q->speed[k] >= 0) {
            q->env_speed[q->n_env] = q->speed[k];
            q->env_torque[q->n_env++] = em->torque_max_Nm[k] * em->base_torque_Nm;
        }
}

/* scipy's find_interval_ascending with extrapolation: x[j] <= v < x[j+1], the last interval at its end */
static int find_interval(const double *x, int n, double v)
{
    int lo = 0, hi = n - 2;
    if (!(x[0] <= v && v <= x[n - 1]))
        return v < x[0] ? 0 : v > x[n - 1] ? n - 2 : -1;
    if (v == x[n - 1])
        return n - 2;
    while (lo < hi) {
        const int mid = (lo + hi) / 2;
        if (v < x[mid])
            hi = mid;
        else if (v >= x[mid + 1])
            lo = mid + 1;
        else
            return mid;
    }
    return lo;
}

/* scipy.interpolate._rgi_cython: find_indices (norm distance (v - x[j]) / (x[j+1] - x[j])) and
   evaluate_linear_2d's sum of the four corners in its order */
double pt_rgi_linear_2d(const double *x, int nx, const double *y, int ny, const double *values, double x0, double y0)
{
    const int i0 = find_interval(x, nx, x0), i1 = find_interval(y, ny, y0);
    double t0, t1;
    if (i0 < 0 || i1 < 0 || x0 != x0 || y0 != y0)
        return NAN;
    t0 = (x0 - x[i0]) / (x[i0 + 1] - x[i0]);
    t1 = (y0 - y[i1]) / (y[i1 + 1] - y[i1]);
    return values[i0 * ny + i1] * (1 - t0) * (1 - t1) + values[i0 * ny + i1 + 1] * (1 - t0) * t1
           + values[(i0 + 1) * ny + i1] * t0 * (1 - t1) + values[(i0 + 1) * ny + i1 + 1] * t0 * t1;
}

/* _envelope: |torque| [N m] the map allows at motor speed |w_m| */
double pt_qs_envelope(const pt_quasistatic *q, double w_m)
{
    return pt_np_interp(fabs(w_m), q->env_speed, q->env_torque, q->n_env);
}

/* _efficiency: the map at the point clamped to its grid */
double pt_qs_efficiency(const pt_quasistatic *q, double tau_m, double w_m)
{
    const pt_map *em = &q->pt->map;
    const double w = py_min(py_max(w_m, q->speed[0]), q->speed[em->n_speed - 1]);
    const double t = py_min(py_max(tau_m, q->torque[0]), q->torque[em->n_torque - 1]);
    return pt_rgi_linear_2d(q->speed, em->n_speed, q->torque, em->n_torque, em->efficiency, w, t);
}

/* _drive: (power drawn, drive loss, gear loss, battery loss) [W] for one wheel; map mode: the power drawn at
   the bus (the pack adds its own losses); lumped mode: the chemical power */
pt_qs_draw pt_qs_drive(const pt_quasistatic *q, double tau_w, double omega)
{
    const pt_powertrain *pt = q->pt;
    const double p_wheel = tau_w * omega;
    pt_qs_draw d;
    if (pt->mode == PT_LUMPED) {
        const pt_lumped *lp = &pt->lumped;
        if (p_wheel >= 0) {
            const double bus = p_wheel / (lp->eta_inverter * lp->eta_motor * lp->eta_transmission);   /* eq. 2.8 */
            const double chem = bus / lp->eta_battery;
            d.drawn = chem, d.loss = bus - p_wheel, d.gear = 0.0, d.batt = chem - bus;
            return d;
        }
        d.drawn = lp->eta_regen * p_wheel;          /* eta_regen counts from the wheel to the chemistry */
        d.loss = d.drawn - p_wheel, d.gear = 0.0, d.batt = 0.0;
        return d;
    }
    {
        const pt_gearbox *g = &pt->gearbox;
        const double w_m = g->ratio * omega, tau_m = pt_motor_torque_for(tau_w, omega, g), p_m = tau_m * w_m;
        const double eta = pt_qs_efficiency(q, tau_m, w_m);
        const double bus = p_m >= 0 ? p_m / py_max(eta, 1e-6) : p_m * eta;
        d.drawn = bus, d.loss = bus - p_m, d.gear = p_m - p_wheel, d.batt = 0.0;
        return d;
    }
}

/* _bound: the largest |wheel torque| [N m] the drive itself gives at this wheel speed */
double pt_qs_bound(const pt_quasistatic *q, double omega)
{
    const pt_powertrain *pt = q->pt;
    if (pt->mode == PT_LUMPED)
        return py_min(pt->lumped.torque_max_Nm, pt->lumped.power_max_W / py_max(fabs(omega), 1e-9));
    return fabs(pt_wheel_torque(pt_qs_envelope(q, pt->gearbox.ratio * omega), 1.0, &pt->gearbox));
}

int pt_qs_battery(const pt_quasistatic *q, double load, double soc, double v1, double v2, double *v, double *i)
{
    const double ocv = pt_pack_ocv(q->pack, soc);
    if (q->pt->mode == PT_LUMPED) {
        *v = ocv;
        *i = load / ocv;
        return 1;
    }
    return pt_pack_terminal(q->pack, ocv - v1 - v2, load, 0.0, v, i);
}

/* _aux: the power drawn for the accessories and the battery loss on it [W]; lumped: through eta_battery */
void pt_qs_aux(const pt_quasistatic *q, double *drawn, double *loss)
{
    const pt_powertrain *pt = q->pt;
    if (pt->mode == PT_LUMPED) {
        *drawn = pt->P_aux_W / pt->lumped.eta_battery;
        *loss = *drawn - pt->P_aux_W;
        return;
    }
    *drawn = pt->P_aux_W;
    *loss = 0.0;
}

/* _load: both wheels and the accessories [W] (the aux plus the sum of the wheels, as the Python adds) */
double pt_qs_load(const pt_quasistatic *q, const double torques[2], const double omega[2])
{
    double drawn, loss;
    pt_qs_aux(q, &drawn, &loss);
    return drawn + (0.0 + pt_qs_drive(q, torques[0], omega[0]).drawn + pt_qs_drive(q, torques[1], omega[1]).drawn);
}

/* ------------------------------------------------------------------ plan */

typedef struct {                 /* the closures of plan */
    const pt_quasistatic *q;
    const pt_plan *plan;
    const double *omega, *torques;
    double soc, v1, v2, accept;
} Scaling;

/* scaled(which, factor) */
static void scaled(const Scaling *c, int which, double factor, double out[2])
{
    int s;
    for (s = 0; s < 2; s++)
        out[s] = c->plan->braking[s] == which ? c->torques[s] * factor : c->torques[s];
}

static int battery_at(const Scaling *c, int which, double f, double *v, double *i)
{
    double t[2];
    scaled(c, which, f, t);
    return pt_qs_battery(c->q, pt_qs_load(c->q, t, c->omega), c->soc, c->v1, c->v2, v, i);
}

static int charge_ok(void *context, double f)
{
    const Scaling *c = (const Scaling *)context;
    double v, i;
    battery_at(c, 1, f, &v, &i);
    return i >= -c->accept;
}

static int current_ok(void *context, double f)
{
    const Scaling *c = (const Scaling *)context;
    double v, i;
    const int feasible = battery_at(c, 0, f, &v, &i);
    return feasible && i <= c->q->pt->battery.I_discharge_max_A;
}

static int voltage_ok(void *context, double f)
{
    const Scaling *c = (const Scaling *)context;
    double v, i;
    const int feasible = battery_at(c, 0, f, &v, &i);
    return feasible && v >= c->q->pack->V_min;
}

/* one wheel: the drive's own bound, the map's speed floor; the signed torque */
static double wheel_torque_request(const pt_quasistatic *q, pt_plan *plan, int s, double cmd, double w)
{
    const pt_powertrain *pt = q->pt;
    const int holding = fabs(w) <= PT_STANDSTILL_RAD_S && cmd < 0.0;      /* hold on the brakes */
    const int braking = (cmd * w < 0.0 && fabs(w) > PT_STANDSTILL_RAD_S) || holding;
    const double bound = holding ? 0.0 : pt_qs_bound(q, w);
    double magnitude = py_min(fabs(cmd), bound);
    plan->braking[s] = braking;
    if (holding) {
        plan->cause[s] = PT_SPEED_FLOOR;
    } else if (magnitude < fabs(cmd)) {
        plan->cause[s] = braking ? PT_MOTOR_CURRENT : PT_DRIVE_MOTOR_CURRENT;
        if (braking)
            plan->lost_wheel[s][PT_MOTOR_CURRENT - 1] += (fabs(cmd) - magnitude) * fabs(w);
    }
    if (braking && pt->mode == PT_MAP && magnitude > 0) {
        const double w_m = pt->gearbox.ratio * w;
        if (pt_qs_efficiency(q, pt_motor_torque_for(-np_sign(w) * magnitude, w, &pt->gearbox), w_m) <= 0) {
            plan->lost_wheel[s][PT_SPEED_FLOOR - 1] += magnitude * fabs(w);
            plan->cause[s] = PT_SPEED_FLOOR;
            magnitude = 0.0;
        }
    }
    return np_sign(cmd) * magnitude;
}

static void scale_side(Scaling *c, pt_plan *plan, double torques[2], int which, double factor, int cause)
{
    double t[2];
    int s;
    for (s = 0; s < 2; s++)
        if (plan->braking[s] == which && torques[s] != 0.0) {
            if (which)
                plan->lost_wheel[s][cause - 1] += fabs(torques[s]) * (1 - factor) * fabs(c->omega[s]);
            plan->cause[s] = plan->cause[s] == PT_NONE ? cause : plan->cause[s];
        }
    scaled(c, which, factor, t);
    torques[0] = t[0];
    torques[1] = t[1];
}

void pt_qs_plan(const pt_quasistatic *q, const double omega[2], const double tau_cmd[2], double soc, double v1,
                double v2, pt_plan *plan)
{
    const pt_battery *b = &q->pt->battery;
    double torques[2], factor;
    int s, cause;
    Scaling c;
    pt_plan_clear(plan);
    for (s = 0; s < 2; s++)
        torques[s] = wheel_torque_request(q, plan, s, tau_cmd[s], omega[s]);
    c.q = q, c.plan = plan, c.omega = omega, c.torques = torques, c.soc = soc, c.v1 = v1, c.v2 = v2, c.accept = 0.0;
    if ((plan->braking[0] && torques[0] != 0.0) || (plan->braking[1] && torques[1] != 0.0)) {
        if (soc >= b->soc_max) {
            factor = 0.0, cause = PT_SOC_CEILING;
        } else {
            c.accept = pt_pack_charge_limit(q->pack, soc);
            factor = pt_scale(charge_ok, &c, 0.0, 1.0);
            cause = PT_CHARGE_LIMIT;
        }
        if (factor < 1.0)
            scale_side(&c, plan, torques, 1, factor, cause);
    }
    if ((!plan->braking[0] && torques[0] != 0.0) || (!plan->braking[1] && torques[1] != 0.0)) {
        if (soc <= b->soc_min)
            factor = 0.0, cause = PT_SOC_FLOOR;
        else
            factor = pt_tightest_discharge_limit(current_ok, voltage_ok, &c, &cause);
        if (factor < 1.0)
            scale_side(&c, plan, torques, 0, factor, cause);
    }
    plan->tau_wheel[0] = torques[0];
    plan->tau_wheel[1] = torques[1];
    if (soc <= b->soc_min)
        for (s = 0; s < 2; s++)
            if (!plan->braking[s])
                plan->cause[s] = PT_SOC_FLOOR;
    for (s = 0; s < 2; s++)
        if (plan->braking[s]) {
            plan->tau_brake[s] = py_max(fabs(tau_cmd[s]) - fabs(torques[s]), 0.0);
            if (fabs(omega[s]) <= PT_STANDSTILL_RAD_S && tau_cmd[s] < 0.0)    /* held: the speed floor's */
                plan->lost_wheel[s][PT_SPEED_FLOOR - 1] = plan->tau_brake[s] * fabs(omega[s]);
        }
}
