/* Kinematics of the GNT under pure rolling: C mirror of gnt_fmu/kinematics.py (see kinematics.h).
 * The arithmetic follows the Python expression by expression, so that results agree to round-off. */
#include <math.h>

#include "kinematics.h"

void gnt_joint_angles(int n, const double *psi, double *beta)
{
    int i;
    for (i = 1; i < n; i++)
        beta[i - 1] = psi[i - 1] - psi[i];
}

void gnt_chain_twists_eval(const gnt_chain_geometry *geo, const double *psi, double nu_r, double nu_l,
                           gnt_chain_twists *out)
{
    const double r0 = geo->r[0], b0 = geo->b[0];
    const double k = r0 / (2.0 * b0);
    double kw1 = k, kw2 = -k, kv1 = 0.5 * r0, kv2 = 0.5 * r0;     /* K_0 (eq. 4.7-4.8 solved) */
    double w_prev = kw1 * nu_r + kw2 * nu_l;                      /* rad/s */
    double v_prev = kv1 * nu_r + kv2 * nu_l;                      /* m/s */
    double cw_prev = 0.0, cv_prev = 0.0;
    int i;

    out->w[0] = w_prev;
    out->v[0] = v_prev;
    out->k11[0] = kw1;
    out->k12[0] = kw2;
    out->k21[0] = kv1;
    out->k22[0] = kv2;
    out->cw[0] = 0.0;
    out->cv[0] = 0.0;
    out->cos[0] = cos(psi[0]);
    out->sin[0] = sin(psi[0]);
    for (i = 1; i < geo->n; i++) {
        const double L = geo->L[i], Lh = geo->Lh[i];
        const double beta = psi[i - 1] - psi[i];
        const double cb = cos(beta), sb = sin(beta);
        const double j11 = -(Lh / L) * cb, j12 = sb / L, j21 = Lh * sb, j22 = cb;   /* J_i */
        const double wi = j11 * w_prev + j12 * v_prev;
        const double vi = j21 * w_prev + j22 * v_prev;
        const double beta_dot = w_prev - wi;                                        /* rad/s */
        const double d11 = (Lh / L) * sb, d12 = cb / L, d21 = Lh * cb, d22 = -sb;   /* dJ/dbeta */
        const double cw = j11 * cw_prev + j12 * cv_prev + beta_dot * (d11 * w_prev + d12 * v_prev);
        const double cv = j21 * cw_prev + j22 * cv_prev + beta_dot * (d21 * w_prev + d22 * v_prev);
        const double nkw1 = j11 * kw1 + j12 * kv1, nkw2 = j11 * kw2 + j12 * kv2;
        const double nkv1 = j21 * kw1 + j22 * kv1, nkv2 = j21 * kw2 + j22 * kv2;
        kw1 = nkw1;
        kw2 = nkw2;
        kv1 = nkv1;
        kv2 = nkv2;
        out->w[i] = wi;
        out->v[i] = vi;
        out->k11[i] = kw1;
        out->k12[i] = kw2;
        out->k21[i] = kv1;
        out->k22[i] = kv2;
        out->cw[i] = cw;
        out->cv[i] = cv;
        out->cos[i] = cos(psi[i]);
        out->sin[i] = sin(psi[i]);
        w_prev = wi;
        v_prev = vi;
        cw_prev = cw;
        cv_prev = cv;
    }
}

void gnt_chain_points_eval(const gnt_chain_geometry *geo, double x, double y, const double *cos_psi,
                           const double *sin_psi, gnt_chain_points *out)
{
    double px = x, py = y;
    int i;
    for (i = 0; i < geo->n; i++) {
        const double c = cos_psi[i], s = sin_psi[i];
        double a, b;
        if (i) {                                           /* eq. 2.25 */
            const double Lh = geo->Lh[i], L = geo->L[i];
            px += -Lh * cos_psi[i - 1] - L * c;
            py += -Lh * sin_psi[i - 1] - L * s;
        }
        a = geo->a[i];
        b = geo->b[i];
        out->axle_x[i] = px;
        out->axle_y[i] = py;
        out->com_x[i] = px + a * c;
        out->com_y[i] = py + a * s;
        out->right_x[i] = px + b * s;                      /* P - b n, n = (-sin, cos) */
        out->right_y[i] = py - b * c;
        out->left_x[i] = px - b * s;
        out->left_y[i] = py + b * c;
    }
}
