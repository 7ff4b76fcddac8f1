"""DAF on the engineer's own bridge: FE modes of a model file, one channel per girder."""

import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.linalg as sla
import tomli_w

from fe_update.daf.cells import run_cell
from fe_update.daf.fe_bridge import fe_cell_bridge
from fe_update.daf.grid import study_context
from fe_update.daf.studies import run_study
from fe_update.daf.study_file import parse_study
from fe_update.fe import build_bridge
from fe_update.model import load_model
from tests.vbi.trucks import CORNERS, model3_keys

ROOT = Path(__file__).resolve().parents[2]
TRUCK = {"type": "moving_force", "axle_loads_N": [1.0e5, 1.5e5], "axle_spacings_m": [4.0],
         "track_width_m": 1.8}
#: a left/right symmetric Model-3 (the default corners with the front-left suspension)
CORNERS_SYMMETRIC = {**CORNERS, "front_right": CORNERS["front_left"],
                     "rear_right": CORNERS["rear_left"]}
M3 = {"type": "model3", "speed_kmh": 60.0, **model3_keys(CORNERS_SYMMETRIC)}


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    """The example bridge on a coarse mesh (12 elements per span), as a model file."""
    folder = tmp_path_factory.mktemp("fe_daf")
    data = tomllib.loads((ROOT / "models" / "example_bridge.toml").read_text())
    data["mesh"]["elements_per_span"] = 12
    (folder / "coarse.toml").write_text(tomli_w.dumps(data))
    return folder


def _study(kind="response_statistics", response="deflection", vehicle=None, modes=12,
           road=None, grid=None, samples=2):
    return parse_study({
        "study": {"type": kind, "samples": samples, "seed": 4, "response": response},
        "bridge": {"type": "fe", "model": "coarse.toml", "modes": modes},
        "vehicle": vehicle or {**TRUCK, "speed_kmh": 2.0},
        "road": road or {"profile": "smooth", "approach_m": 0.0},
        "grid": grid or {}})


@pytest.mark.parametrize("response", ["deflection", "moment"])
def test_crawling_truck_has_daf_one_on_every_girder(model_dir, response):
    """Reference: the quasi-static limit (Fryba 1972: the DAF of a linear bridge tends to 1
    as the speed parameter alpha -> 0): two axles at 2 km/h on a smooth road, deflection
    above and composite moment of each of the 4 girders: DAF within 0.3 % of 1 (measured
    1.0004-1.0007)."""
    study = _study(response=response)
    cb = fe_cell_bridge(study_context(study, model_dir).fe, study)
    cell = run_cell(study, None, cell_bridge=cb)
    assert len(cell.channel_daf) == 4
    for d in cell.channel_daf.values():
        assert d.mean == pytest.approx(1.0, abs=3e-3)


def test_girder_static_influence_converges_to_the_static_fe_solve(model_dir):
    """Reference: a static solve of the full FE model, K u = f, for a unit load at
    (12, 0.6) m: the modal static deflection above each girder (the DAF's static crawl)
    within 2.5 % with 12 modes and 1 % with 30 (modal truncation; measured 1.9 % and
    below 1 %)."""
    bridge = build_bridge(load_model(model_dir / "coarse.toml"))
    N = bridge.vertical_interpolation(np.array([[12.0, 0.6]]))
    u = sla.spsolve(bridge.K.tocsc(), -np.asarray(N.todense()).ravel())
    errors = []
    for modes in (12, 30):
        study = _study(modes=modes)
        cb = fe_cell_bridge(study_context(study, model_dir).fe, study)
        exact = -(bridge.vertical_interpolation(cb.stations_xy) @ u)
        errors.append(np.max(np.abs(cb.influence(np.array([12.0]), 0.6)[0] / exact - 1)))
    assert errors[0] < 0.025 and errors[1] < 0.01 and errors[1] < errors[0]


def test_lanes_mirror_the_girders_and_model3_rolls_on_the_deck(model_dir):
    """Reference: symmetry of the bridge. On paired rough-road samples a centred Model-3
    truck loads the girders symmetrically (g1 = g4, g2 = g3 within 1e-6), lanes at -1.2 and
    +1.2 m mirror each other (g1 <-> g4), and an eccentric lane loads its girder more than
    the centred lane does."""
    study = _study(kind="lane_roughness", response="moment", vehicle=M3, samples=4,
                   road={"class": "B", "approach_m": 10.0, "band_cycles_m": [0.05, 2.0],
                         "dx_m": 0.1},
                   grid={"lanes_m": [-1.2, 0.0, 1.2]})
    res = run_study(study, base_dir=model_dir)
    t = res.table.set_index("lane_y_m")
    g = [f"daf_mean_g{i}" for i in range(1, 5)]
    centre = t.loc[0.0, g].to_numpy(float)
    np.testing.assert_allclose(centre, centre[::-1], rtol=1e-6)
    np.testing.assert_allclose(t.loc[-1.2, g].to_numpy(float), t.loc[1.2, g].to_numpy(float)[::-1],
                               rtol=1e-6)
    assert t.loc[1.2, "static_peak_Nm"] == pytest.approx(t.loc[-1.2, "static_peak_Nm"], rel=1e-6)
    assert t.loc[1.2, "static_peak_Nm"] > t.loc[0.0, "static_peak_Nm"]


def test_fe_study_through_the_command_passes_the_work_budget(model_dir):
    """``fe-update daf`` on an FE-bridge study (the budget reads the model file's spans,
    relative to the study): exits 0 and report.xlsx gives the quasi-static limit (Fryba 1972:
    DAF -> 1 as the speed parameter -> 0) on every girder within 0.3 %."""
    import pandas as pd

    from fe_update.cli import main

    study = model_dir / "crawl.toml"
    study.write_text(tomli_w.dumps({
        "study": {"type": "response_statistics", "samples": 2, "seed": 4},
        "bridge": {"type": "fe", "model": "coarse.toml", "modes": 12},
        "vehicle": {**TRUCK, "speed_kmh": 2.0},
        "road": {"profile": "smooth", "approach_m": 0.0}}))
    out = model_dir / "crawl_out"
    assert main(["daf", str(study), "--out", str(out), "--quiet"]) == 0
    table = pd.read_excel(out / "report.xlsx", sheet_name="results", engine="openpyxl")
    girders = [c for c in table.columns if c.startswith("daf_mean_")]
    assert len(girders) == 4
    np.testing.assert_allclose(table[girders].to_numpy(float), 1.0, atol=3e-3)


def test_report_page_gives_settings_in_words_and_peaks_with_their_unit(model_dir):
    """Reference: the study file's own values, converted by hand (150 kN -> "150.0"; 0.05 and
    2 cycles/m; a moment in kN·m, a deflection in mm). The page listed the vehicle as one
    Python ``key=value`` string, the band as a tuple and the peaks without a unit; the
    per-girder DAF is its own table beside the grid keys; a setting the grid replaces shows
    the grid's values, not the file's (which holds in no cell)."""
    from fe_update.report.daf import build_html

    truck = {**TRUCK, "speed_kmh": 2.0}
    for response, unit in (("moment", "kN·m"), ("deflection", "mm")):
        study = _study(kind="lane_roughness", response=response, vehicle=truck,
                       road={"profile": "smooth", "approach_m": 0.0,
                             "band_cycles_m": [0.05, 2.0]},
                       grid={"lanes_m": [0.0, 1.2]})
        page = build_html(run_study(study, base_dir=model_dir), {})
        assert f"<th>static peak ({unit})</th>" in page
        assert f"<th>dynamic peak mean ({unit})</th>" in page
        row = '<td class="text">{}</td><td class="text">{}</td>'
        assert row.format("vehicle axle loads (kN)", "100.0, 150.0") in page
        assert row.format("road band (cycles/m)", "0.05000 – 2.000") in page
        # the grid's lanes replace the vehicle's lane_y_m in every cell
        assert row.format("vehicle lane y (m)", "varied by the grid: 0, 1.2") in page
        assert "speed_kmh=" not in page and "(0.05, 2.0)" not in page
        assert "DAF per girder" in page and "<th>daf mean g4</th>" in page


def test_a_categorical_grid_is_drawn_as_cells_with_their_values():
    """Reference: the panel's own grid (3 classes x 4 speeds, values by hand). The
    roughness x speed figure interpolated contours between the class indices (A = 0, B = 1),
    where no road lies; it now draws one cell per class and speed, with its value."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import QuadMesh

    from fe_update.daf.result import ContourPanel
    from fe_update.report.daf import _figure_contour

    z = np.array([[1.1, 1.2, 1.3, 1.4], [1.5, 1.6, 1.7, 1.8], [1.9, 2.0, 2.1, 2.2]])
    panel = ContourPanel("c", "t", "speed (km/h)", "class", [40.0, 60.0, 80.0, 100.0],
                         [0, 1, 2], z, y_categories=("A", "B", "C"))
    fig = _figure_contour(panel)
    ax = fig.axes[0]
    mesh = next(c for c in ax.collections if isinstance(c, QuadMesh))
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(3, 4), z)
    assert [t.get_text() for t in ax.get_yticklabels()] == ["A", "B", "C"]
    assert sorted(t.get_text() for t in ax.texts) == sorted(f"{v:.3f}" for v in z.ravel())
    assert not any(type(c).__name__ == "QuadContourSet" for c in ax.collections)
    plt.close(fig)
