/* The GNT with longitudinal wheel slip (friction_model "lugre"): C mirror of gnt_fmu/slip.py.
 *
 * The lateral no-slip constraints stay (two body degrees of freedom, the tractor twist, carried as the
 * equivalent rolling speeds nu = ((v0 + b0 w0)/r0, (v0 - b0 w0)/r0)); every wheel spin is a degree of
 * freedom (2N + 4 in all) with one bristle state per wheel. Body inertias without the wheel spin
 * (Mw = I + m a^2 + 2 b^2 m_w, Mv = m + 2 m_w); the tyre forces are applied forces of the body:
 *   body:  Mbar nu_dot + Cbar + Gbar + Qbar = sum_i K_i^T (b_i (F_r - F_l), F_r + F_l)
 *   wheel: I_w phi_ddot = tau - r F + tau_brake (drive and brake torques on the tractor wheels only)
 *   LuGre, load-normalized (notes point 6), v_r = r phi_dot - v_wheel, F_n the normal load [N]:
 *     dz/dt = v_r - sigma0 |v_r| z / g(v_r),  g(v) = mu_c + (mu_s - mu_c) exp(-(v / v_s)^2),
 *     F = F_n (sigma0 z + sigma1 dz/dt + sigma2 v_r).
 * The contact takes F v_r out of the system; F_n sigma0 z dz/dt goes into the bristles (P_bristle), the
 * rest is P_slip. */
#ifndef GNT_SLIP_H
#define GNT_SLIP_H

#include "model.h"

#define GNT_SLIP_RATIO_MIN_SPEED 0.01   /* m/s: slip ratio denominator floor (standstill) */
#define GNT_SLIP_N_ENERGIES 8

/* (F [N], dz/dt [m/s], bristle power [W]) of one wheel; lugre = (mu_s, mu_c, v_s, sigma0, sigma1, sigma2). */
double gnt_lugre_force(double v_r, double z, double normal, const double *lugre, double *z_dot, double *p_bristle);

/* (dF/dv_r [N s/m], dF/dz [N/m], dzdot/dv_r [1], dzdot/dz [1/s]) of gnt_lugre_force, into d[4]. */
void gnt_lugre_partials(double v_r, double z, double normal, const double *lugre, double d[4]);

/* Slip ratio [1]: v_r / max(|r omega|, |v_wheel|, GNT_SLIP_RATIO_MIN_SPEED). */
double gnt_slip_ratio(double v_r, double r_omega, double v_wheel);

/* SlipGNTModel.evaluate; details nonzero also fills model->wheels (v_r, slip ratio, F per wheel). */
void gnt_evaluate_slip(gnt_model *model, const double *x, const double *u, int details, gnt_evaluation *ev);

/* SlipGNTModel.rhs */
void gnt_slip_rhs(gnt_model *model, const double *x, const double *u, double *xdot);

/* KE [J]: bodies without wheel spin plus every wheel's spin energy, with model->tw already evaluated at x. */
double gnt_slip_kinetic_energy_twists(const gnt_model *model, const double *x);

/* SlipGNTModel.jacobian: the stiff part of d rhs / d x, dense, row-major n_states x n_states (every entry
 * written; the slow terms are 0 as in the Python). Returns GNT_OK, or GNT_ERR_MODEL for the rolling model. */
int gnt_jacobian(gnt_model *model, double t, const double *x, const double *u, double *jac);

#endif
