"""``fe-update oma`` end to end on a small workbook written from a known modal model."""

import json

import numpy as np
import pytest

from fe_update.cli import main
from fe_update.oma import simulate_ambient
from fe_update.workbook import FieldWorkbook, Record, Sensor, TestInfo, write_workbook
from tests.oma._systems import deck_shapes, rel_error

TRUE_F = np.array([4.0, 9.0, 13.0])
TRUE_ZETA = np.array([0.02, 0.02, 0.02])


def _true_shapes():
    s = deck_shapes()
    return np.array([s["bending 1"], s["torsion 1"], s["bending 2"]])


@pytest.fixture(scope="module")
def workbook(tmp_path_factory):
    phi = _true_shapes()
    fs = 50.0
    t, acc = simulate_ambient(TRUE_F, TRUE_ZETA, phi, 240.0, fs, np.random.default_rng(4))
    x = np.linspace(0.1, 0.9, 4) * 20.0
    sensors = tuple(Sensor(sensor_id=f"G{g}-{i + 1}", x_m=float(xi), y_m=float(y))
                    for g, y in ((1, -1.5), (2, 1.5)) for i, xi in enumerate(x))
    ids = tuple(s.sensor_id for s in sensors)
    wb = FieldWorkbook(path="", test_info=TestInfo(bridge="test", date="2024-01-01",
                                                   sampling_rate_hz=fs),
                       sensors=sensors,
                       ambient=Record(sheet="ambient", time_s=t, data=acc, sensor_ids=ids,
                                      sampling_rate_hz=fs))
    path = tmp_path_factory.mktemp("wb") / "small.xlsx"
    write_workbook(path, wb)
    return path, ids


def test_cli_json_matches_truth(workbook, tmp_path, capsys):
    """Reference: the three modes the workbook's ambient record was simulated from."""
    path, ids = workbook
    out = tmp_path / "modes.json"
    plots = tmp_path / "plots"
    assert main(["oma", str(path), "--json", str(out), "--plots", str(plots)]) == 0
    printed = capsys.readouterr().out
    assert "3 modes identified" in printed
    data = json.loads(out.read_text())
    assert data["sensor_ids"] == list(ids)
    assert np.all(rel_error(data["frequencies_hz"], TRUE_F) < 0.005)
    assert np.all(rel_error(data["damping_ratios"], TRUE_ZETA) < 0.30)
    shapes = np.array(data["shapes"])
    truth = _true_shapes()
    mac = (np.sum(shapes * truth, 1) ** 2) / (np.sum(shapes**2, 1) * np.sum(truth**2, 1))
    assert np.all(mac > 0.95)
    pngs = sorted(p.name for p in plots.glob("*.png"))
    assert pngs == ["singular_values.png", "stabilisation.png"]
    assert all((plots / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in pngs)
    assert not any(p.name.startswith(".fe-update-oma.") for p in tmp_path.iterdir())


def test_cli_modes_limit(workbook, tmp_path, capsys):
    """Reference: the two lowest simulated modes (4.0, 9.0 Hz) with --modes 2."""
    path, _ = workbook
    out = tmp_path / "two.json"
    assert main(["oma", str(path), "--modes", "2", "--json", str(out)]) == 0
    assert np.all(rel_error(json.loads(out.read_text())["frequencies_hz"], TRUE_F[:2]) < 0.005)


def test_cli_bad_input_one_line_nothing_written(workbook, tmp_path, capsys):
    """Reference: the CLI contract - exit 2, one 'error:' line, no output files."""
    path, _ = workbook
    out = tmp_path / "x.json"
    assert main(["oma", str(path), "--modes", "0", "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --modes")
    assert not out.exists()
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    below_a_file = blocker / "deeper" / "x.json"
    assert main(["oma", str(path), "--json", str(below_a_file)]) == 2
    assert "is a file" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [blocker]
