"""Model-3 (full truck with roll) identification: the four suspension stiffnesses."""

from __future__ import annotations

import numpy as np
import pytest

from fe_update.identify.identification import (
    IdentifyOptions,
    Passage,
    PassageRecord,
    identify_passage,
)
from fe_update.identify.synthetic import simulate_run_record
from fe_update.identify.vehicle_params import nominal_vehicle
from fe_update.vbi import beam_bridge
from tests.identify.cases import FS, errors_pct, rough_road, true_truck


@pytest.mark.slow
def test_model3_suspension_stiffnesses_within_10pct():
    """Reference: the generator's true Model-3 truck (four suspension stiffnesses +15, -10,
    -12, +10 % off nominal) on a 24 m beam with torsion modes (bending 3 + torsion 2),
    lane 1.5 m off centre, accelerometers at midspan on both edges, 5 % noise: each stiffness
    within 10 % (the thesis's method, bootstrap filter, on the identifier's own VBI; the
    default method's Model-3 acceptance on independent records is test_acceptance.py)."""
    bridge = beam_bridge(24.0, 2.5e10, 9000.0, 3, 0.02, GJ_Nm2=6.0e9,
                         polar_mass_kg_m=9000.0 * 9.0**2 / 12.0, n_torsion_modes=2)
    nominal = nominal_vehicle(3, 4.0, 1.8, 60.0, 120.0)
    factors = {"front_left_suspension_N_m": 1.15, "front_right_suspension_N_m": 0.90,
               "rear_left_suspension_N_m": 0.88, "rear_right_suspension_N_m": 1.10}
    truth = true_truck(nominal, factors)
    road = rough_road(4, bridge.length_m, tracks=2)
    sensors = np.array([[12.0, -4.0], [12.0, 4.0]])
    t, acc = simulate_run_record(bridge, dict(type="model3", **truth), 60.0, 1.5, 1, sensors,
                                 FS, 0.05, np.random.default_rng(2), 0.5, road=road)
    res = identify_passage(bridge, nominal, PassageRecord(t, acc, sensors),
                           Passage(60.0, 1.5, 1, 0.5, road),
                           IdentifyOptions(method="bootstrap", vehicle_model=3,
                                           n_particles=1500), np.random.default_rng(3))
    err = errors_pct(res, truth)
    print("Model-3 errors %:", {k: round(v, 2) for k, v in err.items()})
    assert {"kv11", "kv21", "kv12", "kv22"} <= set(res.aliases)
    assert max(abs(err[k]) for k in factors) < 10.0
