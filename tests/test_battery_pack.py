"""The battery pack's laws (powertrain.components.Pack) against hand formulas, with cell values chosen to
reach every branch: no RC pair, one pair, two pairs, an ideal source (R0 = 0), the charge taper."""
from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from powertrain.components import Pack

CELL = dict(cells_series=7, cells_parallel=2, capacity_Ah=2.5, ocv_soc=(0.0, 0.5, 1.0), ocv_V=(3.0, 3.6, 4.2),
            R0_ohm=0.02, R1_ohm=0.01, C1_F=2000.0, R2_ohm=0.03, C2_F=30000.0, coulombic_efficiency=0.98,
            soc_min=0.1, soc_max=0.9, soc_initial=0.5, V_cell_min_V=2.8, V_cell_max_V=4.25,
            I_discharge_max_A=40.0, I_charge_max_A=12.0, soc_taper_start=0.7)


def pack(**changes) -> Pack:
    values = {**CELL, **changes}
    values["capacity_C"] = values["capacity_Ah"] * 3600.0 * values["cells_parallel"]
    return Pack(SimpleNamespace(**values))


def test_series_and_parallel_scaling():
    p = pack()
    assert (p.R0, p.R1, p.R2) == pytest.approx((7 * 0.02 / 2, 7 * 0.01 / 2, 7 * 0.03 / 2), rel=1e-15)
    assert (p.C1, p.C2) == pytest.approx((2000.0 * 2 / 7, 30000.0 * 2 / 7), rel=1e-15)
    assert (p.V_min, p.V_max) == pytest.approx((7 * 2.8, 7 * 4.25), rel=1e-15)
    assert p.ocv(0.25) == pytest.approx(7 * 3.3, rel=1e-15) and p.ocv(1.5) == pytest.approx(7 * 4.2)


@pytest.mark.parametrize("soc, accept", [(0.5, 12.0), (0.7, 12.0), (0.8, 6.0), (0.85, 3.0), (0.9, 0.0),
                                         (0.95, 0.0)])
def test_charge_acceptance_tapers_to_zero_at_the_ceiling(soc, accept):
    assert pack().charge_limit(soc) == pytest.approx(accept, rel=1e-12, abs=1e-15)


def test_no_taper_when_it_starts_at_the_ceiling():
    p = pack(soc_taper_start=0.9)
    assert p.charge_limit(0.89) == 12.0 and p.charge_limit(0.9) == 0.0


@pytest.mark.parametrize("p0, k", [(300.0, 0.0), (300.0, 0.5), (-200.0, 0.0), (50.0, -0.2)])
def test_terminal_voltage_solves_the_power_balance(p0, k):
    """V I = p0 + k V with V = emf - R0 I, the root on the stable branch (I from the smaller root)."""
    p = pack()
    emf = 25.0
    v, i, feasible = p.terminal(emf, p0, k)
    assert feasible
    assert v == pytest.approx(emf - p.R0 * i, rel=1e-14)
    assert v * i == pytest.approx(p0 + k * v, rel=1e-12, abs=1e-12)
    a = emf + k * p.R0                                   # by hand: R0 I^2 - a I + (p0 + k emf) = 0
    assert i == pytest.approx((a - math.sqrt(a * a - 4 * p.R0 * (p0 + k * emf))) / (2 * p.R0), rel=1e-13)


def test_ideal_source_and_voltage_collapse():
    ideal = pack(R0_ohm=0.0)
    assert ideal.terminal(24.0, 240.0, 0.5) == (24.0, 10.5, True)     # I = p0 / emf + k
    p = pack()
    v, i, feasible = p.terminal(25.0, 1e4, 0.0)          # more than emf^2 / (4 R0) = 2232 W
    assert not feasible and i == pytest.approx(25.0 / (2 * p.R0), rel=1e-12) and v == pytest.approx(12.5)
    v, i, feasible = p.terminal(25.0, 25.0 ** 2 / (4 * p.R0), 0.0)   # exactly the maximum-power point
    assert feasible and v == pytest.approx(12.5, rel=1e-9)


@pytest.mark.parametrize("current, chem", [(5.0, 5.0), (0.0, 0.0), (-5.0, -4.9)])
def test_chemical_current(current, chem):
    assert pack().chemical_current(current) == pytest.approx(chem, rel=1e-15)


def test_losses_of_every_resistor_and_of_charging():
    p = pack()
    ocv = 25.0
    assert p.loss(4.0, 0.2, 0.3, ocv) == pytest.approx(p.R0 * 16 + 0.04 / p.R1 + 0.09 / p.R2, rel=1e-14)
    assert p.loss(-4.0, 0.2, 0.3, ocv) == pytest.approx(p.R0 * 16 + 0.04 / p.R1 + 0.09 / p.R2 + 0.02 * ocv * 4,
                                                        rel=1e-14)
    assert p.loss(0.0, 0.0, 0.0, ocv) == 0.0
    none = pack(R1_ohm=0.0, R2_ohm=0.0)                  # no RC pairs: only R0 and the coulombic loss
    assert none.loss(4.0, 0.2, 0.3, ocv) == pytest.approx(none.R0 * 16, rel=1e-15)
    assert none.loss(-4.0, 0.0, 0.0, ocv) == pytest.approx(none.R0 * 16 + 0.02 * ocv * 4, rel=1e-15)


def test_rc_pair_rates_and_stored_energy():
    p = pack()
    d1, d2 = p.rc_rates(3.0, 0.1, 0.2)
    assert d1 == pytest.approx(3.0 / p.C1 - 0.1 / (p.R1 * p.C1), rel=1e-14)
    assert d2 == pytest.approx(3.0 / p.C2 - 0.2 / (p.R2 * p.C2), rel=1e-14)
    assert p.stored_rc_energy(0.1, 0.2) == pytest.approx(0.5 * p.C1 * 0.01 + 0.5 * p.C2 * 0.04, rel=1e-14)
    none = pack(R1_ohm=0.0, R2_ohm=0.0)
    assert none.rc_rates(3.0, 0.1, 0.2) == (0.0, 0.0)
    assert none.stored_rc_energy(0.0, 0.2) == 0.0
    one = pack(R2_ohm=0.0)
    assert one.rc_rates(3.0, 0.1, 0.2)[1] == 0.0 and one.stored_rc_energy(0.1, 0.2) == pytest.approx(
        0.5 * one.C1 * 0.01, rel=1e-14)
