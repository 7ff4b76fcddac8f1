"""The particle-batch pass (fe_update/vbi/particles.py: bridge in time blocks, vehicles in
their modal coordinates) against the Woodbury step loop of the same passage, the reference:
the per-step recursion of the coupled system, integrated without any of the split's algebra."""

import numpy as np
import pytest

from fe_update import parallel
from fe_update.vbi import (
    beam_bridge,
    build_road,
    iso8608_profiles,
    model1,
    model2,
    model3,
    particles,
)
from fe_update.vbi.particles import VehicleModes
from fe_update.vbi.solver import VBIStepper
from tests.vbi.trucks import CORNERS, model3_keys


def _road(bridge, rng, n):
    x = np.arange(-15.0, bridge.length_m + 15.0, 0.05)
    left = iso8608_profiles(x, "C", rng, n, band=(0.05, 5.0))
    right = iso8608_profiles(x, "C", rng, n, band=(0.05, 5.0))
    return build_road(x, None, left, right, n, contact_length_m=0.2)


def _model1(rng, n, damping_scale=1.0):
    return model1(front_sprung_mass_kg=rng.uniform(4e3, 8e3, n), front_unsprung_mass_kg=700.0,
                  front_suspension_N_m=rng.uniform(1e6, 3e6, n),
                  front_suspension_damping_Ns_m=damping_scale * rng.uniform(5e3, 2e4, n),
                  front_tyre_N_m=rng.uniform(3e6, 4e6, n),
                  rear_sprung_mass_kg=rng.uniform(8e3, 12e3, n), rear_unsprung_mass_kg=1000.0,
                  rear_suspension_N_m=rng.uniform(2e6, 4e6, n),
                  rear_suspension_damping_Ns_m=damping_scale * rng.uniform(1e4, 3e4, n),
                  rear_tyre_N_m=7e6, axle_spacing_m=4.5, track_width_m=2.0)


def _stepper(bridge, vehicle, road, rng):
    return VBIStepper(bridge, vehicle, road, float(rng.uniform(10, 30)),
                      float(rng.uniform(-1, 1)), int(rng.choice([1, -1])), 2e-3,
                      [[bridge.length_m / 2, 0.8], [bridge.length_m / 3, -0.5]], 5.0, 0.4)


def _assert_matches_step_loop(st, every=1, members=None, first=0):
    ref = st.simulate(record_vehicle=False, method="steps").acc_m_s2[:, first::every]
    fast = st.sensor_accelerations(every, members, first)
    assert fast.shape == ref.shape
    np.testing.assert_allclose(fast, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize("seed", range(4))
def test_model1_particles_equal_the_step_loop(seed):
    """Reference: the step loop; random beams with torsion modes, Model-1 vehicles all
    different, a rough road shared by the batch (seeds 0, 1) or one per member (2, 3), both
    directions, run-up and free vibration, every level and every third (from a later level
    too, and again on the same stepper so that its cached block kernels are reused):
    accelerations within 1e-9 of their largest value (measured 3e-13 to 1e-12; 4e-11 in the
    benchmark, 25 FE modes)."""
    rng = np.random.default_rng(seed)
    bridge = beam_bridge(float(rng.uniform(15, 35)), float(rng.uniform(3e9, 3e10)),
                         float(rng.uniform(2e3, 1e4)), n_modes=int(rng.integers(3, 12)),
                         damping_ratio=float(rng.uniform(0, 0.04)), GJ_Nm2=5e9,
                         polar_mass_kg_m=6e4, n_torsion_modes=2)
    n = 6
    road = _road(bridge, rng, 1 if seed < 2 else n)
    st = _stepper(bridge, _model1(rng, n), road, rng)
    _assert_matches_step_loop(st, every=1)
    _assert_matches_step_loop(st, every=3, members=4)
    _assert_matches_step_loop(st, every=3, members=4, first=int(rng.integers(1, 400)))
    _assert_matches_step_loop(st.with_vehicle(_model1(rng, n)), every=1)


def test_model3_four_wheels_and_model2_body_modes():
    """Reference: the step loop; Model-3 (4 wheels on two tracks, roll) and Model-2 with two
    flexible body modes, different parameters per member, on a continuous two-span beam."""
    rng = np.random.default_rng(7)
    bridge = beam_bridge(None, 1.5e10, 9e3, n_modes=8, damping_ratio=0.02,
                         spans_m=[14.0, 18.0])
    corners = {c: (mu, ks * rng.uniform(0.8, 1.2, 4), cs, kt)
               for c, (mu, ks, cs, kt) in CORNERS.items()}
    m3 = model3(**model3_keys(corners, sprung_mass_kg=rng.uniform(14e3, 18e3, 4)))
    _assert_matches_step_loop(_stepper(bridge, m3, _road(bridge, rng, 1), rng))
    m2 = model2(body_length_m=9.0, body_mass_kg_m=rng.uniform(1500, 2500, 3), body_EI_Nm2=4e8,
                body_modes=2, body_damping_ratio=0.02, front_axle_from_body_front_m=1.5,
                axle_spacing_m=5.0, front_unsprung_mass_kg=600.0, front_suspension_N_m=1e6,
                front_suspension_damping_Ns_m=1e4, front_tyre_N_m=3e6,
                rear_unsprung_mass_kg=900.0, rear_suspension_N_m=2e6,
                rear_suspension_damping_Ns_m=2e4, rear_tyre_N_m=6e6, track_width_m=1.8)
    _assert_matches_step_loop(_stepper(bridge, m2, _road(bridge, rng, 3), rng))


@pytest.mark.parametrize(("members", "cache_bytes"), [(None, particles.CACHE_BYTES),
                                                     (210, particles.CACHE_BYTES), (None, 0)])
def test_threaded_pieces_give_the_numbers_of_one_thread(monkeypatch, members, cache_bytes):
    """Reference: the same batch on one thread (equal to the last bit: each member's
    arithmetic is its own), and the step loop. 250 Model-1 vehicles, one road each, in 2
    pieces on 3 threads (passes of 210 and 40 with ``members``: 2 + 1 pieces), on a fresh
    stepper, so the pieces also build the block kernels side by side; with no room in the
    kernel cache, each piece builds its own."""
    def stepper():
        rng = np.random.default_rng(11)
        bridge = beam_bridge(24.0, 1e10, 7e3, n_modes=9, damping_ratio=0.02, GJ_Nm2=5e9,
                             polar_mass_kg_m=6e4, n_torsion_modes=2)
        return _stepper(bridge, _model1(rng, 250), _road(bridge, rng, 250), rng)

    monkeypatch.setattr(parallel, "blas_threads", lambda: 1)
    one = stepper().sensor_accelerations(2, None, 0)
    monkeypatch.setattr(parallel, "blas_threads", lambda: 3)
    monkeypatch.setattr(particles, "CACHE_BYTES", cache_bytes)
    st = stepper()
    threaded = st.sensor_accelerations(2, members, 0)
    np.testing.assert_array_equal(threaded, one)
    ref = st.simulate(record_vehicle=False, method="steps").acc_m_s2[:, ::2]
    np.testing.assert_allclose(threaded, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_overdamped_vehicle_modes_use_real_blocks():
    """Reference: the step loop; suspension dampers 30x the usual make the sprung-mass modes
    overdamped (real multipliers, paired in real blocks): the same accelerations."""
    rng = np.random.default_rng(3)
    bridge = beam_bridge(22.0, 1e10, 6e3, n_modes=6, damping_ratio=0.01)
    veh = _model1(rng, 5, damping_scale=30.0)
    st = _stepper(bridge, veh, _road(bridge, rng, 1), rng)
    assert not np.all(VehicleModes.of(st.system).is_complex)
    _assert_matches_step_loop(st)


def test_tyre_damping_falls_back_to_the_step_loop():
    """Tyre dampers are outside the split formulation: the pass is the step loop's, exactly."""
    rng = np.random.default_rng(4)
    bridge = beam_bridge(20.0, 1e10, 6e3, n_modes=5, damping_ratio=0.02)
    veh = model1(front_sprung_mass_kg=rng.uniform(4e3, 8e3, 3), front_unsprung_mass_kg=700.0,
                 front_suspension_N_m=2e6, front_suspension_damping_Ns_m=1e4,
                 front_tyre_N_m=3.5e6, rear_sprung_mass_kg=1e4, rear_unsprung_mass_kg=1000.0,
                 rear_suspension_N_m=3e6, rear_suspension_damping_Ns_m=2e4, rear_tyre_N_m=7e6,
                 front_tyre_damping_Ns_m=500.0, axle_spacing_m=4.5, track_width_m=2.0)
    st = _stepper(bridge, veh, _road(bridge, rng, 1), rng)
    ref = st.simulate(record_vehicle=False, method="steps").acc_m_s2
    assert np.array_equal(st.sensor_accelerations(), ref)
