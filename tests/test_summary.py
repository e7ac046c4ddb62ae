"""The co-simulation's energy summary against a hand-made balance: every term enters the closure with
its sign, the LuGre terms only for a LuGre vehicle, Wh/km from its definition (no FMU needed)."""
from __future__ import annotations

import pytest

from cosim.summary import LOSSES, summarize

# A balance made up so that each term is a distinct power of two [J]: the closure residual then says
# exactly which term was dropped or counted with the wrong sign.
TERMS = {"powertrain.E_loss_motor": 1.0, "powertrain.E_loss_chopper": 2.0, "powertrain.E_loss_gear": 4.0,
         "powertrain.E_loss_batt": 8.0, "powertrain.E_aux": 16.0, "gnt.E_drag": 32.0, "gnt.E_roll": 64.0,
         "gnt.E_brake": 128.0, "powertrain.E_stored": 256.0}
KE0, KE1, PE0, PE1 = 10.0, 522.0, 3.0, 1027.0     # dKE = 512 J, dPE = 1024 J


def final_values(extra: float = 0.0, **more) -> dict:
    accounted = sum(TERMS.values()) + (KE1 - KE0) + (PE1 - PE0) + sum(more.values())
    return {**TERMS, **more, "powertrain.E_batt": accounted + extra, "driver.distance": 250.0,
            "gnt.KE": KE1, "gnt.PE": PE1, "powertrain.E_regen_batt": 7.0, "powertrain.E_wheel": 600.0,
            "gnt.E_mech": 599.0, "powertrain.SOC": 0.75, "powertrain.E_lost_speed_floor": 0.5,
            "powertrain.E_lost_soc_ceiling": 0.25}


def test_closed_balance_has_zero_closure_error():
    s = summarize(final_values(), {"gnt.KE": KE0, "gnt.PE": PE0})
    assert s["energy_closure_rel_error"] == 0.0
    assert s["delta_KE_J"] == 512.0 and s["delta_PE_J"] == 1024.0
    assert {k: s[k] for k in LOSSES} == {k: TERMS[c] for k, c in LOSSES.items()}


@pytest.mark.parametrize("column", list(TERMS))
def test_every_term_enters_the_closure_with_its_sign(column):
    """Doubling one term leaves a residual of exactly minus that term: a dropped term or a wrong sign
    gives another number."""
    values = final_values()
    e_batt = values["powertrain.E_batt"]
    values[column] *= 2.0
    s = summarize(values, {"gnt.KE": KE0, "gnt.PE": PE0})
    assert s["energy_closure_rel_error"] * e_batt == pytest.approx(-TERMS[column], rel=1e-12)


def test_kinetic_and_potential_energy_enter_as_changes():
    s = summarize(final_values(extra=0.0), {"gnt.KE": KE0 + 1.0, "gnt.PE": PE0 + 2.0})
    e_batt = final_values()["powertrain.E_batt"]
    assert s["energy_closure_rel_error"] * e_batt == pytest.approx(3.0, rel=1e-12)   # 1 J and 2 J less accounted


def test_lugre_vehicle_adds_slip_loss_and_bristle_energy():
    values = final_values(**{"gnt.E_slip": 2048.0, "gnt.E_bristle": 4096.0})
    s = summarize(values, {"gnt.KE": KE0, "gnt.PE": PE0})
    assert s["energy_closure_rel_error"] == 0.0 and s["loss_slip_J"] == 2048.0
    values["gnt.E_bristle"] = 0.0                     # without the bristles the balance is 4096 J short
    s = summarize(values, {"gnt.KE": KE0, "gnt.PE": PE0})
    assert s["energy_closure_rel_error"] * values["powertrain.E_batt"] == pytest.approx(4096.0, rel=1e-12)


def test_skid_steer_vehicle_adds_the_lateral_sliding_loss():
    values = final_values(**{"gnt.E_slip": 2048.0, "gnt.E_bristle": 4096.0, "gnt.E_skid": 1024.0})
    s = summarize(values, {"gnt.KE": KE0, "gnt.PE": PE0})
    assert s["energy_closure_rel_error"] == 0.0 and s["loss_skid_J"] == 1024.0
    values["gnt.E_skid"] = 0.0                       # without it the balance is 1024 J short
    s = summarize(values, {"gnt.KE": KE0, "gnt.PE": PE0})
    assert s["energy_closure_rel_error"] * values["powertrain.E_batt"] == pytest.approx(1024.0, rel=1e-12)


def test_rolling_vehicle_has_no_slip_terms():
    s = summarize(final_values(), {"gnt.KE": KE0, "gnt.PE": PE0})
    assert "loss_slip_J" not in s


def test_energy_per_distance_and_lost_regeneration():
    values = final_values()
    s = summarize(values, {})
    assert s["Wh_per_km"] == pytest.approx(values["powertrain.E_batt"] / 3600.0 / 0.25, rel=1e-15)
    assert s["E_lost_regen_limits_J"] == {"speed_floor": 0.5, "soc_ceiling": 0.25}
    assert (s["E_regen_batt_J"], s["final_SOC"], s["wheel_work_powertrain_J"], s["wheel_work_vehicle_J"]) == \
        (7.0, 0.75, 600.0, 599.0)
    assert s["E_stored_J"] == 256.0
    assert summarize({**values, "powertrain.E_batt": 0.0}, {})["energy_closure_rel_error"] is None


def test_summary_keys_and_values_of_the_contract():
    """summary.json's keys are a contract: each with its value, and the initial state defaulting to 0 J."""
    values = final_values()
    s = summarize(values, {})                          # no initial values: KE and PE from 0 J
    assert s["E_batt_J"] == values["powertrain.E_batt"] and s["distance_m"] == 250.0
    assert s["delta_KE_J"] == KE1 and s["delta_PE_J"] == PE1


@pytest.mark.parametrize("distance, expected", [(0.0, None), (-3.0, None), (0.5, 2.0), (1.0, 1.0)])
def test_energy_per_km_only_for_a_run_that_moved_forward(distance, expected):
    """Wh/km is defined for a positive distance, also below 1 m (here E_batt is 1 Wh: 2000 and 1000 Wh/km)."""
    values = {**final_values(), "powertrain.E_batt": 3600.0, "driver.distance": distance}
    value = summarize(values, {})["Wh_per_km"]
    assert value is None if expected is None else value == pytest.approx(1000.0 * expected, rel=1e-15)


def test_undefined_values_are_shown_as_not_available():
    from cosim.summary import shown

    assert shown(None, ".2f") == "n/a" and shown(22.04166, ".2f") == "22.04" and shown(1.37e-5, ".2e") == "1.37e-05"


def test_a_closure_beyond_the_bound_is_a_warning_that_names_it_and_the_remedy():
    from cosim.summary import CLOSURE_WARNING

    values = final_values()
    base = summarize(values, {"gnt.KE": KE0, "gnt.PE": PE0})
    assert abs(base["energy_closure_rel_error"]) <= CLOSURE_WARNING and base["warnings"] == []
    e_batt = values["powertrain.E_batt"]
    for factor, warned in ((1.0 + 0.9 * CLOSURE_WARNING, False), (1.0 + 1.1 * CLOSURE_WARNING, True),
                           (1.0 - 1.1 * CLOSURE_WARNING, True)):
        # E_batt scaled with the accounted terms fixed: the closure is about 1 - 1/factor of either sign
        s = summarize({**values, "powertrain.E_batt": e_batt * factor}, {"gnt.KE": KE0, "gnt.PE": PE0})
        assert bool(s["warnings"]) == warned, (factor, s["energy_closure_rel_error"])
        if warned:
            assert f"{s['energy_closure_rel_error']:.2e}" in s["warnings"][0]
            assert "simulation.iterations" in s["warnings"][0] and "simulation.step_s" in s["warnings"][0]
    assert summarize({**values, "powertrain.E_batt": 0.0}, {})["warnings"] == []      # no closure: no warning


def test_a_sweep_names_its_points_with_a_closure_beyond_the_bound(capsys):
    from gnt_cli.gnt_cosim import _warn_of_closures

    rows = [{"id": "f8203d8b4cfe", "status": "ok", "kpis": {"energy_closure_rel_error": -2.2e-2}},
            {"id": "0734828d6ba3", "status": "ok", "kpis": {"energy_closure_rel_error": 1.5e-5}},
            {"id": "7c5ab571dc54", "status": "failed", "kpis": {}},
            {"id": "78eba9df9de1", "status": "ok", "kpis": {"energy_closure_rel_error": None}}]
    _warn_of_closures(rows)
    err = capsys.readouterr().err
    assert err.startswith("gnt-cosim: warning: 1 points with an energy closure beyond 0.001")
    assert err.rstrip().endswith(": f8203d8b4cfe")
    _warn_of_closures(rows[1:])
    assert capsys.readouterr().err == ""
