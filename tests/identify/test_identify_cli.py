"""``fe-update identify`` end to end on a workbook this file writes from a known truck."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fe_update.cli import main
from fe_update.identify.synthetic import simulate_run_record
from fe_update.identify.vehicle_params import nominal_vehicle
from fe_update.model import load_model
from fe_update.vbi.bridge import fe_bridge
from fe_update.vbi.profile import measured_road
from fe_update.workbook import (
    FieldWorkbook,
    Profile,
    Record,
    Run,
    Sensor,
    TestInfo,
    Vehicle,
    write_workbook,
)

MODEL = "models/example_bridge.toml"
FS = 200.0
N_MODES = 6


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    """Example bridge (FE modes), a Model-1 truck 6 % heavier at the front than its weighing
    suggests, a surveyed bumpy profile, one midspan sensor with 5 % noise."""
    folder = tmp_path_factory.mktemp("identify_cli")
    bridge = fe_bridge(load_model(MODEL), N_MODES)
    nominal = nominal_vehicle(1, 4.0, 1.8, 60.0, 120.0)
    truth = dict(nominal, front_sprung_mass_kg=nominal["front_sprung_mass_kg"] * 1.06,
                 rear_sprung_mass_kg=nominal["rear_sprung_mass_kg"] * 0.96,
                 rear_suspension_N_m=nominal["rear_suspension_N_m"] * 1.2)
    chain = np.arange(-10.0, 35.0, 0.5)
    elev = 6.0 * np.sin(2 * np.pi * chain / 3.1) + 4.0 * np.sin(2 * np.pi * chain / 1.7)
    x = np.arange(-60.0, 84.0 + 0.025, 0.05)
    road = measured_road(Profile(chainage_m=chain, elevation_mm=elev), x)
    sensors = [Sensor("A1", 12.0, -1.2), Sensor("A2", 6.0, -1.2)]
    xy = np.array([[s.x_m, s.y_m] for s in sensors])
    t, acc = simulate_run_record(bridge, dict(type="model1", **truth), 60.0, -1.5, 1, xy, FS,
                                 0.05, np.random.default_rng(4), 0.5, road=road)
    amb_t = np.arange(400) / FS
    ambient = Record("ambient", amb_t, 1e-3 * np.random.default_rng(0).standard_normal((400, 2)),
                     ("A1", "A2"), FS)
    rec = Record("run_R1", t, acc, ("A1", "A2"), FS)
    wb = FieldWorkbook(
        path=str(folder / "field.xlsx"), test_info=TestInfo("example", "2026-01-01", FS),
        sensors=tuple(sensors), ambient=ambient,
        runs=(Run("R1", "T1", 60.0, -1.5, 1, "run_R1", 0.5, rec),),
        vehicles={"T1": Vehicle("T1", 2, 4.0, 1.8, 60.0, 120.0)},
        profile=Profile(chain, elev))
    write_workbook(folder / "field.xlsx", wb)
    return folder, truth


@pytest.mark.slow
def test_identify_cli_writes_report_and_json(case, capsys):
    """The thesis's method (``--method bootstrap``: its truck is 6 % off its weighing, which
    the default method takes as a constraint). Reference: the truck this file's generator
    simulated. Exit 0, the JSON has exactly the
    agreed layout, the sprung masses come back within 5 % and the rear suspension within 10 %;
    report.xlsx / report.html / plots exist (html self-contained: images inline). The generator's
    road is the linear interpolation of the survey, hence --profile-interpolation linear."""
    folder, truth = case
    out = folder / "out"
    code = main(["identify", str(folder / "field.xlsx"), "--model", MODEL, "--run", "R1",
                 "--method", "bootstrap", "--particles", "1000", "--seed", "3",
                 "--modes", str(N_MODES),
                 "--profile-interpolation", "linear",
                 "--json", str(folder / "id.json"), "--out", str(out)])
    assert code == 0
    doc = json.loads((folder / "id.json").read_text())
    assert set(doc) == {"run", "vehicle_model", "parameters"}
    assert doc["run"] == "R1" and doc["vehicle_model"] == 1
    par = doc["parameters"]
    assert set(par) == {"front_sprung_mass_kg", "front_suspension_N_m",
                        "front_suspension_damping_Ns_m", "rear_sprung_mass_kg",
                        "rear_suspension_N_m", "rear_suspension_damping_Ns_m"}
    for name in par:
        lo, hi = par[name]["ci95"]
        assert lo <= par[name]["mean"] <= hi and set(par[name]) == {"mean", "std", "ci95"}
    err = {n: par[n]["mean"] / truth[n] - 1 for n in par}
    print("CLI errors %:", {k: round(100 * v, 2) for k, v in err.items()})
    assert abs(err["front_sprung_mass_kg"]) < 0.05 and abs(err["rear_sprung_mass_kg"]) < 0.05
    assert abs(err["rear_suspension_N_m"]) < 0.10
    for name in ("report.xlsx", "report.html", "identification.json", "ess.png",
                 "axle_forces.png", "progressive_estimates.png", "acceleration_fit.png"):
        assert (out / name).is_file()
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 4 and "fixed at nominal" in html


def test_identify_cli_unknown_run_one_line(case, capsys):
    """Bad --run: exit 2, one line naming the run and the choices, nothing written."""
    folder, _ = case
    code = main(["identify", str(folder / "field.xlsx"), "--model", MODEL, "--run", "R9",
                 "--out", str(folder / "bad")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "R9" in err and "'R1'" in err and "Traceback" not in err
    assert not (folder / "bad").exists()


def test_identify_cli_bad_particles_one_line(case, capsys):
    """--particles 3 (below the declared minimum 10): exit 2 with one line naming the flag."""
    folder, _ = case
    code = main(["identify", str(folder / "field.xlsx"), "--model", MODEL, "--particles", "3",
                 "--out", str(folder / "bad2")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: --particles = 3") and err.count("\n") == 1


def _variant(folder, name, **run_changes):
    """The case's workbook with its run (and record data) changed, written as ``name``."""
    from dataclasses import replace

    from fe_update.workbook import read_workbook

    wb = read_workbook(folder / "field.xlsx")
    data = run_changes.pop("data", None)
    run = wb.runs[0]
    if data is not None:
        run = replace(run, record=replace(run.record, data=data))
    wb = replace(wb, path=str(folder / name), runs=(replace(run, **run_changes),))
    write_workbook(folder / name, wb)
    return folder / name, run


def test_identify_cli_dead_run_channel_one_line_naming_sheet_and_sensor(case, capsys):
    """A constant channel in a run's record (a dead sensor): exit 2 before any FE work, one
    line naming the workbook, the sheet, the run and the sensor (it was "tempered SMC: no
    particle has a finite likelihood", naming nothing)."""
    folder, _ = case
    from fe_update.workbook import read_workbook

    data = read_workbook(folder / "field.xlsx").runs[0].record.data.copy()
    data[:, 1] = 0.0
    path, _ = _variant(folder, "dead.xlsx", data=data)
    code = main(["identify", str(path), "--model", MODEL, "--out", str(folder / "dead")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert f"{path}: sheet 'run_R1' (run 'R1'): sensor 'A2' is constant" in err
    assert not (folder / "dead").exists()


def test_identify_cli_short_record_names_workbook_and_run(case, capsys):
    """A record that ends before the truck leaves (speed typed as 6 km/h): one line that
    names the workbook and the run (it named neither)."""
    folder, _ = case
    path, _ = _variant(folder, "slow.xlsx", speed_kmh=6.0)
    code = main(["identify", str(path), "--model", MODEL, "--out", str(folder / "slow"),
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert f"{path}: run 'R1' (sheet 'run_R1'): run record ends" in err
