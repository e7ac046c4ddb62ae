/* Applied forces on the GNT: C mirror of gnt_fmu/forces.py (see forces.h). */
#include <math.h>

#include "forces.h"

void gnt_static_axle_loads(int n, const double *m, const double *m_w, const double *a, const double *L,
                           const double *Lh, double g, double *loads)
{
    double hitch_next = 0.0;                               /* F_{i+1} [N] */
    int i;
    for (i = n - 1; i >= 0; i--) {
        const double weight = (m[i] + 2.0 * m_w[i]) * g;   /* N */
        const double lh_next = i + 1 < n ? Lh[i + 1] : 0.0;
        const double hitch = i > 0 ? (m[i] * g * a[i] - hitch_next * lh_next) / L[i] : 0.0;
        loads[i] = weight + hitch_next - hitch;
        hitch_next = hitch;
    }
}

void gnt_gravity(double m, double m_w, double a, double b, double g, double cos_psi, double sin_psi,
                 const double grad_com[2], const double grad_right[2], const double grad_left[2],
                 double *qw, double *qv)
{
    const double fx = -m * g * grad_com[0], fy = -m * g * grad_com[1];            /* N, on the CoM */
    const double f_t = fx * cos_psi + fy * sin_psi, f_n = -fx * sin_psi + fy * cos_psi;
    const double fr_t = -m_w * g * (grad_right[0] * cos_psi + grad_right[1] * sin_psi);
    const double fl_t = -m_w * g * (grad_left[0] * cos_psi + grad_left[1] * sin_psi);
    *qw = a * f_n + b * (fr_t - fl_t);
    *qv = f_t + fr_t + fl_t;
}

void gnt_rolling_resistance(double mu_right, double mu_left, double normal_right, double normal_left,
                            double b, double w, double v, double v_eps, double *qw, double *qv, double *p_roll)
{
    const double v_right = v + b * w, v_left = v - b * w;                          /* m/s */
    const double f_right = -mu_right * normal_right * tanh(v_right / v_eps);       /* N */
    const double f_left = -mu_left * normal_left * tanh(v_left / v_eps);
    *qw = b * (f_right - f_left);
    *qv = f_right + f_left;
    *p_roll = -(f_right * v_right + f_left * v_left);
}

void gnt_aerodynamic_drag(double drag_coef, double a, double w, double v, double v_eps, double *qw,
                          double *qv, double *p_drag, double *force)
{
    const double vn = a * w;                                   /* m/s, CoM speed along n_i */
    const double speed_sq = v * v + vn * vn;                   /* m2/s2 */
    const double coef = drag_coef * sqrt(speed_sq + v_eps * v_eps);   /* eq. 4.62, kg/s */
    *qw = -a * coef * vn;
    *qv = -coef * v;
    *p_drag = coef * speed_sq;
    if (force)
        *force = coef * sqrt(speed_sq);
}

double gnt_brake_torque(double tau_brake, double omega, double omega_eps, double *p_brake)
{
    const double torque = -fabs(tau_brake) * tanh(omega / omega_eps);   /* N m */
    *p_brake = -torque * omega;
    return torque;
}
