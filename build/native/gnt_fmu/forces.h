/* Applied forces on the GNT as local generalized forces of one segment: C mirror of gnt_fmu/forces.py.
 *
 * A force on segment i is reported as (Q_w [N m], Q_v [N]), conjugate to the twist u_i = (w_i, v_i), so
 * its power is Q_w w_i + Q_v v_i. A horizontal force F at P_i + s t_i + d n_i gives
 * (F . (s n_i - d t_i), F . t_i). dynamics.c projects these with K_i^T (eq. 4.76 in O(N) form).
 * Every loss power returned here is the power dissipated (>= 0) [W]. */
#ifndef GNT_FORCES_H
#define GNT_FORCES_H

/* Static vertical load on each axle on flat ground [N] (static_axle_loads), statically determinate from
 * the last trailer forward: F_i = (m_i g a_i - F_{i+1} Lh_{i+1}) / L_i, R_i = (m_i + 2 m_w,i) g + F_{i+1} - F_i;
 * the tractor's axle carries its weight and the first hitch load. Arrays of length n; loads out. */
void gnt_static_axle_loads(int n, const double *m, const double *m_w, const double *a, const double *L,
                           const double *Lh, double g, double *loads);

/* Gravity on the body CoM and both wheel centres (eq. 4.44, notes point 5): the force on mass m is
 * -m g grad h; grad_* = (dh/dx, dh/dy) [1]. Returns (Q_w, Q_v) in *qw, *qv. */
void gnt_gravity(double m, double m_w, double a, double b, double g, double cos_psi, double sin_psi,
                 const double grad_com[2], const double grad_right[2], const double grad_left[2],
                 double *qw, double *qv);

/* Rolling resistance F = -mu_rr N tanh(v_wheel / v_eps) at both wheels (smooth sign, model.v_eps_roll);
 * normal_* [N]. Returns Q_w, Q_v and the dissipated power P_roll >= 0 [W]. */
void gnt_rolling_resistance(double mu_right, double mu_left, double normal_right, double normal_left,
                            double b, double w, double v, double v_eps, double *qw, double *qv, double *p_roll);

/* Drag on the body CoM, eq. 4.59-4.62: F = -1/2 rho Cd A |V| V, |V| = sqrt(V.V + eps^2) (eq. 4.62);
 * drag_coef = 1/2 rho Cd A [kg/m]. Returns Q_w, Q_v, P_drag [W] and |F| [N] (force may be NULL). */
void gnt_aerodynamic_drag(double drag_coef, double a, double w, double v, double v_eps, double *qw,
                          double *qv, double *p_drag, double *force);

/* Friction-brake torque on one tractor wheel [N m], -|tau_brake| tanh(omega / omega_eps), and its
 * dissipation [W] in *p_brake. tau_brake [N m] is the magnitude (>= 0). */
double gnt_brake_torque(double tau_brake, double omega, double omega_eps, double *p_brake);

#endif
