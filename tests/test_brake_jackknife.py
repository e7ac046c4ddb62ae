"""Friction brake only dissipates; jackknife stops the run with a clear message."""
from __future__ import annotations

import math

import numpy as np
import pytest

from gnt_fmu.integration import Tolerances
from gnt_fmu.simulation import simulate

from conftest import make_vehicle


def test_brake_stops_the_vehicle_without_reversing():
    omega = 2.0 / 0.095
    vehicle = make_vehicle(1, omega=(omega, omega))
    res = simulate(vehicle, 0.0, 0.0, t_end=6.0, dt_out=0.01, tau_brake_r=1.0, tau_brake_l=1.0)
    assert res["v0"].min() > -1e-7          # integrator round-off only
    assert res["v0"][-1] < 1e-3
    assert (res["P_brake"] >= 0).all()
    assert res["E_brake"][-1] == pytest.approx(res["KE"][0] - res["KE"][-1], rel=1e-7)


def test_brake_holds_on_a_slope_with_small_creep():
    """Regularised Coulomb brake: on tan(5 deg) 2 N m brakes hold the G1T to a creep of 0.8 mm/s, where
    the brakes balance the along-slope weight, 2 tau_b tanh(|omega| / omega_eps) / r = W tan(5 deg)
    (the planar model's m g tan theta). Holding is stiff (eigenvalue ~ -tau_b / (omega_eps Mbar)):
    README, "Numerical notes": LSODA and DOP853 give the same answer (727 against 19784 RHS calls)."""
    slope = math.tan(math.radians(5))
    vehicle = make_vehicle(1, slope=(slope, 0.0))
    runs = {method: simulate(vehicle, 0.0, 0.0, t_end=10.0, dt_out=0.1, tau_brake_r=2.0, tau_brake_l=2.0,
                             tolerances=Tolerances(method=method))
            for method in ("LSODA", "DOP853")}
    lsoda, dop = runs["LSODA"], runs["DOP853"]
    assert lsoda.completed and dop.completed
    # differences over the whole run, measured at 7498880: poses 3.8e-13 m / 2.5e-29 rad, energies
    # 6.6e-11 J, v0 3.3e-10 m/s, wheel speeds 3.5e-9 rad/s (DOP853 jitters at its stability limit; LSODA
    # agrees with Radau at rtol 1e-12 to 1.5e-14 rad/s): the README's "to 1e-9" holds except the wheel speeds
    for name in ("x0", "y0", "psi0", "x1", "y1", "psi1", "KE", "PE", "E_brake", "E_grav", "v0"):
        assert np.abs(lsoda[name] - dop[name]).max() < 1e-9, name
    for name in ("omega_r0", "omega_l0"):
        assert np.abs(lsoda[name] - dop[name]).max() < 1e-8, name
    weight = 2 * (16.0 + 2 * 0.5) * 9.81
    omega_creep = -0.01 * math.atanh(weight * slope * 0.095 / (2 * 2.0))       # -8.538e-3 rad/s
    assert lsoda["omega_r0"][-1] == pytest.approx(omega_creep, rel=1e-9)         # measured 5e-16
    assert dop["omega_l0"][-1] == pytest.approx(omega_creep, rel=1e-6)           # measured 2.8e-7
    assert lsoda["v0"][-1] == pytest.approx(0.095 * omega_creep, rel=1e-9)       # -0.81 mm/s
    assert lsoda["x0"][-1] < 0 and np.diff(lsoda["x0"]).max() < 0               # creeps downhill, never uphill
    # brakes dissipate what gravity releases (from rest, no other loss)
    assert lsoda["E_brake"][-1] == pytest.approx(-lsoda["E_grav"][-1] - lsoda["KE"][-1], rel=1e-7)
    assert lsoda.stats["n_rhs"] < dop.stats["n_rhs"] / 10                         # measured 727 against 19784


def test_negative_brake_torque_is_rejected_not_integrated():
    """A brake torque is a magnitude: a negative command stops the run with a clear message."""
    omega = 1.0 / 0.095
    vehicle = make_vehicle(0, omega=(omega, omega))
    res = simulate(vehicle, 0.0, 0.0, t_end=2.0, dt_out=0.1, tau_brake_r=lambda t: 0.5 if t < 1 else -0.5)
    assert not res.completed and res.error_kind == "input"
    assert "tau_brake_r0 = -0.5 N.m: must be >= 0" in res.error
    assert res.time[-1] == pytest.approx(1.0, abs=0.1)       # samples before the bad input are kept


def test_non_finite_torque_is_rejected():
    vehicle = make_vehicle(1)
    res = simulate(vehicle, "np.where(t < 0.3, 1.0, np.nan)", 1.0, t_end=1.0, dt_out=0.1)
    assert res.error_kind == "input" and "tau_r0 = nan: must be finite" in res.error


def test_jackknife_stops_with_time_joint_and_angle():
    """Reversing a G2T is unstable: the run stops at the limit and keeps the samples before it."""
    omega = -1.0 / 0.095
    vehicle = make_vehicle(2, psi=[0.0, 0.02, 0.0], omega=(omega, omega), model={"jackknife_limit": 1.0})
    res = simulate(vehicle, -0.3, -0.3, t_end=30.0, dt_out=0.1)
    assert not res.completed
    jk = res.jackknife
    assert abs(abs(jk.angle) - 1.0) < 1e-9 and jk.joint in (1, 2)
    assert 0 < jk.time < 30 and res.time[-1] == pytest.approx(jk.time)
    assert f"|beta{jk.joint}| = 1 rad" in jk.message and f"t = {jk.time:.6g} s" in jk.message
    assert np.abs(np.column_stack((res["beta1"], res["beta2"]))).max() <= 1.0 + 1e-9
