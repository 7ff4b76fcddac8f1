"""DAF of a moving constant force on a simply supported beam through the DAF pipeline vs
Fryba's closed-form series (independent implementation below)."""

import numpy as np
import pytest

from fe_update.daf.static import modal_point_influence
from fe_update.daf.studies import make_bridge, run_cell
from fe_update.daf.study_file import parse_study
from fe_update.vbi import beam_bridge

L, EI, M = 25.0, 3.5e10, 1.0e4
P = 1.5e5


def fryba_midspan(t, v, n_terms=60):
    """Fryba (1972, Vibration of Solids and Structures under Moving Loads, eq. 1.28), undamped
    SS beam under a constant force P at speed v, 0 <= t <= L/v:
    w(x,t) = 2 P L^3/(pi^4 EI) sum_k sin(k pi x/L) [sin(k w t) - (alpha/k) sin(w_k t)]
             / (k^2 (k^2 - alpha^2)),  w = pi v/L, w_k = k^2 w_1, alpha = w/w_1."""
    w1 = (np.pi / L) ** 2 * np.sqrt(EI / M)
    om = np.pi * v / L
    alpha = om / w1
    k = np.arange(1, n_terms + 1)[:, None]
    terms = (np.sin(k * np.pi / 2) * (np.sin(k * om * t) - alpha / k * np.sin(k**2 * w1 * t))
             / (k**2 * (k**2 - alpha**2)))
    return 2 * P * L**3 / (np.pi**4 * EI) * terms.sum(axis=0)


def _study(speed_kmh, static="closed_form"):
    return parse_study({
        "study": {"type": "response_statistics", "samples": 4, "seed": 3, "static": static},
        "bridge": {"span_m": L, "EI_Nm2": EI, "mass_kg_m": M, "modes": 12,
                   "damping_ratio": 0.0},
        "vehicle": {"type": "moving_force", "axle_loads_N": [P], "speed_kmh": speed_kmh},
        "road": {"profile": "smooth", "approach_m": 0.0},
        "solver": {"dt_s": 2e-4},
    })


@pytest.mark.parametrize("speed_kmh", [60.0, 120.0, 200.0])
def test_moving_force_daf_matches_fryba(speed_kmh):
    """Smooth road: std over samples is 0 and the DAF equals max_t w_Fryba(L/2, t) /
    (P L^3 / 48 EI) within 0.5 % (12 modes, dt 0.2 ms)."""
    study = _study(speed_kmh)
    cell = run_cell(study, np.random.default_rng(0))
    v = speed_kmh / 3.6
    t = np.linspace(0.0, L / v, 40001)
    reference = fryba_midspan(t, v).max() / (P * L**3 / (48 * EI))
    assert cell.daf.std == 0.0
    assert cell.daf.mean == pytest.approx(reference, rel=5e-3)
    assert cell.daf.p95 == pytest.approx(reference, rel=5e-3)


def test_modal_static_equals_closed_form_midspan():
    """Static deflection by the bridge's own modes (30 sine modes) vs P L^3 / (48 EI):
    modal truncation of the deflection converges like k^-4, error < 1e-5."""
    bridge = beam_bridge(L, EI, M, 30, 0.0)
    infl = modal_point_influence(bridge, [[L / 2, 0.0]], "deflection")
    assert P * infl(np.array([L / 2]), 0.0)[0, 0] == pytest.approx(P * L**3 / (48 * EI),
                                                                   rel=1e-5)


def test_modal_static_daf_equals_closed_form_static_daf():
    """With the modal static reference the smooth-road moving-force DAF differs from the
    closed-form one only by modal truncation of the static deflection (< 0.1 % at 12 modes)."""
    a = run_cell(_study(120.0, "modal"), np.random.default_rng(0)).daf.mean
    b = run_cell(_study(120.0, "closed_form"), np.random.default_rng(0)).daf.mean
    assert a == pytest.approx(b, rel=1e-3)


def test_frequency_relation_scaling():
    """span_scaling 'frequency_relation': EI chosen so that f1 = 95.4 L^-0.933 (Cantieni);
    check the built bridge's exact first frequency at 15 m and 35 m against the relation."""
    study = parse_study({
        "study": {"type": "span_speed"},
        "bridge": {"span_m": 25.0, "EI_Nm2": EI, "mass_kg_m": M},
        "vehicle": {"type": "moving_force", "axle_loads_N": [P]},
        "grid": {"spans_m": [15.0, 35.0], "speeds_kmh": [60.0]},
    })
    for span in (15.0, 35.0):
        f1 = make_bridge(study.bridge, span).frequencies_hz[0]
        assert f1 == pytest.approx(95.4 * span**-0.933, rel=1e-12)


def fryba_series(t, x, v, n_terms, quantity):
    """Fryba's series (as above) at stations x (n_x,), times t (n_t,) -> (n_t, n_x); the
    moment is -EI w'' term by term: M = 2 P L / pi^2 sum_k sin(k pi x/L) [..] / (k^2 - a^2)."""
    w1 = (np.pi / L) ** 2 * np.sqrt(EI / M)
    om = np.pi * v / L
    alpha = om / w1
    k = np.arange(1, n_terms + 1)[:, None, None]
    time_part = (np.sin(k * om * t[None, :, None])
                 - alpha / k * np.sin(k**2 * w1 * t[None, :, None]))
    shape = np.sin(k * np.pi * x[None, None, :] / L)
    if quantity == "deflection":
        return (2 * P * L**3 / (np.pi**4 * EI) * time_part * shape
                / (k**2 * (k**2 - alpha**2))).sum(axis=0)
    return (2 * P * L / np.pi**2 * time_part * shape / (k**2 - alpha**2)).sum(axis=0)


def test_moment_daf_with_modal_static_matches_fryba_truncated():
    """Moment DAF (smooth road, 8 modes, modal static): Fryba's moment series truncated to the
    same 8 modes over its static limit (2 P L / pi^2) sum_{odd k <= 8} 1/k^2, within 0.5 %."""
    n = 8
    study = parse_study({
        "study": {"type": "response_statistics", "samples": 2, "response": "moment",
                  "static": "modal"},
        "bridge": {"span_m": L, "EI_Nm2": EI, "mass_kg_m": M, "modes": n, "damping_ratio": 0.0},
        "vehicle": {"type": "moving_force", "axle_loads_N": [P], "speed_kmh": 150.0},
        "road": {"profile": "smooth", "approach_m": 0.0},
        "solver": {"dt_s": 1e-4}})
    daf = run_cell(study, np.random.default_rng(0)).daf
    v = 150.0 / 3.6
    t = np.linspace(0.0, L / v, 20001)
    dyn = fryba_series(t, np.array([L / 2]), v, n, "moment").max()
    static = 2 * P * L / np.pi**2 * sum(1.0 / k**2 for k in range(1, n + 1, 2))
    assert daf.mean == pytest.approx(dyn / static, rel=5e-3)


def test_span_daf_is_maximum_over_stations_fryba():
    """daf_over = 'span' (21 interior stations): max over stations and time of Fryba's
    deflection at the same stations / P L^3 / (48 EI), within 0.5 %."""
    study = parse_study({
        "study": {"type": "response_statistics", "samples": 2, "daf_over": "span",
                  "span_stations": 21, "static": "closed_form"},
        "bridge": {"span_m": L, "EI_Nm2": EI, "mass_kg_m": M, "modes": 12,
                   "damping_ratio": 0.0},
        "vehicle": {"type": "moving_force", "axle_loads_N": [P], "speed_kmh": 200.0},
        "road": {"profile": "smooth", "approach_m": 0.0},
        "solver": {"dt_s": 2e-4}})
    daf = run_cell(study, np.random.default_rng(0)).daf
    v = 200.0 / 3.6
    x = np.linspace(0.0, L, 23)[1:-1]
    t = np.linspace(0.0, L / v, 20001)
    ref = fryba_series(t, x, v, 60, "deflection").max() / (P * L**3 / (48 * EI))
    assert daf.mean == pytest.approx(ref, rel=5e-3)
