"""The measurement chain and the forward model's pieces against independent references:
scipy's sosfiltfilt, the exact poles of a damped oscillator, and the VBI at a fine step."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal
from scipy.interpolate import CubicSpline

from fe_update.identify.forward import prewarped
from fe_update.identify.measurement import MeasurementOptions, measurement_chain
from fe_update.vbi import beam_bridge, moving_forces, smooth_road
from fe_update.vbi.solver import VBIStepper


@pytest.mark.parametrize("offset_ms", [0.0, 0.4, 1.1])
def test_chain_equals_sosfiltfilt_at_the_record_times(offset_ms):
    """Reference: scipy.signal.sosfiltfilt with the 8-pole Butterworth at 0.4 fs, applied at
    the simulation rate (8 x 100 Hz) to a zero-padded random signal, then evaluated at the
    record times (offset by a fraction of a step from the simulation levels) by a cubic
    spline. The chain's block products agree to 1e-6 of the largest value (the kernel is
    cut at 1e-7 of its peak)."""
    chain = measurement_chain(100.0, offset_ms * 1e-3, MeasurementOptions())
    fast = np.random.default_rng(0).standard_normal((3, 4000, 2))
    fast[:, :300] = 0.0
    y = chain.sample(fast, 500, 300)
    sos = signal.butter(8, 40.0, fs=800.0, output="sos")
    ref = signal.sosfiltfilt(sos, np.pad(fast, ((0, 0), (3000, 3000), (0, 0))), axis=1)
    ref = ref[:, 3000:-3000]
    t_obs = (500 + 8 * np.arange(300)) / 800.0 + offset_ms * 1e-3
    expect = CubicSpline(np.arange(4000) / 800.0, ref, axis=1)(t_obs)
    assert np.max(np.abs(y - expect)) < 1e-6 * np.max(np.abs(expect))


def test_band_filter_is_applied_only_when_asked():
    """Reference: a 4-pole Butterworth band-pass (scipy) on the same samples; none when no
    band is set. A band above the record's Nyquist is refused."""
    x = np.random.default_rng(1).standard_normal((2, 500, 3))
    plain = measurement_chain(100.0, 0.0, MeasurementOptions())
    np.testing.assert_array_equal(plain.band_filter(x), x)
    band = measurement_chain(100.0, 0.0, MeasurementOptions(highpass_hz=0.5, lowpass_hz=30.0))
    sos = signal.butter(4, [0.5, 30.0], btype="bandpass", fs=100.0, output="sos")
    np.testing.assert_allclose(band.band_filter(x), signal.sosfiltfilt(sos, x, axis=1),
                               rtol=1e-12, atol=1e-14)
    with pytest.raises(ValueError, match="Nyquist"):
        measurement_chain(100.0, 0.0, MeasurementOptions(lowpass_hz=60.0))
    with pytest.raises(ValueError, match="below lowpass_hz"):
        MeasurementOptions(highpass_hz=20.0, lowpass_hz=10.0)


def free_vibration(bridge, dt, t_end=1.5):
    """Midspan acceleration of a beam after a short moving-force pulse crossed it (VBI)."""
    st = VBIStepper(bridge, moving_forces([1e5]), smooth_road(-10, 40), 100.0, 0.0, 1, dt,
                    np.array([[7.5, 0.0]]), free_vibration_s=t_end)
    sim = st.simulate(record_vehicle=False)
    free = sim.time_s > 15.0 / 100.0 + 0.05
    return sim.time_s[free], sim.acc_m_s2[0, free, 0]


def test_prewarped_modes_vibrate_at_their_exact_frequency():
    """Reference: a damped oscillator's exact free vibration, frequency f_d = f sqrt(1 -
    zeta^2) and decay rate zeta omega. A one-mode 15 m beam (f1 = 30 Hz, zeta 2 %) is
    excited by a force crossing it at 100 m/s, then vibrates freely, simulated at 8 x 100 Hz.
    Fitting a damped sine to the free vibration: plain Newmark is off by the trapezoidal
    rule's period error (about (omega dt)^2 / 12 = 0.7 % in frequency); pre-warped, within
    0.02 % in frequency and 1 % in decay rate."""
    span, m = 15.0, 8000.0
    ei = (30.0 * 2 * np.pi / (np.pi / span) ** 2) ** 2 * m
    bridge = beam_bridge(span, ei, m, 1, 0.02)
    dt = 1.0 / 800.0
    w = 2 * np.pi * 30.0

    def fitted(br):
        t, a = free_vibration(br, dt)
        from scipy.optimize import curve_fit

        def model(t, amp, f, rate, ph):
            return amp * np.exp(-rate * (t - t[0])) * np.cos(2 * np.pi * f * t + ph)

        p0 = [np.max(np.abs(a)), 30.0, 0.02 * w, 0.0]
        best = min((curve_fit(model, t, a, p0=p0[:3] + [ph])[0] for ph in np.linspace(0, 6, 7)),
                   key=lambda p: np.sum((model(t, *p) - a) ** 2))
        return best[1], best[2]

    f_d = 30.0 * np.sqrt(1 - 0.02**2)
    f_plain, _ = fitted(bridge)
    f_warp, rate = fitted(prewarped(bridge, dt))
    assert abs(f_plain / f_d - 1) > 0.004
    assert abs(f_warp / f_d - 1) < 2e-4
    assert rate == pytest.approx(0.02 * w, rel=0.01)
