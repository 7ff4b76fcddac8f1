"""Common random numbers across the cells of a DAF study, the standard errors of cells and
trends, and the streaming of a cell's samples in chunks."""

import numpy as np
import pytest

from fe_update.daf import cells as cells_module
from fe_update.daf.roads import cell_road, road_bank
from fe_update.daf.statistics import StreamingEnsemble, ensemble_statistics, trend_with_error
from fe_update.daf.studies import roughness_speed, run_cell
from fe_update.daf.study_file import parse_study
from tests.daf.trucks import MODEL1


def _study(samples=10, seed=0, pairing="common", speeds=(50.0, 80.0), klass="B"):
    return parse_study({
        "study": {"type": "roughness_speed", "samples": samples, "seed": seed,
                  "pairing": pairing},
        "bridge": {"span_m": 20.0, "EI_Nm2": 2.0e10, "mass_kg_m": 8.0e3, "modes": 3},
        "vehicle": MODEL1, "road": {"approach_m": 5.0, "band_cycles_m": [0.05, 1.5],
                                    "dx_m": 0.1, "class": klass},
        "solver": {"f_cap_hz": 30.0},
        "grid": {"speeds_kmh": list(speeds), "classes": [klass]},
    })


def test_every_cell_sees_the_same_road_samples():
    """Reference: the definition of common random numbers: the road under a 15 m and a 30 m
    bridge's cells is the same function of chainage on their common window, and a class C
    cell's road is exactly 4x the class A one (amplitude sqrt(Gd), Gd x 16)."""
    study = _study()
    bank = road_bank(study.road, np.random.SeedSequence(5), 30.0, 4.27)
    short = cell_road(bank, study.road, 15.0, [15.0], 4.27, range(3, 9))
    long_ = cell_road(bank, study.road.model_copy(update={"class_": "D"}), 30.0, [30.0], 4.27,
                      range(3, 9))
    i0 = round((short.x_m[0] - long_.x_m[0]) / 0.1)
    window = long_.elevation_m[:, :, i0 : i0 + short.x_m.size]
    assert np.array_equal(short.x_m, long_.x_m[i0 : i0 + short.x_m.size])
    np.testing.assert_allclose(window, 4.0 * short.elevation_m, rtol=1e-12, atol=1e-15)
    again = cell_road(bank, study.road, 15.0, [15.0], 4.27, range(5, 7))
    assert np.array_equal(again.elevation_m, short.elevation_m[2:4])


def test_trend_standard_error_matches_replications():
    """Reference: replication. 4000 synthetic studies of 40 paired samples (a common road
    factor and a small cell-specific part): the reported delta-method standard error of the
    trend, averaged, equals the spread of the trend over the replications within 5 %, for
    paired and for independent samples; pairing shrinks it more than 5x here."""
    rng = np.random.default_rng(1)
    n, reps = 40, 4000
    road = rng.normal(0.0, 0.08, (reps, n))
    a = 1.10 + road + rng.normal(0.0, 0.01, (reps, n))
    b = 1.20 + 1.2 * road + rng.normal(0.0, 0.01, (reps, n))
    b_ind = 1.20 + 1.2 * rng.normal(0.0, 0.08, (reps, n)) + rng.normal(0.0, 0.01, (reps, n))
    for bb, is_paired in ((b, True), (b_ind, False)):
        out = np.array([trend_with_error(np.column_stack([a[r], bb[r]]), [0.0, 1.0], 0.0, 1.0,
                                         is_paired) for r in range(reps)])
        assert out[:, 1].mean() == pytest.approx(out[:, 0].std(ddof=1), rel=0.05)
        if is_paired:
            paired_sd = out[:, 0].std()
        else:
            assert out[:, 0].std() > 5 * paired_sd


def test_streaming_ensemble_equals_the_batch_statistics():
    """Reference: :func:`ensemble_statistics` on all samples at once (shifted two-pass);
    chunks of 1, 3 and 7 samples give the same mean and std to 1e-12."""
    rng = np.random.default_rng(2)
    x = 3.0 + rng.normal(size=(23, 50, 2))
    ref = ensemble_statistics(x, np.arange(50.0), ["a", "b"])
    for chunk in (1, 3, 7):
        s = StreamingEnsemble(np.arange(50.0), ["a", "b"])
        for i in range(0, 23, chunk):
            s.add(x[i : i + chunk])
        out = s.result()
        np.testing.assert_allclose(out.mean, ref.mean, rtol=1e-12)
        np.testing.assert_allclose(out.std, ref.std, rtol=1e-12)
        assert out.n_samples == 23


def test_cell_streamed_in_chunks_equals_one_batch(monkeypatch):
    """Reference: the same cell in one VBI batch. With a memory budget that forces chunks
    of a few samples the per-sample DAFs agree to 1e-12 (the batch axis does not mix
    samples) and the mean and std histories to 1e-9 of their scale."""
    study = _study(samples=9)
    one = run_cell(study, np.random.default_rng(4), speed_kmh=60.0, keep_response=True)
    monkeypatch.setattr(cells_module, "MEMORY_BUDGET_BYTES", 2.0e6)
    many = run_cell(study, np.random.default_rng(4), speed_kmh=60.0, keep_response=True)
    np.testing.assert_allclose(many.daf.samples, one.daf.samples, rtol=1e-12)
    h1, h2 = one.histories["disp_m"], many.histories["disp_m"]
    scale = np.abs(h1.mean).max()
    np.testing.assert_allclose(h2.mean, h1.mean, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(h2.std, h1.std, rtol=0, atol=1e-9 * scale)


def test_paired_cells_give_a_tighter_speed_trend():
    """Property of common random numbers: the same two-speed study with paired samples
    reports a smaller trend standard error than with independent samples (measured 0.71x
    for 50 -> 80 km/h: the same road excites the truck differently at the two speeds), and
    the cells' own standard errors are std / sqrt(samples)."""
    p = roughness_speed(_study(samples=12, pairing="common"))
    q = roughness_speed(_study(samples=12, pairing="independent"))
    assert p.trends.se_pct.iloc[0] < 0.8 * q.trends.se_pct.iloc[0]
    np.testing.assert_allclose(p.table.daf_se, p.table.daf_std / np.sqrt(12), rtol=1e-12)
