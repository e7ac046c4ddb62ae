/* Kinematics of the generalized N-trailer (GNT) under pure rolling.
 * C mirror of gnt_fmu/kinematics.py (the executable specification); same conventions:
 *
 *  - segment 0 is the tractor, 1..N the trailers; P_i axle midpoint, t_i = (cos psi_i, sin psi_i),
 *    n_i = (-sin psi_i, cos psi_i); angles counter-clockwise [rad];
 *  - hitching P_i = P_{i-1} - Lh_i t_{i-1} - L_i t_i (eq. 2.25, 2.74);
 *  - right wheel at P_i - b_i n_i, left wheel at P_i + b_i n_i (eq. 4.1-4.2), CoM at P_i + a_i t_i;
 *  - joint angle beta_i = psi_{i-1} - psi_i;
 *  - twist u_i = (w_i [rad/s], v_i [m/s]) = J_i(beta_i) u_{i-1},
 *    J_i = [[-(Lh_i/L_i) cos beta_i, sin(beta_i)/L_i], [Lh_i sin beta_i, cos beta_i]];
 *  - u_i = K_i nu, du_i/dt = K_i dnu/dt + c_i (eq. 4.69-4.74 in O(N) form), nu = (omega_r0, omega_l0).
 *
 * No allocation here: the caller owns every array (length n = N + 1). */
#ifndef GNT_KINEMATICS_H
#define GNT_KINEMATICS_H

/* Per-segment geometry [m] (ChainGeometry); arrays of length n. L[0], Lh[0] are not read. */
typedef struct {
    int n;                 /* number of segments N + 1 */
    const double *a;       /* CoM ahead of the axle midpoint [m] */
    const double *b;       /* half track [m] */
    const double *L;       /* hitch to axle [m] */
    const double *Lh;      /* hitch behind the previous segment's axle [m] */
    const double *r;       /* wheel radius [m] */
} gnt_chain_geometry;

/* Result of the velocity recursion (ChainTwists), one entry per segment. */
typedef struct {
    double *w, *v;                  /* yaw rate [rad/s], forward speed [m/s] */
    double *k11, *k12, *k21, *k22;  /* K_i, rows (w, v) [rad/s per rad/s = 1; m] */
    double *cw, *cv;                /* c_i = Kdot_i nu [rad/s2, m/s2] */
    double *cos, *sin;              /* of the headings [1] */
} gnt_chain_twists;

/* Axle midpoints, centres of mass and wheel centres [m] (ChainPoints). */
typedef struct {
    double *axle_x, *axle_y, *com_x, *com_y, *right_x, *right_y, *left_x, *left_y;
} gnt_chain_points;

/* beta_i = psi_{i-1} - psi_i for i = 1..N [rad]; beta has n - 1 entries. */
void gnt_joint_angles(int n, const double *psi, double *beta);

/* Velocity recursion along the chain (chain_twists): u_i, K_i, c_i; O(N). psi: n headings [rad]. */
void gnt_chain_twists_eval(const gnt_chain_geometry *geo, const double *psi, double nu_r, double nu_l,
                           gnt_chain_twists *out);

/* Points of every segment from the tractor axle (x, y) [m] and the headings' cos/sin (eq. 2.25). */
void gnt_chain_points_eval(const gnt_chain_geometry *geo, double x, double y, const double *cos_psi,
                           const double *sin_psi, gnt_chain_points *out);

#endif
