"""Vehicle identification on simulated passages: the truth is the parameter set this file's
generator gives to the VBI simulation (``simulate_run_record``), never the identifier's
output. These records come from the identifier's own VBI (a check of the methods on the
model they assume); the acceptance on independent records is test_acceptance.py."""

from __future__ import annotations

import numpy as np
import pytest

from fe_update.conventions import GRAVITY_M_S2
from fe_update.errors import ModelError
from fe_update.identify.identification import (
    IdentifyOptions,
    Passage,
    PassageRecord,
    identify_passage,
)
from fe_update.identify.synthetic import simulate_run_record
from fe_update.identify.vehicle_params import nominal_vehicle
from fe_update.vbi import beam_bridge
from tests.identify.cases import FS, MODEL1_FACTORS, errors_pct, rough_road, true_truck


def simulated(bridge, speed_kmh: float, entry_s: float, road_seed: int):
    """(nominal, truth, record, passage) of a Model-1 truck (MODEL1_FACTORS off the typical
    truck of its axle loads; the nominal vehicle is that of its weighed loads) crossing ``bridge`` with one midspan sensor and 5 % noise."""
    truth = true_truck(nominal_vehicle(1, 4.0, 1.8, 60.0, 120.0), MODEL1_FACTORS)
    # the identifier is told the truck's weighed axle loads (sprung + unsprung masses x g)
    loads = [(truth[f"{a}_sprung_mass_kg"] + truth[f"{a}_unsprung_mass_kg"]) * GRAVITY_M_S2
             / 1e3 for a in ("front", "rear")]
    nominal = nominal_vehicle(1, 4.0, 1.8, *loads)
    road = rough_road(road_seed, bridge.length_m)
    sensors = np.array([[0.5 * bridge.length_m, 0.0]])
    t, acc = simulate_run_record(bridge, dict(type="model1", **truth), speed_kmh, 0.0, 1,
                                 sensors, FS, 0.05, np.random.default_rng(road_seed - 2),
                                 entry_s, road=road)
    return nominal, truth, PassageRecord(t, acc, sensors), Passage(speed_kmh, 0.0, 1, entry_s,
                                                                   road)


@pytest.mark.slow
def test_model1_midspan_5pct_noise_within_3_std():
    """Reference: the generator's true Model-1 truck. 25 m SS beam (EI = 3.33e10 N m2,
    m = 9212 kg/m, 2 % damping, 4 modes), 60 km/h on ISO class B roughness, one midspan
    accelerometer, 5 % noise. Default method (tempered SMC, tyres and unsprung masses
    identified as nuisance parameters), two seeds: sprung masses within 3 % and every
    parameter within 3 posterior std of the truth. (One sensor does not pin the suspensions
    down once the tyres are unknown: measured -12 % / +18 % at 20-25 % posterior std; the
    thesis's 2-7 % held the tyres at their true values.)"""
    bridge = beam_bridge(25.0, 3.3292e10, 9212.0, 4, 0.02)
    nominal, truth, record, passage = simulated(bridge, 60.0, 0.5, 3)
    for seed in (5, 6):
        res = identify_passage(bridge, nominal, record, passage, IdentifyOptions(),
                               np.random.default_rng(seed))
        err = errors_pct(res, truth)
        print("Model-1 errors %, seed", seed, {k: round(v, 2) for k, v in err.items()})
        for i, n in enumerate(res.names):
            if n in truth:
                assert abs(res.mean[i] - truth[n]) < 3 * res.std[i], n
        assert abs(err["front_sprung_mass_kg"]) < 3 and abs(err["rear_sprung_mass_kg"]) < 3


def short_case(noise_std=None, seed=11, method="bootstrap"):
    bridge = beam_bridge(20.0, 2.0e10, 8000.0, 3, 0.02)
    nominal, _, record, passage = simulated(bridge, 90.0, 0.2, 6)
    opts = (IdentifyOptions(method="bootstrap", n_particles=200, noise_std_m_s2=noise_std,
                            anneal=(3.0, 1.0)) if method == "bootstrap"
            else IdentifyOptions(n_particles=60))
    return identify_passage(bridge, nominal, record, passage, opts, np.random.default_rng(seed))


@pytest.mark.parametrize("method", ["bootstrap", "smc"])
def test_same_seed_identical_results(method):
    """Same seed -> bit-identical posterior and history; another seed -> different."""
    a, b, c = (short_case(seed=11, method=method), short_case(seed=11, method=method),
               short_case(seed=12, method=method))
    np.testing.assert_array_equal(a.mean, b.mean)
    np.testing.assert_array_equal(a.ess, b.ess)
    np.testing.assert_array_equal(a.history_std, b.history_std)
    assert np.all(a.mean != c.mean)


def test_all_weights_vanish_model_error():
    """Bootstrap filter: a noise std 1e4 times too small: no particle explains the record
    (every standardised residual beyond the 30-sigma guard) -> ModelError that suggests a
    remedy."""
    with pytest.raises(ModelError, match=r"widen the prior range, raise the noise level"):
        short_case(noise_std=1e-7)
