"""``fe-update modal``: table, JSON, sensor shapes, and one-line errors with exit code 2."""

import json
from pathlib import Path

import numpy as np
import openpyxl
import pytest

from fe_update.cli import main
from fe_update.fe.peers.opensees import opensees_modes
from fe_update.model import load_model

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "example_bridge.toml"


def _sensor_workbook(path: Path, rows) -> Path:
    wb = openpyxl.Workbook()
    sheet = wb.active
    sheet.title = "sensors"
    sheet.append(["sensor_id", "x_m", "y_m", "direction"])
    for row in rows:
        sheet.append([*row, "Z"])
    wb.save(path)
    return path


def _one_error_line(capsys, pattern: str) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert err.startswith("error: ")
    assert pattern in err
    return err


def test_modal_json_frequencies_match_opensees(tmp_path, capsys):
    """The printed/JSON frequencies of the example bridge agree with OpenSeesPy within 1 %,
    and sensors on deck nodes (x = 12 m, y = ±1.2 m, mid-span) give mirrored ordinates in the
    first (symmetric) mode and opposite ones in the first torsion mode."""
    book = _sensor_workbook(tmp_path / "field.xlsx",
                            [("A1", 12.0, -1.2), ("A2", 12.0, 1.2), ("A3", 6.0, 0.0)])
    out = tmp_path / "out" / "modes.json"
    code = main(["modal", str(EXAMPLE), "--modes", "4", "--sensors", str(book),
                 "--json", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "vertical bending 1" in printed and "torsion 1" in printed
    data = json.loads(out.read_text())
    assert data["sensor_ids"] == ["A1", "A2", "A3"]
    peer = opensees_modes(load_model(EXAMPLE), n_modes=4)
    np.testing.assert_allclose(data["frequencies_hz"], peer.frequencies_hz, rtol=0.01)
    shapes = np.array(data["shapes"])
    assert shapes.shape == (4, 3) and data["shapes_unit"] == "m/sqrt(kg), mass-normalised"
    i_bend = data["descriptions"].index("vertical bending 1")
    i_tors = data["descriptions"].index("torsion 1")
    assert shapes[i_bend, 0] == pytest.approx(shapes[i_bend, 1], rel=1e-6)
    assert shapes[i_tors, 0] == pytest.approx(-shapes[i_tors, 1], rel=1e-6)
    assert not list(out.parent.glob(".*.tmp"))


def test_modal_without_sensors_json(tmp_path, capsys):
    out = tmp_path / "m.json"
    assert main(["modal", str(EXAMPLE), "--modes", "3", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["sensor_ids"] == [] and "shapes" not in data
    assert len(data["frequencies_hz"]) == 3


def test_sensor_off_deck_exit_2(tmp_path, capsys):
    book = _sensor_workbook(tmp_path / "bad.xlsx", [("A1", 12.0, 0.0), ("A2", 30.0, 0.0)])
    out = tmp_path / "m.json"
    assert main(["modal", str(EXAMPLE), "--sensors", str(book), "--json", str(out)]) == 2
    _one_error_line(capsys, "sheet 'sensors', sensor 'A2': (x_m, y_m) = (30, 0) is off the deck")
    assert not out.exists()


def test_mechanism_exit_2(tmp_path, capsys):
    text = EXAMPLE.read_text().replace("longitudinal_N_m = 2.0e7", "longitudinal_N_m = 0.0")
    bad = tmp_path / "free.toml"
    bad.write_text(text)
    assert main(["modal", str(bad), "--modes", "4"]) == 2
    _one_error_line(capsys, "the model is a mechanism")


def test_bad_modes_and_missing_file_exit_2(tmp_path, capsys):
    assert main(["modal", str(EXAMPLE), "--modes", "0"]) == 2
    _one_error_line(capsys, "--modes: 0")
    assert main(["modal", str(tmp_path / "nope.toml")]) == 2
    _one_error_line(capsys, "model file not found")
