/* Terrain: C mirror of gnt_fmu/terrain.py (see terrain.h for the spline and the areas). */
#include <math.h>
#include <stddef.h>

#include "terrain.h"

#define KX 3          /* bicubic (kx = ky = 3) */

/* The k + 1 non-zero B-splines of degree k at t[l-1] <= x < t[l] (1-based l as FITPACK's fpbspl), by the
 * de Boor-Cox recurrence; a zero weight where knots coincide. t is 0-based here. With h2 not NULL, the
 * recurrence's degree-2 stage is kept there (k = 3): these are the values fpbspl gives for degree 2 on the
 * knots t + 1 at l - 1 (the derivative spline's), as that call meets the same knots in the same order. */
static void fpbspl(const double *t, int k, double x, int l, double *h, double *h2)
{
    double hh[KX + 1];
    int i, j;
    h[0] = 1.0;
    for (j = 1; j <= k; j++) {
        for (i = 0; i < j; i++)
            hh[i] = h[i];
        h[0] = 0.0;
        for (i = 1; i <= j; i++) {
            const int li = l + i, lj = li - j;               /* 1-based */
            const double tli = t[li - 1], tlj = t[lj - 1];
            double f;
            if (tli == tlj) {
                h[i] = 0.0;
                continue;
            }
            f = hh[i - 1] / (tli - tlj);
            h[i - 1] = h[i - 1] + f * (tli - x);
            h[i] = f * (x - tlj);
        }
        if (j == 2 && h2)
            for (i = 0; i <= 2; i++)
                h2[i] = h[i];
    }
}

/* Knot interval of arg in t (n knots, degree k), FITPACK fpbisp's search after clamping arg onto
 * [t(k+1), t(n-k)]: returns the 0-based first coefficient index and fills the k + 1 basis values (and with
 * h2, k = 3, the degree-2 ones of the derivative spline, whose clamp range and first index are the same). */
static int knot_span(const double *t, int n, int k, double arg, double *h, double *h2)
{
    const int k1 = k + 1, nk1 = n - k1;
    const double tb = t[k1 - 1], te = t[nk1];
    int l = k1, hi = nk1;                                    /* 1-based */
    if (arg < tb)
        arg = tb;
    if (arg > te)
        arg = te;
    /* fpbisp walks l up from k1 while t(l+1) <= arg and l < nk1; the same l by bisection (t is sorted) */
    while (l < hi) {
        const int mid = (l + hi + 1) / 2;
        if (t[mid - 1] <= arg)
            l = mid;
        else
            hi = mid - 1;
    }
    fpbspl(t, k, arg, l, h, h2);
    return l - k1;
}

/* fpbisp's sum over the (kx + 1) (ky + 1) coefficients from c[lx * row + ly] (row: coefficients per x row) */
static double tensor_sum(const double *c, int row, int lx, int ly, const double *wx, int kx, const double *wy, int ky)
{
    double sp = 0.0;
    int l1 = lx * row + ly, i1, j1;
    for (i1 = 0; i1 <= kx; i1++) {
        int l2 = l1;
        for (j1 = 0; j1 <= ky; j1++) {
            sp = sp + c[l2] * wx[i1] * wy[j1];
            l2++;
        }
        l1 += row;
    }
    return sp;
}

void gnt_height_derivative_coefficients(int ntx, const double *tx, int nty, const double *ty, const double *c,
                                        double *c_dx, double *c_dy)
{
    const int nkx1 = ntx - KX - 1, nky1 = nty - KX - 1;
    const double ak = KX;
    int i, j;
    /* d/dx (parder, nux = 1): differences of consecutive x rows, same row length nky1 */
    for (i = 0; i < nkx1 - 1; i++) {
        const double fac = tx[i + 1 + KX] - tx[i + 1];
        for (j = 0; j < nky1; j++)
            c_dx[i * nky1 + j] = fac > 0.0 ? (c[(i + 1) * nky1 + j] - c[i * nky1 + j]) * ak / fac : c[i * nky1 + j];
    }
    /* d/dy (nuy = 1): differences of consecutive y columns, rows compacted to nky1 - 1 */
    for (i = 0; i < nkx1; i++)
        for (j = 0; j < nky1 - 1; j++) {
            const double fac = ty[j + 1 + KX] - ty[j + 1];
            c_dy[i * (nky1 - 1) + j] = fac > 0.0 ? (c[i * nky1 + j + 1] - c[i * nky1 + j]) * ak / fac
                                                 : c[i * nky1 + j];
        }
}

double gnt_height(const gnt_height_field *hf, double x, double y, double extra_x, double extra_y)
{
    const double sx = hf->slope_x + extra_x, sy = hf->slope_y + extra_y;
    double h = sx * x + sy * y;
    if (hf->has_map) {
        double wx[KX + 1], wy[KX + 1];
        const int lx = knot_span(hf->tx, hf->ntx, KX, x, wx, NULL);
        const int ly = knot_span(hf->ty, hf->nty, KX, y, wy, NULL);
        h = h + tensor_sum(hf->c, hf->nty - KX - 1, lx, ly, wx, KX, wy, KX);                      /* fpbisp */
    }
    return h;
}

void gnt_height_gradient(const gnt_height_field *hf, double x, double y, double extra_x, double extra_y,
                         double *hx, double *hy)
{
    *hx = hf->slope_x + extra_x;
    *hy = hf->slope_y + extra_y;
    if (hf->has_map) {
        /* pardeu: the derivative spline has the inner knots and one degree less in that direction; its fpbisp
           on (tx + 1, degree 2) meets the degree-3 search's span less one, so both bases come from one search */
        double wx[KX + 1], wy[KX + 1], wx2[KX], wy2[KX];
        const int lx = knot_span(hf->tx, hf->ntx, KX, x, wx, wx2), ly = knot_span(hf->ty, hf->nty, KX, y, wy, wy2);
        const int row = hf->nty - KX - 1;
        *hx = *hx + tensor_sum(hf->c_dx, row, lx, ly, wx2, KX - 1, wy, KX);
        *hy = *hy + tensor_sum(hf->c_dy, row - 1, lx, ly, wx, KX, wy2, KX - 1);
    }
}

double gnt_cos_slope(const double grad[2])
{
    return 1.0 / sqrt(1.0 + grad[0] * grad[0] + grad[1] * grad[1]);
}

void gnt_segment_gradients(const gnt_height_field *hf, int n, const gnt_chain_points *pts, double extra_x,
                           double extra_y, gnt_segment_gradient *out)
{
    int i;
    if (!hf->has_map) {
        const double grad[2] = {hf->slope_x + extra_x, hf->slope_y + extra_y};
        const double c = gnt_cos_slope(grad);
        for (i = 0; i < n; i++) {
            out[i].com[0] = out[i].right[0] = out[i].left[0] = grad[0];
            out[i].com[1] = out[i].right[1] = out[i].left[1] = grad[1];
            out[i].cos_right = out[i].cos_left = c;
        }
        return;
    }
    for (i = 0; i < n; i++) {
        gnt_height_gradient(hf, pts->com_x[i], pts->com_y[i], extra_x, extra_y, &out[i].com[0], &out[i].com[1]);
        gnt_height_gradient(hf, pts->right_x[i], pts->right_y[i], extra_x, extra_y, &out[i].right[0],
                            &out[i].right[1]);
        gnt_height_gradient(hf, pts->left_x[i], pts->left_y[i], extra_x, extra_y, &out[i].left[0],
                            &out[i].left[1]);
        out[i].cos_right = gnt_cos_slope(out[i].right);
        out[i].cos_left = gnt_cos_slope(out[i].left);
    }
}

/* Smooth-box weight of one area at (x, y). */
static double area_weight(const double *area, double k, double x, double y)
{
    const double x0 = area[1], x1 = area[2], y0 = area[3], y1 = area[4];
    return 0.25 * (tanh((x - x0) * k) - tanh((x - x1) * k)) * (tanh((y - y0) * k) - tanh((y - y1) * k));
}

double gnt_terrain_coefficient(const gnt_terrain_types *tt, int segment, double x, double y)
{
    double mu = tt->base_mu[segment];
    int j;
    for (j = 0; j < tt->n_areas; j++) {
        const double *area = tt->areas + (long)j * GNT_AREA_N;
        const double w = area_weight(area, tt->inv_l, x, y);
        mu += (area[0] - mu) * w;
    }
    return mu;
}

void gnt_terrain_lugre(const gnt_terrain_types *tt, double x, double y, double *out)
{
    int j, q;
    for (q = 0; q < GNT_LUGRE_N; q++)
        out[q] = tt->base_lugre[q];
    for (j = 0; j < tt->n_areas; j++) {
        const double *area = tt->areas + (long)j * GNT_AREA_N;
        const double w = area_weight(area, tt->inv_l, x, y);
        for (q = 0; q < GNT_LUGRE_N; q++)
            out[q] = out[q] + (area[5 + q] - out[q]) * w;
    }
}

void gnt_wheel_coefficients(const gnt_terrain_types *tt, const gnt_chain_points *pts, double *mu)
{
    int i;
    for (i = 0; i < tt->n; i++) {
        if (!tt->n_areas) {
            mu[2 * i] = mu[2 * i + 1] = tt->base_mu[i];
            continue;
        }
        mu[2 * i] = gnt_terrain_coefficient(tt, i, pts->right_x[i], pts->right_y[i]);
        mu[2 * i + 1] = gnt_terrain_coefficient(tt, i, pts->left_x[i], pts->left_y[i]);
    }
}

void gnt_wheel_lugre(const gnt_terrain_types *tt, const gnt_chain_points *pts, double *out)
{
    int i;
    for (i = 0; i < tt->n; i++) {
        gnt_terrain_lugre(tt, pts->right_x[i], pts->right_y[i], out + (2 * i) * GNT_LUGRE_N);
        gnt_terrain_lugre(tt, pts->left_x[i], pts->left_y[i], out + (2 * i + 1) * GNT_LUGRE_N);
    }
}
