"""``fe-update update`` end to end on synthetic field data, and its bad-input handling."""

import tomllib

import numpy as np
import openpyxl
import pandas as pd
import pytest

from fe_update.cli import main
from fe_update.outputs import MARKER
from tests.updating.synthetic import TRUTH, coarse_model_file, synthetic_workbook


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    folder = tmp_path_factory.mktemp("update")
    model = coarse_model_file(folder)
    return folder, model, synthetic_workbook(folder, model)


@pytest.fixture(scope="module")
def run_ok(data):
    folder, model, wb = data
    out = folder / "out"
    rc = main(["update", str(wb), "--model", str(model), "--out", str(out), "--jobs", "1",
               "--no-progress", "--seed", "3"])
    return rc, out


def _one_line_error(capsys, rc, text):
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err
    assert text in err
    return err


@pytest.mark.slow
def test_end_to_end_recovers_truth_and_writes_consistent_outputs(run_ok):
    """Reference: the parameter values the synthetic workbook was generated with
    (tests/updating/synthetic.py TRUTH); each comes back within 1%."""
    rc, out = run_ok
    assert rc == 0
    updated = tomllib.loads((out / "example_bridge.updated.toml").read_text())
    got = {"deck.E_Pa": updated["deck"]["E_Pa"], "girder.E_Pa": updated["girder"]["E_Pa"],
           "bearings.vertical_N_m": updated["bearings"]["vertical_N_m"]}
    for key, true in TRUTH.items():
        assert got[key] == pytest.approx(true, rel=1e-2), key
        assert updated["updated"]["parameters"][key]["updated"] == got[key]
    freqs = pd.read_excel(out / "report.xlsx", sheet_name="frequencies", engine="openpyxl")
    np.testing.assert_allclose(freqs["updated_Hz"], updated["updated"]["updated_hz"], rtol=1e-12)
    np.testing.assert_allclose(freqs["measured_Hz"], updated["updated"]["measured_hz"],
                               rtol=1e-12)
    assert np.max(np.abs(updated["updated"]["frequency_errors_pct"])) < 0.05
    for name in ("frequency_comparison", "mac_matrix", "ga_convergence", "response_surfaces",
                 "mode_shapes"):
        assert (out / "figures" / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".out")]


def _edit_model(folder, text_from, text_to, name="bad.toml"):
    src = (folder / "coarse_bridge.toml").read_text()
    assert text_from in src
    path = folder / name
    path.write_text(src.replace(text_from, text_to, 1))
    return path


def test_bounds_lower_not_below_upper(data, capsys, tmp_path):
    folder, _, wb = data
    bad = _edit_model(folder, "lower = 18000000000.0", "lower = 3.5e10")
    rc = main(["update", str(wb), "--model", str(bad), "--out", str(tmp_path / "o")])
    _one_line_error(capsys, rc, "'deck.E_Pa'")
    assert not (tmp_path / "o").exists()


def test_unknown_key(data, capsys, tmp_path):
    folder, _, wb = data
    bad = _edit_model(folder, 'key = "girder.E_Pa"', 'key = "girder.E_modulus"')
    rc = main(["update", str(wb), "--model", str(bad), "--out", str(tmp_path / "o")])
    _one_line_error(capsys, rc, "girder.E_modulus")


def test_non_numeric_key(data, capsys, tmp_path):
    folder, _, wb = data
    bad = _edit_model(folder, 'key = "girder.E_Pa"', 'key = "mesh.elements_per_span"')
    rc = main(["update", str(wb), "--model", str(bad), "--out", str(tmp_path / "o")])
    _one_line_error(capsys, rc, "mesh.elements_per_span")


def test_fewer_paired_modes_than_parameters(data, capsys, tmp_path):
    _, model, _ = data
    sub = tmp_path / "two"
    sub.mkdir()
    wb2 = synthetic_workbook(sub, model, n_modes=2)
    out = tmp_path / "o"
    out.mkdir()  # an earlier output folder
    (out / MARKER).write_text("")
    (out / "keep.txt").write_text("previous report")
    rc = main(["update", str(wb2), "--model", str(model), "--out", str(out), "--jobs", "1",
               "--no-progress"])
    _one_line_error(capsys, rc, "only 2 measured mode")
    assert (out / "keep.txt").read_text() == "previous report"  # failed run replaced nothing
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".o")] == []


def test_no_modal_data(data, capsys, tmp_path):
    _, model, wb = data
    book = openpyxl.load_workbook(wb)
    del book["modes"]
    empty = tmp_path / "no_modes.xlsx"
    book.save(empty)
    rc = main(["update", str(empty), "--model", str(model), "--out", str(tmp_path / "o")])
    _one_line_error(capsys, rc, "ambient")


def test_bad_option(data, capsys, tmp_path):
    _, model, wb = data
    rc = main(["update", str(wb), "--model", str(model), "--modes", "0"])
    _one_line_error(capsys, rc, "--modes")


def test_ccc_axial_point_outside_physical_range(data, capsys, tmp_path):
    """ccc, rotatable: bearing axial point 2.6e9 - 1.682 * 2.4e9 N/m < 0 is refused by key."""
    folder, _, wb = data
    bad = _edit_model(folder, 'face = "ccf"', 'face = "ccc"', name="ccc.toml")
    rc = main(["update", str(wb), "--model", str(bad), "--out", str(tmp_path / "o"),
               "--jobs", "1", "--no-progress"])
    _one_line_error(capsys, rc, "'bearings.vertical_N_m'")
    assert not (tmp_path / "o").exists()


def test_run_update_function_reports_bad_model_path(capsys, tmp_path):
    """``run_update`` (``fe-update update`` as a function) returns 2 with one line for a
    missing model."""
    from fe_update.cli.update import run_update

    rc = run_update([str(tmp_path / "x.xlsx"), "--model", str(tmp_path / "missing.toml")])
    _one_line_error(capsys, rc, "missing.toml")
