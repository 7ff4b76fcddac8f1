"""The independent truck-run generator against independent references: closed forms for the
truck and the logger, and the monolithic direct FE integration of :mod:`fe_update.vbi.
direct_fe` (bridge and vehicle in one Newmark system) for the coupled passage."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from fe_update.conventions import GRAVITY_M_S2
from fe_update.examples import independent_runs as ir
from fe_update.examples.field_test import true_model
from fe_update.examples.logger import decimation_filter, log_signal
from fe_update.examples.truck_ode import integrate_truck, truck_from_keys
from fe_update.model import load_model
from fe_update.vbi.direct_fe import direct_simulate
from fe_update.vbi.profile import build_road
from fe_update.vbi.vehicles import model1

MODEL = "models/example_bridge.toml"
CHANGES = {"deck.E_Pa": 0.88, "girder.E_Pa": 1.08, "bearings.vertical_N_m": 0.6}


def test_quarter_car_steady_state_matches_transfer_function():
    """Reference: the closed-form receptance of a quarter car on a harmonic ground
    G = g0 sin(w t): with D(s) = det([[m_s s^2 + c s + k, -(c s + k)], [-(c s + k),
    m_u s^2 + c s + k + k_t]]), the unsprung displacement is Z_u = k_t (m_s s^2 + c s + k)
    G / D. After the transient has decayed (20 s) the DOP853 solution's amplitude and phase
    match it to 1e-6 relative."""
    p = dict(ir.TRUE_MODEL1)
    truck = truck_from_keys(p)
    ms, mu = p["front_sprung_mass_kg"], p["front_unsprung_mass_kg"]
    k, c, kt = p["front_suspension_N_m"], p["front_suspension_damping_Ns_m"], p["front_tyre_N_m"]
    w, g0 = 2 * np.pi * 3.0, 0.01
    t = np.arange(0.0, 30.0, 1e-3)
    ground = np.column_stack([g0 * np.sin(w * t), np.zeros_like(t)])
    z, _ = integrate_truck(truck, t, ground)
    s = 1j * w
    d = (ms * s**2 + c * s + k) * (mu * s**2 + c * s + k + kt) - (c * s + k) ** 2
    zu = kt * (ms * s**2 + c * s + k) * g0 / d
    late = t > 20.0
    expect = np.imag(zu * np.exp(1j * w * t[late]))
    np.testing.assert_allclose(z[late, 1], expect, atol=1e-6 * abs(zu))


def test_static_wheel_loads_closed_form():
    """Reference: statics. Model-1: each axle carries (m_s + m_u) g. Model-3 with equal
    corner stiffnesses: the body weight splits front/rear by the lever rule (front share
    a2 / L, a2 = L - a1) and evenly left/right, each corner adding its unsprung weight."""
    p = dict(ir.TRUE_MODEL1)
    P = truck_from_keys(p).static_load_N
    np.testing.assert_allclose(P, [(5600 + 700) * GRAVITY_M_S2, (11400 + 850) * GRAVITY_M_S2],
                               rtol=1e-12)
    q = dict(ir.TRUE_MODEL3)
    for c in ("front_left", "front_right"):
        q[f"{c}_suspension_N_m"] = 2.2e5
    for c in ("rear_left", "rear_right"):
        q[f"{c}_suspension_N_m"] = 4.8e5
    P3 = truck_from_keys(q).static_load_N
    a1, span, ms = q["front_axle_to_cg_m"], q["axle_spacing_m"], q["sprung_mass_kg"]
    front = 0.5 * ms * GRAVITY_M_S2 * (span - a1) / span + 350.0 * GRAVITY_M_S2
    rear = 0.5 * ms * GRAVITY_M_S2 * a1 / span + 425.0 * GRAVITY_M_S2
    np.testing.assert_allclose(P3, [front, front, rear, rear], rtol=1e-10)


def test_logger_passes_the_band_and_stops_aliases():
    """Reference: sines. A 12 Hz sine comes out of the logger (20 x 100 Hz -> 100 Hz) with
    gain 1 to 1e-4 and no delay; a 70 Hz sine (it would alias to 30 Hz) and a 55 Hz sine are
    attenuated below 1e-4; the FIR is symmetric (linear phase)."""
    r = 20
    t = np.arange(0.0, 20.0, 1.0 / (100.0 * r))
    x = np.column_stack([np.sin(2 * np.pi * f * t) for f in (12.0, 70.0, 55.0)])
    y = log_signal(x, r)
    ts = t[::r]
    mid = (ts > 5) & (ts < 15)
    np.testing.assert_allclose(y[mid, 0], np.sin(2 * np.pi * 12.0 * ts[mid]), atol=1e-4)
    assert np.max(np.abs(y[mid, 1:])) < 1e-4
    taps = decimation_filter(r)
    np.testing.assert_array_equal(taps, taps[::-1])


def test_survey_error_is_the_stated_one():
    """Reference: the stated survey error (0.3 mm std) and the 0.1 mm rounding (variance
    0.1^2 / 12): the surveyed tracks differ from the true road by an RMS of
    sqrt(0.3^2 + 0.1^2/12) mm within 5 % (about 1500 points per track)."""
    gen = ir.GeneratorSpec(run_up_m=20.0, road_margin_m=40.0)
    road = ir.true_road(24.0, [24.0], gen, np.random.default_rng(1))
    _, facts = ir.survey(road, gen, np.random.default_rng(2), length_m=24.0)
    assert facts["measured_error_mm_rms"] == pytest.approx(np.sqrt(0.3**2 + 0.1**2 / 12),
                                                           rel=0.05)


@pytest.fixture(scope="module")
def passage():
    """One Model-1 passage at 70 km/h over the example bridge's own mesh (mesh factor 1 to
    keep it short), point contact (no patch: the reference has none), 1 ms steps."""
    tm = true_model(load_model(MODEL), CHANGES)
    gen = ir.GeneratorSpec(run_up_m=10.0, free_vibration_s=0.5, patch_length_m=0.0,
                           patch_points=1, mesh_factor=1)
    xy = np.array([[6.0, -3.6], [12.0, -1.2], [18.0, 1.2]])
    dt = 1e-3
    bridge = ir.fine_bridge(tm, xy, dt, gen)
    road = ir.true_road(24.0, [24.0], gen, np.random.default_rng(0))
    truck = truck_from_keys(ir.TRUE_MODEL1)
    kin = ir.kinematics(truck, ir.RunSpec("R", 70.0, -1.75, 1), 24.0, dt, gen)
    cp = ir.couple(bridge, truck, ir.road_under_wheels(road, kin, gen), kin, gen)
    vehicle = model1(**{k: v for k, v in ir.TRUE_MODEL1.items() if k != "type"})
    prof = build_road(road.x, None, road.left[None], road.right[None], 1)
    damping = (tm.damping.ratio, bridge.first_hz, gen.rayleigh_upper_hz)

    def reference(step):
        t = kin.t[0] + step * np.arange(round((kin.t[-1] - kin.t[0]) / step) + 1)
        ref = direct_simulate(bridge.newmark.fe, vehicle, prof, 70.0 / 3.6, t, xy, -1.75, 1,
                              rayleigh=damping)
        keep = slice(None, None, round(dt / step))
        return -ref.acc_m_s2[keep], ref.contact_N[keep]

    return cp, kin, vehicle, reference, gen


def rel_rms(a, b):
    return np.sqrt(np.mean((a - b) ** 2, axis=0)) / np.sqrt(np.mean(b**2, axis=0))


@pytest.mark.slow
def test_coupled_passage_matches_monolithic_direct_fe(passage):
    """Reference: :func:`fe_update.vbi.direct_fe.direct_simulate`, the same FE bridge and the
    same truck in ONE Newmark system (Woodbury coupling per step), same road, same Rayleigh
    damping, same 1 ms grid. The waveform relaxation converged below its tolerance; with the
    truck on the bridge, the sensor accelerations agree within 0.1 % RMS and the dynamic
    tyre forces within 0.2 %. The remaining difference is the reference's Newmark truck
    (DOP853 here): with the reference at 0.5 ms the force difference shrinks at least 2x."""
    cp, kin, vehicle, reference, gen = passage
    assert cp.last_change < gen.relax_tol and cp.sweeps <= 8
    acc, force = reference(1e-3)
    on = kin.t >= 0.0
    print("sweeps", cp.sweeps, "acc", rel_rms(cp.acc[on], acc[on]))
    assert np.all(rel_rms(cp.acc[on], acc[on]) < 1e-3)
    dyn = force[on] - vehicle.static_load_N[0]
    err1 = rel_rms(cp.force[on] - vehicle.static_load_N[0], dyn)
    assert np.all(err1 < 2e-3)
    _, force2 = reference(5e-4)
    dyn2 = force2[on] - vehicle.static_load_N[0]
    err2 = rel_rms(cp.force[on] - vehicle.static_load_N[0], dyn2)
    print("force differences at dt and dt/2:", err1, err2)
    assert np.all(err2 < 0.5 * err1)


def test_record_is_the_filtered_passage(passage):
    """Reference: the logger's definition. Before the entry the record is pure noise of the
    stated level; noise-free, the record equals the FIR-filtered fast signal sampled at fs
    (checked at the entry-aligned samples), and its time axis is k / fs."""
    cp, kin, _, _, gen = passage
    run = ir.RunSpec("R", 70.0, -1.75, 1, entry_time_s=1.5)
    quiet = replace(gen, noise_ratio=0.0, rate_factor=10)
    t_rec, rec = ir.record_of(cp, run, 100.0, 1.5, quiet, np.random.default_rng(0))
    np.testing.assert_allclose(np.diff(t_rec), 0.01, atol=1e-9)
    k0 = int(np.searchsorted(kin.t, -1e-12))
    fast = np.vstack([np.zeros((1500, cp.acc.shape[1])), cp.acc[k0:]])
    expect = log_signal(fast, 10)
    np.testing.assert_allclose(rec, expect[: rec.shape[0]], atol=1e-12)
    assert np.max(np.abs(rec[t_rec < 1.2])) < 1e-6 * np.max(np.abs(rec))
