"""Vehicle identification on simulated passages: the truth is the parameter set this file's
generator gives to the VBI simulation (``simulate_run_record``), never the filter's output."""

from __future__ import annotations

import numpy as np
import pytest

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


@pytest.mark.slow
def test_model1_midspan_5pct_noise_within_5pct():
    """Reference: the generator's true Model-1 truck. 25 m SS beam (EI = 3.33e10 N m2,
    m = 9212 kg/m, 2 % damping, 4 modes), 60 km/h on ISO class B roughness, one midspan
    accelerometer, 5 % noise. Three independent filter runs (seeds 5, 6, 7; 1000 particles,
    default annealed passes): the median error of every parameter is within 5 % and no run is
    off by more than 10 % (the seed thesis reports 2-7 % at midspan)."""
    bridge = beam_bridge(25.0, 3.3292e10, 9212.0, 4, 0.02)
    nominal = nominal_vehicle(1, 4.0, 1.8, 60.0, 120.0)
    truth = true_truck(nominal, MODEL1_FACTORS)
    road = rough_road(3, bridge.length_m)
    sensors = np.array([[12.5, 0.0]])
    t, acc = simulate_run_record(bridge, dict(type="model1", **truth), 60.0, 0.0, 1, sensors,
                                 FS, 0.05, np.random.default_rng(1), 0.5, road=road)
    runs = []
    for seed in (5, 6, 7):
        res = identify_passage(bridge, nominal, PassageRecord(t, acc, sensors),
                               Passage(60.0, 0.0, 1, 0.5, road),
                               IdentifyOptions(n_particles=1000), np.random.default_rng(seed))
        runs.append(errors_pct(res, truth))
        print("Model-1 errors %, seed", seed, {k: round(v, 2) for k, v in runs[-1].items()})
    err = np.array([[r[n] for n in MODEL1_FACTORS] for r in runs])
    assert np.all(np.median(np.abs(err), axis=0) < 5.0)
    assert np.abs(err).max() < 10.0
    assert sorted(res.fixed) == sorted(set(nominal) - set(MODEL1_FACTORS))


def short_case(noise_std=None, seed=11):
    bridge = beam_bridge(20.0, 2.0e10, 8000.0, 3, 0.02)
    nominal = nominal_vehicle(1, 4.0, 1.8, 60.0, 120.0)
    truth = true_truck(nominal, MODEL1_FACTORS)
    road = rough_road(6, bridge.length_m)
    sensors = np.array([[10.0, 0.0]])
    t, acc = simulate_run_record(bridge, dict(type="model1", **truth), 90.0, 0.0, 1, sensors,
                                 FS, 0.05, np.random.default_rng(0), 0.2, road=road)
    opts = IdentifyOptions(n_particles=200, noise_std_m_s2=noise_std, anneal=(3.0, 1.0))
    return identify_passage(bridge, nominal, PassageRecord(t, acc, sensors),
                            Passage(90.0, 0.0, 1, 0.2, road), opts, np.random.default_rng(seed))


def test_same_seed_identical_results():
    """Same seed -> bit-identical posterior and ESS history; another seed -> different."""
    a, b, c = short_case(seed=11), short_case(seed=11), short_case(seed=12)
    np.testing.assert_array_equal(a.mean, b.mean)
    np.testing.assert_array_equal(a.ess, b.ess)
    np.testing.assert_array_equal(a.history_std, b.history_std)
    assert np.all(a.mean != c.mean)


def test_all_weights_vanish_model_error():
    """A noise std 1e4 times too small: no particle explains the record (every standardised
    residual beyond the 30-sigma guard) -> ModelError that suggests a remedy."""
    with pytest.raises(ModelError, match=r"widen the prior range, raise the noise level"):
        short_case(noise_std=1e-7)
