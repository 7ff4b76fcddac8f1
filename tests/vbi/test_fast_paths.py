"""The shared-vehicle fast path of VBIStepper.simulate equals the per-member Woodbury step
loop (the reference: the original per-batch recursion of VBIStepper.step)."""

import numpy as np

from fe_update.vbi import beam_bridge, build_road, iso8608_profiles, model1, model3
from fe_update.vbi.solver import VBIStepper
from tests.vbi.trucks import model3_keys

FIELDS = ("disp_m", "vel_m_s", "acc_m_s2", "moment_Nm", "contact_N", "vehicle_disp",
          "vehicle_vel", "vehicle_acc", "modal_q")


def _close(fast, ref):
    for name in FIELDS:
        a, b = getattr(fast, name), getattr(ref, name)
        if b is None:
            assert a is None
            continue
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-10 * np.abs(b).max(), err_msg=name)


def _random_case(seed):
    rng = np.random.default_rng(seed)
    n_b = int(rng.integers(2, 6))
    bridge = beam_bridge(float(rng.uniform(15, 35)), float(rng.uniform(3e9, 3e10)),
                         float(rng.uniform(2e3, 1e4)), n_modes=int(rng.integers(3, 12)),
                         damping_ratio=float(rng.uniform(0, 0.04)))
    x = np.arange(-15.0, bridge.length_m + 15.0, 0.05)
    left = iso8608_profiles(x, "C", rng, n_b, band=(0.05, 5.0))
    right = iso8608_profiles(x, "C", rng, n_b, band=(0.05, 5.0))
    road = build_road(x, None, left, right, n_b, contact_length_m=0.2)
    one = model1(front_sprung_mass_kg=rng.uniform(4e3, 8e3), front_unsprung_mass_kg=700.0,
                 front_suspension_N_m=rng.uniform(1e6, 3e6), front_suspension_damping_Ns_m=1e4,
                 front_tyre_N_m=3.5e6, rear_sprung_mass_kg=rng.uniform(8e3, 12e3),
                 rear_unsprung_mass_kg=1000.0, rear_suspension_N_m=rng.uniform(2e6, 4e6),
                 rear_suspension_damping_Ns_m=2e4, rear_tyre_N_m=7e6,
                 front_tyre_damping_Ns_m=float(rng.choice([0.0, 800.0])),
                 axle_spacing_m=4.5, track_width_m=2.0)
    kw = {"speed_m_s": float(rng.uniform(10, 30)), "lane_y_m": float(rng.uniform(-1, 1)),
          "direction": int(rng.choice([1, -1])), "dt_s": 1e-3,
          "stations_xy": [[bridge.length_m / 2, 0.0], [bridge.length_m / 3, 0.0]],
          "approach_m": 5.0}
    return bridge, one.take(np.zeros(n_b, int)), road, kw


def test_shared_vehicle_path_equals_step_loop_random_cases():
    """Reference: method='steps' (per-member Woodbury recursion), 1e-10 of each field's
    largest value, on random bridges, vehicles (with/without tyre damping), roads, lanes and
    directions; the batch shares one vehicle so 'auto' takes the shared path."""
    for seed in range(4):
        bridge, veh, road, kw = _random_case(seed)
        st = VBIStepper(bridge, veh, road, **kw)
        assert st.shared_vehicle()
        fast = st.simulate(record_modal=True, method="auto")
        ref = st.simulate(record_modal=True, method="steps")
        _close(fast, ref)


def test_shared_path_model3_single_passage():
    """Reference: the step loop; Model-3 (pitch/roll, four wheels) on two rough tracks, one
    passage (n_batch = 1 is always shared)."""
    bridge = beam_bridge(24.0, 2.0e10, 8.0e3, n_modes=10, damping_ratio=0.02)
    x = np.arange(-20.0, 50.0, 0.05)
    left = iso8608_profiles(x, "B", np.random.default_rng(5), 1)
    right = iso8608_profiles(x, "B", np.random.default_rng(6), 1)
    road = build_road(x, None, left, right, 1)
    veh = model3(**model3_keys())
    st = VBIStepper(bridge, veh, road, 16.0, 0.8, 1, 1e-3, [[12.0, 0.8], [6.0, 0.0]], 3.0)
    _close(st.simulate(method="dense"), st.simulate(method="steps"))


def test_step_api_equals_shared_simulate():
    """Reference: the public step() loop (particle-filter API) against simulate() on the
    shared fast path: identical histories to 1e-10 of the largest value."""
    bridge, veh, road, kw = _random_case(11)
    st = VBIStepper(bridge, veh, road, **kw)
    full = st.simulate()
    state = st.initial_state()
    acc, contact = [st.output(state, 0).acc_m_s2], [st.output(state, 0).contact_N]
    for k in range(st.n_steps - 1):
        state, out = st.step(state, k)
        acc.append(out.acc_m_s2)
        contact.append(out.contact_N)
    np.testing.assert_allclose(np.stack(acc, 1), full.acc_m_s2, rtol=0,
                               atol=1e-10 * np.abs(full.acc_m_s2).max())
    np.testing.assert_allclose(np.stack(contact, 1), full.contact_N, rtol=1e-10)


def test_shared_path_single_passage_with_tyre_damping():
    """Reference: the step loop; one passage (the load carried as an extra column of the
    per-step coupling factor) of a Model-1 vehicle with tyre dampers on a rough road, both
    directions: all fields within 1e-10 of their largest value."""
    bridge, veh, road, kw = _random_case(0)
    assert np.any(veh.contact_c_Ns_m)
    for direction in (1, -1):
        kw = {**kw, "direction": direction}
        st = VBIStepper(bridge, veh.take([0]), road.take([0]), **kw)
        _close(st.simulate(record_modal=True), st.simulate(record_modal=True, method="steps"))
