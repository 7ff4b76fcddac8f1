"""Physics-based trends through the DAF pipeline (Model-1 on a 25 m beam)."""

import numpy as np
import pytest

from fe_update.daf.statistics import EnsembleStatistics
from fe_update.daf.studies import run_cell
from fe_update.daf.study_file import parse_study
from tests.daf.trucks import MODEL1


def _study(road, samples=8):
    return parse_study({
        "study": {"type": "response_statistics", "samples": samples, "seed": 5},
        "bridge": {"span_m": 25.0, "EI_Nm2": 3.5e10, "mass_kg_m": 1.0e4, "modes": 4},
        "vehicle": MODEL1, "road": {"approach_m": 10.0, "band_cycles_m": [0.05, 1.5],
                                    "dx_m": 0.1, **road},
        "solver": {"f_cap_hz": 30.0},
    })


def test_response_std_scales_with_roughness_amplitude():
    """Linear superposition: with the same random phases (same seed) an ISO 8608 class C
    profile is 4x class A (Gd ratio 4^2 = 16), so the std history of the midspan deflection is
    exactly 4x (to rounding), and the mean equals the smooth-road response plus 4x the
    class-A mean deviation."""
    st = {}
    for cls in ("A", "C"):
        h = run_cell(_study({"class": cls}), np.random.default_rng(11),
                     keep_response=True).histories["disp_m"]
        st[cls] = EnsembleStatistics(h.time_s, h.mean[:, 1:2], h.std[:, 1:2], ("L/2",),
                                     h.n_samples, h.ddof)
    smooth = run_cell(_study({"profile": "smooth"}), np.random.default_rng(11),
                      keep_response=True).histories["disp_m"]
    scale = st["A"].std.max()
    assert np.allclose(st["C"].std, 4.0 * st["A"].std, rtol=0, atol=1e-9 * scale)
    base = smooth.mean[:, 1:2]
    assert np.allclose(st["C"].mean - base, 4.0 * (st["A"].mean - base), rtol=0,
                       atol=1e-9 * scale)


@pytest.mark.slow
def test_approach_settlement_raises_the_response():
    """Seed (ch. 6): a 40 mm approach settlement raises the bridge response (Model-3: about
    +17 %). Same road samples with 0, 20, 40 mm: the mean peak midspan deflection rises
    monotonically, and the 40 mm increase lies between 0 and 2 x the seed's 17 % (measured
    here: about +17 % for Model-1 at 60 km/h with a 10 m cosine dip on class A; the band
    allows for the dip shape and vehicle model, which the seed summary does not give)."""
    peaks = []
    for depth in (0.0, 0.02, 0.04):
        cell = run_cell(_study({"class": "A", "settlement_depth_m": depth,
                                "settlement_length_m": 10.0}), np.random.default_rng(3),
                        settlement_m=depth)
        peaks.append(cell.dynamic_peak_mean)
    assert peaks[0] < peaks[1] < peaks[2]
    increase = 100.0 * (peaks[2] - peaks[0]) / peaks[0]
    assert 0.0 < increase < 34.0


@pytest.mark.slow
def test_parallel_cells_reproduce_serial_numbers():
    """jobs = 2 (joblib workers) gives bit-identical DAF statistics to jobs = 1: every cell
    keeps its own child generator spawned in grid order."""
    from fe_update.daf.studies import span_speed

    tables = []
    for jobs in (1, 2):
        st = parse_study({
            "study": {"type": "span_speed", "samples": 6, "seed": 9, "jobs": jobs},
            "bridge": {"span_m": 25.0, "EI_Nm2": 3.5e10, "mass_kg_m": 1.0e4, "modes": 3},
            "vehicle": MODEL1, "road": {"approach_m": 5.0, "band_cycles_m": [0.05, 1.5],
                                        "dx_m": 0.1},
            "grid": {"spans_m": [15.0, 30.0], "speeds_kmh": [50.0, 90.0]},
        })
        tables.append(span_speed(st).table)
    for col in ("daf_mean", "daf_std", "daf_p95"):
        assert np.array_equal(tables[0][col].to_numpy(), tables[1][col].to_numpy())
