"""A workbook that does not fit the bridge model, or an ambient record OMA cannot analyse
(issue 13): one line naming the workbook, the sheet and the sensor or run, before any work."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fe_update.cli import main
from fe_update.oma import simulate_ambient
from fe_update.workbook import (
    FieldWorkbook,
    MeasuredModes,
    Record,
    Run,
    Sensor,
    TestInfo,
    Vehicle,
    write_workbook,
)
from tests.hostile._proc import one_error_line

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "models" / "example_bridge.toml"  # 24 m x 9 m deck
FS = 50.0


def _sensors(off: tuple[float, float] | None = None) -> tuple[Sensor, ...]:
    xy = [(6.0, -1.5), (12.0, 1.5), (18.0, -1.5)]
    if off is not None:
        xy[1] = off
    return tuple(Sensor(sensor_id=f"S{i + 1}", x_m=x, y_m=y) for i, (x, y) in enumerate(xy))


def _ambient(data=None) -> Record:
    phi = np.array([[0.7, 1.0, 0.7], [1.0, -0.2, -1.0]])
    t, acc = simulate_ambient(np.array([3.4, 4.2]), np.array([0.02, 0.02]), phi, 60.0, FS,
                              np.random.default_rng(1))
    return Record(sheet="ambient", time_s=t, data=acc if data is None else data(acc),
                  sensor_ids=("S1", "S2", "S3"), sampling_rate_hz=FS)


def _workbook(tmp_path, sensors=None, ambient=None, modes=False, lane=1.0) -> Path:
    sensors = sensors or _sensors()
    ids = tuple(s.sensor_id for s in sensors)
    amb = ambient or _ambient()
    kw = {}
    if modes:
        kw["modes"] = MeasuredModes(np.array([3.37, 4.16]), np.array([0.02, 0.02]),
                                    np.array([[0.7, 1.0, 0.7], [1.0, -0.2, -1.0]]), ids, (1, 2))
    run = Run(run_id="R1", vehicle_id="T1", speed_kmh=40.0, lane_y_m=lane, direction=1,
              record_sheet="run_R1", entry_time_s=1.0,
              record=Record(sheet="run_R1", time_s=amb.time_s[:500], data=amb.data[:500],
                            sensor_ids=ids, sampling_rate_hz=FS))
    wb = FieldWorkbook(path="", test_info=TestInfo(bridge="b", date="2024-01-01",
                                                   sampling_rate_hz=FS),
                       sensors=sensors, ambient=amb, runs=(run,),
                       vehicles={"T1": Vehicle("T1", 2, 4.0, 2.0, 60.0, 110.0)}, **kw)
    path = tmp_path / "in" / "wb.xlsx"
    path.parent.mkdir(exist_ok=True)
    write_workbook(path, wb)
    return path



@pytest.mark.parametrize("command", ["update", "oma", "modal", "identify"])
def test_a_sensor_100_m_off_the_deck_names_workbook_sheet_and_sensor(command, tmp_path,
                                                                       capsys):
    wb = _workbook(tmp_path, sensors=_sensors(off=(124.0, 0.0)), modes=True)
    out = tmp_path / "out"
    argv = {"update": ["update", str(wb), "--model", str(MODEL), "--out", str(out)],
            "oma": ["oma", str(wb), "--model", str(MODEL), "--json", str(out / "m.json")],
            "modal": ["modal", str(MODEL), "--sensors", str(wb)],
            "identify": ["identify", str(wb), "--model", str(MODEL), "--out", str(out)]}
    assert main(argv[command]) == 2
    line = one_error_line(capsys)
    assert f"{wb}: sheet 'sensors', sensor 'S2'" in line, line
    assert "(124, 0)" in line and "off the deck" in line and "0 <= x <= 24 m" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


def test_a_lane_off_the_deck_names_the_run(tmp_path, capsys):
    wb = _workbook(tmp_path, lane=100.0)
    assert main(["identify", str(wb), "--model", str(MODEL), "--out", str(tmp_path / "o")]) == 2
    line = one_error_line(capsys)
    assert f"{wb}: sheet 'runs', run 'R1': lane_y_m = 100" in line and "off the deck" in line


@pytest.mark.parametrize("name, edit, words", [
    ("all_zero", lambda a: np.zeros_like(a), ["sensor 'S1'", "constant"]),
    ("dead_channel", lambda a: a * np.array([1.0, 0.0, 1.0]), ["sensor 'S2'", "constant"]),
    ("one_spike", lambda a: np.where(np.arange(a.shape[0])[:, None] == 700, 1.0, 0.0)
     * np.ones((1, 3)), ["sensor 'S1'", "one spike"]),
    ("in_g_times_1e9", lambda a: a * 1e9, ["RMS", "wrong units"]),
])
def test_an_ambient_record_oma_cannot_analyse(name, edit, words, tmp_path, capsys):
    """Reference: pyOMA2 fails on these with LinAlgError or returns nothing."""
    wb = _workbook(tmp_path, ambient=_ambient(edit))
    assert main(["oma", str(wb), "--json", str(tmp_path / "m.json")]) == 2
    line = one_error_line(capsys)
    assert line.startswith(f"error: {wb}: sheet 'ambient': ")
    assert all(w in line for w in words), line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]
    # the updating's OMA route refuses it the same way, before the FE runs
    assert main(["update", str(wb), "--model", str(MODEL), "--oma",
                 "--out", str(tmp_path / "out")]) == 2
    assert f"{wb}: sheet 'ambient'" in one_error_line(capsys)


def test_the_good_record_is_analysed(tmp_path, capsys):
    """The same small record, unedited: OMA finds the two simulated modes (3.4, 4.2 Hz)."""
    wb = _workbook(tmp_path)
    assert main(["oma", str(wb), "--json", str(tmp_path / "m.json")]) == 0
    import json

    f = json.loads((tmp_path / "m.json").read_text())["frequencies_hz"]
    assert len(f) == 2 and np.allclose(f, [3.4, 4.2], rtol=0.02)


def test_an_ssi_that_cannot_fit_is_refused_with_its_estimate(tmp_path, capsys):
    wb = _workbook(tmp_path)
    assert main(["oma", str(wb), "--max-memory-gb", "0.001"]) == 2
    line = one_error_line(capsys)
    assert "SSI-cov of" in line and "needs about" in line and "--max-memory-gb" in line




def test_a_dead_run_channel_fails_that_run_only_and_names_the_sensor():
    """A constant channel in one truck run's record (a dead sensor): the main job's unit of
    work for that run (``workbook_runs._identify_run``, one per run) returns a failure whose
    reason names the workbook, the sheet, the run and the sensor, found before any FE work
    (the bridge is not even looked at); the job then writes the calibration and the other
    runs (issue 11 item 7). Before, the run failed after its sampling with "tempered SMC: no
    particle has a finite likelihood", naming nothing."""
    from dataclasses import replace

    from fe_update.identify import workbook_runs
    from fe_update.identify.options import IdentifyOptions
    from fe_update.workbook import read_workbook

    wb = read_workbook(ROOT / "field_data" / "example_bridge.xlsx")
    bad = wb.runs[1]
    data = bad.record.data.copy()
    data[:, 3] = 0.0
    bad = replace(bad, record=replace(bad.record, data=data))
    wb = replace(wb, runs=(wb.runs[0], bad, *wb.runs[2:]))
    no_bridge = object()  # any FE work would fail on it
    out = workbook_runs._identify_run((wb, no_bridge, IdentifyOptions(), None), (bad.run_id, 0))
    assert isinstance(out, workbook_runs.RunFailure) and out.run_id == bad.run_id
    assert out.reason.startswith(f"{wb.path}: sheet '{bad.record.sheet}' (run "
                                 f"'{bad.run_id}'): sensor '{bad.record.sensor_ids[3]}' is "
                                 "constant (no signal)")
