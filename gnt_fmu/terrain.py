"""Terrain: height field h(x, y) [m] and its gradient.

The model is planar: bodies move in the (x, y) plane and gravity enters through
the potential ``V = sum_k m_k g h(p_k)`` (eq. 4.44 with the sign of the notes,
point 5), so the generalized gravity force is ``-sum_k J_k^T m_k g grad h(p_k)``.

A height field is the sum of a constant gradient ``slope = [dh/dx, dh/dy]`` and,
optionally, a gridded height map read from CSV:

.. code-block:: text

    y\\x, 0.0, 1.0, 2.0, 3.0
    0.0,  0.0, 0.1, 0.2, 0.3
    1.0,  0.0, 0.1, 0.2, 0.3
    ...

The first row holds the x grid [m] (after one label cell), the first column the
y grid [m], the rest the heights [m]. Both grids must be strictly increasing with
at least 4 points, so a bicubic spline gives a height with a continuous
gradient (what an error-controlled integrator needs). Outside the grid the
spline's edge polynomials extrapolate; keep routes inside it.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np


class HeightMapError(ValueError):
    pass


def read_heightmap(path: Path, name: str | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid ``x`` (nx,), ``y`` (ny,) and heights ``H`` (ny, nx) [m] from a CSV file.

    ``name`` is the file name as written in the vehicle file (for messages)."""
    label = repr(str(name if name is not None else path))
    try:
        rows = [line.split(",") for line in Path(path).read_text().splitlines() if line.strip()]
        x = np.array([float(v) for v in rows[0][1:]])
        y = np.array([float(r[0]) for r in rows[1:]])
        H = np.array([[float(v) for v in r[1:]] for r in rows[1:]])
    except (OSError, ValueError, IndexError) as exc:
        raise HeightMapError(f"terrain.heightmap = {label}: cannot read a numeric grid ({exc})") from None
    problems = []
    for name, grid in (("x", x), ("y", y)):
        if grid.size < 4 or np.any(np.diff(grid) <= 0):
            problems.append(f"{name} grid must be strictly increasing with >= 4 points (has {grid.size})")
    if H.shape != (y.size, x.size):
        problems.append(f"heights must form a {y.size} x {x.size} table, got rows of unequal length")
    elif not np.all(np.isfinite(H)):
        problems.append("heights must be finite")
    if problems:
        raise HeightMapError(f"terrain.heightmap = {label}: " + "; ".join(problems))
    return x, y, H


class HeightField:
    """h(x, y) = slope . (x, y) + spline(x, y); vectorised over points.

    Parameters
    ----------
    slope : (2,) float
        Constant gradient [1] (dh/dx, dh/dy).
    heightmap : path or None
        CSV grid (see module docstring).
    """

    def __init__(self, slope=(0.0, 0.0), heightmap: Path | None = None):
        self.slope = np.asarray(slope, dtype=float)
        self._spline = None
        if heightmap is not None:
            from scipy.interpolate import RectBivariateSpline

            x, y, H = read_heightmap(heightmap)
            self._spline = RectBivariateSpline(x, y, H.T, kx=3, ky=3)

    @classmethod
    def from_spec(cls, spec) -> "HeightField":
        return cls(spec.slope, spec.heightmap)

    @property
    def is_plane(self) -> bool:
        return self._spline is None

    def height(self, xs, ys, extra_slope=(0.0, 0.0)) -> np.ndarray:
        """h [m] at the points; ``extra_slope`` is a gradient added on top (FMU input)."""
        xs, ys = np.asarray(xs, float), np.asarray(ys, float)
        sx = self.slope[0] + extra_slope[0]
        sy = self.slope[1] + extra_slope[1]
        h = sx * xs + sy * ys
        if self._spline is not None:
            h = h + self._spline.ev(xs, ys)
        return h

    def gradient(self, xs, ys, extra_slope=(0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """(dh/dx, dh/dy) [1] at the points."""
        xs, ys = np.asarray(xs, float), np.asarray(ys, float)
        hx = np.full(xs.shape, self.slope[0] + extra_slope[0])
        hy = np.full(xs.shape, self.slope[1] + extra_slope[1])
        if self._spline is not None:
            hx = hx + self._spline.ev(xs, ys, dx=1)
            hy = hy + self._spline.ev(xs, ys, dy=1)
        return hx, hy

    def segment_gradients(self, points, extra_slope=(0.0, 0.0)) -> list:
        """Per segment ``(grad_com, grad_right, grad_left, cos_right, cos_left)`` for
        :class:`gnt_fmu.kinematics.ChainPoints`: height gradients [1] at the CoM and
        the wheel centres, and cos of the inclination at each wheel (for normal
        loads). One vectorised spline call for all points."""
        n = len(points.com_x)
        if self._spline is None:
            grad = (float(self.slope[0] + extra_slope[0]), float(self.slope[1] + extra_slope[1]))
            cos = cos_slope(grad)
            return [(grad, grad, grad, cos, cos)] * n
        hx, hy = self.gradient(points.com_x + points.right_x + points.left_x,
                               points.com_y + points.right_y + points.left_y, extra_slope)
        grads = list(zip(hx.tolist(), hy.tolist()))
        return [(grads[i], grads[n + i], grads[2 * n + i], cos_slope(grads[n + i]), cos_slope(grads[2 * n + i]))
                for i in range(n)]


def cos_slope(grad) -> float:
    """cos of the terrain inclination, 1/sqrt(1 + |grad h|^2)."""
    return 1.0 / math.sqrt(1.0 + grad[0] * grad[0] + grad[1] * grad[1])


def slope_angle_gradient(angle_deg: float) -> float:
    """tan(angle) [1]: the gradient of a slope given in degrees (e.g. tan(1 deg))."""
    return math.tan(math.radians(angle_deg))


class TerrainTypes:
    """Rolling resistance and LuGre friction over the plane: per-segment base values and typed areas.

    Each area blends in with a smooth box ``w = s(x) s(y)``,
    ``s(x) = (tanh((x - x_min)/l) - tanh((x - x_max)/l)) / 2`` (``l`` the
    smoothing length), later areas over earlier ones.
    """

    def __init__(self, spec):
        self.base = [float(v) for v in spec.mu_rr]
        self.areas = [(a.mu_rr, a.x[0], a.x[1], a.y[0], a.y[1]) for a in spec.areas]
        self.inv_l = 1.0 / spec.smoothing
        self.base_lugre = spec.lugre.as_tuple()
        self.area_lugre = [a.lugre.as_tuple() for a in spec.areas]

    def _weights(self, x: float, y: float) -> list:
        k = self.inv_l
        return [0.25 * (math.tanh((x - x0) * k) - math.tanh((x - x1) * k)) * (math.tanh((y - y0) * k) -
                                                                              math.tanh((y - y1) * k))
                for _, x0, x1, y0, y1 in self.areas]

    def lugre(self, x: float, y: float) -> tuple:
        """LuGre parameters (mu_s, mu_c, v_s, sigma0, sigma1, sigma2) at (x, y), blended like mu_rr."""
        params = list(self.base_lugre)
        for w, area in zip(self._weights(x, y), self.area_lugre):
            params = [p + (q - p) * w for p, q in zip(params, area)]
        return tuple(params)

    def wheel_lugre(self, points) -> list:
        """Per segment (LuGre at the right wheel, LuGre at the left wheel) for ChainPoints."""
        if not self.areas:
            return [(self.base_lugre, self.base_lugre)] * len(self.base)
        return [(self.lugre(points.right_x[i], points.right_y[i]), self.lugre(points.left_x[i], points.left_y[i]))
                for i in range(len(self.base))]

    def coefficient(self, segment: int, x: float, y: float) -> float:
        mu = self.base[segment]
        k = self.inv_l
        for mu_area, x0, x1, y0, y1 in self.areas:
            w = 0.25 * (math.tanh((x - x0) * k) - math.tanh((x - x1) * k)) * \
                (math.tanh((y - y0) * k) - math.tanh((y - y1) * k))
            mu += (mu_area - mu) * w
        return mu

    def wheel_coefficients(self, points) -> list:
        """Per segment (mu at the right wheel, mu at the left wheel) for ChainPoints."""
        if not self.areas:
            return [(m, m) for m in self.base]
        return [(self.coefficient(i, points.right_x[i], points.right_y[i]),
                 self.coefficient(i, points.left_x[i], points.left_y[i])) for i in range(len(self.base))]
