/* Quasi-static drive modes: C mirror of powertrain/quasistatic.py (QuasiStaticDrive).
 *
 *  - map: motor-plus-chopper efficiency eta(torque, speed) at the motor shaft over all four quadrants (as
 *    published, or normalized by base torque and speed, section 2.3.4), with the torque envelope of the same
 *    data; bus power P_m / eta motoring, P_m eta generating; a generating efficiency of 0 is the map's speed
 *    floor. eta is scipy's RegularGridInterpolator (linear) at the point clamped to the grid, bit for bit.
 *  - lumped: eq. 2.8 and 3.1, P_batt = P_wheel / (eta_bat eta_inv eta_mot eta_tr) when driving and
 *    eta_regen P_wheel when braking (section 6.3.2); the pack is an ideal source at OCV(SOC).
 * Both share the gearbox (map mode), the battery limits and the friction-brake split; no electrical state. */
#ifndef PT_QUASISTATIC_H
#define PT_QUASISTATIC_H

#include "control.h"

typedef struct {                 /* QuasiStaticDrive's derived grids (map mode) */
    const pt_powertrain *pt;
    const pt_pack *pack;
    double speed[PT_MAP_MAX], torque[PT_MAP_MAX];         /* grids times the base speed and torque */
    double env_speed[PT_MAP_MAX], env_torque[PT_MAP_MAX]; /* the envelope at the speeds >= 0 */
    int n_env;
} pt_quasistatic;

/* what one wheel draws at wheel torque tau_w: QuasiStaticDrive._drive */
typedef struct { double drawn, loss, gear, batt; } pt_qs_draw;

void pt_qs_init(pt_quasistatic *q, const pt_powertrain *pt, const pt_pack *pack);
/* scipy.interpolate.RegularGridInterpolator((x, y), values, method="linear") at one point (x0, y0) inside */
double pt_rgi_linear_2d(const double *x, int nx, const double *y, int ny, const double *values, double x0, double y0);
double pt_qs_envelope(const pt_quasistatic *q, double w_m);
double pt_qs_efficiency(const pt_quasistatic *q, double tau_m, double w_m);
pt_qs_draw pt_qs_drive(const pt_quasistatic *q, double tau_w, double omega);
double pt_qs_bound(const pt_quasistatic *q, double omega);
/* _battery: V, I [V, A] for a total load [W] (lumped: the chemical power); returns feasible */
int pt_qs_battery(const pt_quasistatic *q, double load, double soc, double v1, double v2, double *v, double *i);
void pt_qs_aux(const pt_quasistatic *q, double *drawn, double *loss);
double pt_qs_load(const pt_quasistatic *q, const double torques[2], const double omega[2]);
void pt_qs_plan(const pt_quasistatic *q, const double omega[2], const double tau_cmd[2], double soc, double v1,
                double v2, pt_plan *plan);

#endif
