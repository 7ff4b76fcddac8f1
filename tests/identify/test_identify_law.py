"""Law et al. (2004) two-axle moving-load case: axle forces reconstructed from the identified
parameters against the true interaction forces of the generator's simulation."""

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
from fe_update.vbi import beam_bridge, simulate
from fe_update.vbi.vehicles import model1
from tests.identify.cases import (
    FS,
    MODEL1_FACTORS,
    errors_pct,
    rough_road,
    true_truck,
)


@pytest.mark.slow
def test_law_et_al_two_axle_case_axle_forces():
    """Reference: Law et al. (2004) moving-force case - 40 m SS beam, EI = 1.27914e11 N m2,
    rho A = 12000 kg/m, 2 % damping, two axles 4 m apart at 40 m/s, 200 Hz. The true axle
    forces are the contact forces of the generator's true-truck simulation; the forces
    re-simulated from the identified Model-1 parameters (posterior mean) match them with an RMS
    error below 3 % of the mean axle load (measured: 0.3 % front, 1.5 % rear). The thesis's
    method (bootstrap filter): its truck is 8 % off its weighing, which the default method
    takes as a constraint."""
    bridge = beam_bridge(40.0, 1.27914e11, 12000.0, 4, 0.02)
    nominal = nominal_vehicle(1, 4.0, 1.8, 60.0, 120.0)
    truth = true_truck(nominal, MODEL1_FACTORS)
    road = rough_road(5, bridge.length_m)
    sensors = np.array([[20.0, 0.0], [30.0, 0.0]])
    speed_kmh = 40.0 * 3.6
    t, acc = simulate_run_record(bridge, dict(type="model1", **truth), speed_kmh, 0.0, 1,
                                 sensors, FS, 0.05, np.random.default_rng(6), 0.5, road=road)
    res = identify_passage(bridge, nominal, PassageRecord(t, acc, sensors),
                           Passage(speed_kmh, 0.0, 1, 0.5, road),
                           IdentifyOptions(method="bootstrap", n_particles=2000), np.random.default_rng(7))
    ref = simulate(bridge, model1(**truth), road, 40.0, sensors, dt_s=1.0 / (16 * FS),
                   record_vehicle=False)
    f_true = ref.contact_N[0, ::16][:res.time_s.size]
    diff = res.contact_force_N - f_true
    rel_total = np.sqrt(np.mean(diff**2, axis=0)) / f_true.mean(axis=0)
    dyn = f_true - ref.static_load_N[0]
    rel_dyn = np.sqrt(np.mean(diff**2, axis=0)) / np.sqrt(np.mean(dyn**2, axis=0))
    print("Law case: axle-force RMS error / mean load", rel_total,
          "/ RMS dynamic part", rel_dyn, "param errors %",
          {k: round(v, 2) for k, v in errors_pct(res, truth).items()})
    assert np.all(rel_total < 0.03)
