/* Reduced nonholonomic dynamics of the GNT (eq. 4.78) in O(N): C mirror of gnt_fmu/dynamics.py.
 *
 *   Mbar(q) nu_dot + Cbar(q, nu) + Gbar(q) + Qbar(q, nu) = Bbar tau,   nu = (omega_r0, omega_l0), Bbar = I.
 *
 * Each segment's inertia is written in its own twist u_i = (w_i, v_i): T_i = 1/2 (Mw_i w_i^2 + Mv_i v_i^2)
 * with Mw_i = I_i + m_i a_i^2 + 2 b_i^2 (m_w,i + I_w,i / r_i^2), Mv_i = m_i + 2 m_w,i + 2 I_w,i / r_i^2, and
 * the gyroscopic term h_i = (m_i a_i w_i v_i, -m_i a_i w_i^2). Kane's method with du_i/dt = K_i dnu/dt + c_i:
 *   Mbar = sum K_i^T diag(Mw_i, Mv_i) K_i                 (= S^T M S, eq. 4.75)
 *   Cbar = sum K_i^T (diag(Mw_i, Mv_i) c_i + h_i)         (= S^T (C + M Sdot nu), eq. 4.74)
 *   applied forces sum K_i^T Q_i                          (= S^T Q, eq. 4.76) */
#ifndef GNT_DYNAMICS_H
#define GNT_DYNAMICS_H

#include "kinematics.h"
#include "terrain.h"

struct gnt_model_parameters;   /* model.h (ModelParameters) */

/* (Mw [kg m2], Mv [kg]) of each segment in its twist (segment_inertias); arrays of length n. */
void gnt_segment_inertias(int n, const double *a, const double *b, const double *m, const double *inertia,
                          const double *r, const double *m_w, const double *i_w, double *Mw, double *Mv);

/* Terms of eq. 4.78 at one state and the powers found on the way (ReducedEquations). */
typedef struct {
    double m11, m12, m22;       /* Mbar [kg m2] */
    double Cbar[2], Gbar[2], Qbar[2];   /* left-hand side [N m] */
    double p_grav, p_roll, p_drag;      /* W */
} gnt_reduced_equations;

/* Assemble eq. 4.78 in one pass over the segments. grads: per segment (segment_gradients); mus: per
 * segment mu_rr at the right and left wheel (2 n); applied_w, applied_v: optional (NULL) per segment
 * further applied forces (Q_w [N m], Q_v [N]) (the slip model's tyre forces), entering Qbar with a minus. */
void gnt_reduced_equations_eval(const struct gnt_model_parameters *params, const gnt_chain_twists *tw, int n,
                                const gnt_segment_gradient *grads, const double *mus, const double *applied_w,
                                const double *applied_v, gnt_reduced_equations *out);

/* T = 1/2 sum (Mw w^2 + Mv v^2) [J] (eq. 4.34 on the constraint manifold). */
double gnt_kinetic_energy_twists(const gnt_chain_twists *tw, int n, const double *Mw, const double *Mv);

#endif
