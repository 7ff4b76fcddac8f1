"""Acceptance of the main job, ``python update_model.py``, on the shipped example workbooks.

Reference: the truth files that ``tools/make_example_data.py`` wrote beside the workbooks
(the "true" bridge is the model file with stated parameter changes; the "true" truck is a
Model-1 vehicle). Nothing here is compared with a number taken from the code under test.
"""

import json
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fe_update.cli.main_job import main
from fe_update.fe import modal_analysis
from fe_update.model import load_model, with_values

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "field_data" / "example_bridge.xlsx"
EXAMPLE_MODEL = ROOT / "models" / "example_bridge.toml"
TWO_SPAN = ROOT / "field_data" / "two_span_bridge.xlsx"
TWO_SPAN_MODEL = ROOT / "models" / "two_span_bridge.toml"

#: measured modes in the objective: with the four of the model file the three parameters are
#: correlated (a 0.1 % frequency error moves deck E by ~5 %); seven make deck and girder E
#: identifiable (see fe_update.updating.identifiability and the README)
MODES = 7

pytestmark = pytest.mark.slow


def _truth(book: Path) -> dict:
    return json.loads(book.with_suffix(".truth.json").read_text())


def _run(tmp_path: Path, name: str, book: Path, model: Path, *extra: str) -> Path:
    out = tmp_path / name
    code = main([str(book), "--model", str(model), "--out", str(out), "--jobs", "1",
                 "--no-progress", "--seed", "3", "--modes", str(MODES), *extra])
    assert code == 0
    return out


def _updated(out: Path, name: str) -> dict:
    return tomllib.loads((out / f"{name}.updated.toml").read_text())


def _relative_sensitivity(model, key: str, n_modes: int) -> float:
    """Largest relative sensitivity |(p/f) df/dp| of the first vertical modes to ``key``, by a
    central finite difference of the FE model at the truth (independent of the surrogates)."""
    from fe_update.model import get_value

    p = get_value(model, key)
    up = modal_analysis(with_values(model, {key: p * 1.05}), n_modes).frequencies_hz
    dn = modal_analysis(with_values(model, {key: p / 1.05}), n_modes).frequencies_hz
    mid = modal_analysis(model, n_modes).frequencies_hz
    return float(np.max(np.abs((up - dn) / mid / (np.log(1.05) * 2))))


def _check_against_truth(out: Path, name: str, truth: dict, tol_pct: float = 3.0):
    upd = _updated(out, name)
    params = pd.read_excel(out / "report.xlsx", sheet_name="parameters", engine="calamine")
    identifiable = params.loc[params["identifiable"], "key"].tolist()
    for key in identifiable:
        section, field = key.split(".")
        got = upd[section][field]
        want = truth["true_values"][key]
        assert abs(got / want - 1) * 100 < tol_pct, (key, got, want)
    freqs = pd.read_excel(out / "report.xlsx", sheet_name="frequencies", engine="calamine")
    assert np.all(np.abs(freqs["updated_Hz"] / freqs["measured_Hz"] - 1) * 100 < 0.5)
    return identifiable


@pytest.fixture(scope="module")
def modes_route(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("modes")
    return _run(tmp, "modes", EXAMPLE, EXAMPLE_MODEL, "--skip-identify")


def test_modes_route_recovers_the_true_bridge(modes_route):
    """Truth file: deck E -12 %, girder E +8 %, vertical bearings -40 %. Every parameter the
    report calls identifiable comes back within 3 %, the paired frequencies within 0.5 % of the
    measured ones, and the stiffness parameters the frequencies are most sensitive to (judged by
    an independent finite difference of the FE model at the truth) are among them."""
    truth = _truth(EXAMPLE)
    identifiable = _check_against_truth(modes_route, "example_bridge", truth)
    true_model = with_values(load_model(EXAMPLE_MODEL), truth["true_values"])
    for key in ("deck.E_Pa", "girder.E_Pa"):
        assert _relative_sensitivity(true_model, key, 6) > 0.1
        assert key in identifiable


def test_updated_table_records_the_change(modes_route):
    """The spec's [updated] table names the workbook and the frequency errors."""
    upd = _updated(modes_route, "example_bridge")["updated"]
    assert Path(upd["workbook"]).name == EXAMPLE.name
    assert set(upd["parameters"]) == set(_truth(EXAMPLE)["true_values"])
    assert max(abs(e) for e in upd["frequency_errors_pct"]) < 0.5


def test_same_seed_gives_identical_results(modes_route, tmp_path):
    """Reproducibility: a second run with the same seed writes the same calibrated values."""
    again = _run(tmp_path, "again", EXAMPLE, EXAMPLE_MODEL, "--skip-identify")
    a, b = _updated(modes_route, "example_bridge"), _updated(again, "example_bridge")
    for section in ("deck", "girder", "bearings"):
        assert a[section] == b[section]


def test_oma_route_recovers_the_true_bridge(tmp_path):
    """Same truth, with the measured modes identified from the 300 s ambient record (SSI-cov)
    instead of the modes sheet."""
    out = _run(tmp_path, "oma", EXAMPLE, EXAMPLE_MODEL, "--skip-identify", "--oma")
    identifiable = _check_against_truth(out, "example_bridge", _truth(EXAMPLE))
    assert {"deck.E_Pa", "girder.E_Pa"} <= set(identifiable)


def test_two_span_bridge_recovers_the_true_bridge(tmp_path):
    """Second case: the two-span continuous bridge (deck E -8 %, girder E +10 %)."""
    out = _run(tmp_path, "two_span", TWO_SPAN, TWO_SPAN_MODEL, "--skip-identify")
    identifiable = _check_against_truth(out, "two_span_bridge", _truth(TWO_SPAN))
    assert identifiable


def test_identification_runs_after_updating(tmp_path):
    """The whole job: updating, then the truck of every run. Reference: the truth file's true
    truck. The sprung masses and suspension stiffnesses come back within 5 % on every run
    (the dampers are reported with their wider intervals but not asserted here)."""
    out = _run(tmp_path, "all", EXAMPLE, EXAMPLE_MODEL, "--particles", "500")
    truth = _truth(EXAMPLE)["runs"]["truck"]
    summary = json.loads((out / "identification" / "summary.json").read_text())
    assert [r["run"] for r in summary["runs"]] == ["R1", "R2", "R3", "R4"]
    for run in summary["runs"]:
        assert (out / "identification" / run["run"] / "report.html").exists()
        for name in ("front_sprung_mass_kg", "rear_sprung_mass_kg", "front_suspension_N_m",
                     "rear_suspension_N_m"):
            got = run["parameters"][name]["mean"]
            assert abs(got / truth[name] - 1) < 0.05, (run["run"], name, got, truth[name])
