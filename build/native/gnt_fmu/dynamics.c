/* Reduced nonholonomic dynamics of the GNT (eq. 4.78) in O(N): C mirror of gnt_fmu/dynamics.py. */
#include "dynamics.h"
#include "forces.h"
#include "model.h"

void gnt_segment_inertias(int n, const double *a, const double *b, const double *m, const double *inertia,
                          const double *r, const double *m_w, const double *i_w, double *Mw, double *Mv)
{
    int i;
    for (i = 0; i < n; i++) {
        const double wheel = m_w[i] + i_w[i] / (r[i] * r[i]);            /* kg */
        Mw[i] = inertia[i] + m[i] * (a[i] * a[i]) + 2.0 * (b[i] * b[i]) * wheel;
        Mv[i] = m[i] + 2.0 * wheel;
    }
}

void gnt_reduced_equations_eval(const struct gnt_model_parameters *params, const gnt_chain_twists *tw, int n,
                                const gnt_segment_gradient *grads, const double *mus, const double *applied_w,
                                const double *applied_v, gnt_reduced_equations *out)
{
    double m11 = 0.0, m12 = 0.0, m22 = 0.0;
    double c1 = 0.0, c2 = 0.0, g1 = 0.0, g2 = 0.0, q1 = 0.0, q2 = 0.0;
    double p_grav = 0.0, p_roll = 0.0, p_drag = 0.0;
    const double g = params->g, v_eps_roll = params->v_eps_roll, v_eps_drag = params->v_eps_drag;
    int i;
    for (i = 0; i < n; i++) {
        const double w = tw->w[i], v = tw->v[i];
        const double k11 = tw->k11[i], k12 = tw->k12[i], k21 = tw->k21[i], k22 = tw->k22[i];
        const double mw = params->Mw[i], mv = params->Mv[i], m_a = params->m_a[i];
        const double a = params->a[i], b = params->b[i];
        /* inertia: diag(Mw, Mv) c_i + h_i, h_i = (m a w v, -m a w^2) */
        const double iw = mw * tw->cw[i] + m_a * w * v;
        const double iv = mv * tw->cv[i] - m_a * w * w;
        const double half_load = params->half_axle_loads[i];
        double gw, gv, rw, rv, pr, dw, dv, pd, fw, fv;
        gnt_gravity(params->m[i], params->m_w[i], a, b, g, tw->cos[i], tw->sin[i], grads[i].com, grads[i].right,
                    grads[i].left, &gw, &gv);                                         /* eq. 4.44 */
        gnt_rolling_resistance(mus[2 * i], mus[2 * i + 1], half_load * grads[i].cos_right,
                               half_load * grads[i].cos_left, b, w, v, v_eps_roll, &rw, &rv, &pr);
        gnt_aerodynamic_drag(params->drag_coef[i], a, w, v, v_eps_drag, &dw, &dv, &pd, 0);   /* eq. 4.59-4.62 */
        /* projection with K_i^T (eq. 4.74-4.77 in O(N) form) */
        m11 += k11 * mw * k11 + k21 * mv * k21;
        m12 += k11 * mw * k12 + k21 * mv * k22;
        m22 += k12 * mw * k12 + k22 * mv * k22;
        c1 += k11 * iw + k21 * iv;
        c2 += k12 * iw + k22 * iv;
        g1 -= k11 * gw + k21 * gv;
        g2 -= k12 * gw + k22 * gv;
        fw = rw + dw;
        fv = rv + dv;
        if (applied_w) {
            fw = fw + applied_w[i];
            fv = fv + applied_v[i];
        }
        q1 -= k11 * fw + k21 * fv;
        q2 -= k12 * fw + k22 * fv;
        p_grav -= gw * w + gv * v;
        p_roll += pr;
        p_drag += pd;
    }
    out->m11 = m11;
    out->m12 = m12;
    out->m22 = m22;
    out->Cbar[0] = c1;
    out->Cbar[1] = c2;
    out->Gbar[0] = g1;
    out->Gbar[1] = g2;
    out->Qbar[0] = q1;
    out->Qbar[1] = q2;
    out->p_grav = p_grav;
    out->p_roll = p_roll;
    out->p_drag = p_drag;
}

double gnt_kinetic_energy_twists(const gnt_chain_twists *tw, int n, const double *Mw, const double *Mv)
{
    double sum = 0.0;
    int i;
    for (i = 0; i < n; i++)
        sum += Mw[i] * tw->w[i] * tw->w[i] + Mv[i] * tw->v[i] * tw->v[i];
    return 0.5 * sum;
}
