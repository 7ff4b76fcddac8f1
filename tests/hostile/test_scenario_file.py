"""Hostile scenario, vehicle and study files (issue 13): each is refused with one line that
names the file and the key, exit code 2, before the work starts; nothing is written.
Includes the work budget of a passage and of a study, and never a non-finite success."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from fe_update.cli import main
from tests.hostile._proc import one_error_line

ROOT = Path(__file__).resolve().parents[2]
YANG_YAU = ROOT / "scenarios" / "yang_yau_sprung_mass.toml"
MODEL1 = ROOT / "scenarios" / "model1_example_bridge.toml"
STUDY = ROOT / "studies" / "response_statistics_model1.toml"


def _copy_inputs(tmp_path: Path) -> Path:
    """scenarios/, vehicles/ and models/ side by side (the shipped files use ../ paths)."""
    work = tmp_path / "in"
    for name in ("scenarios", "vehicles", "models"):
        shutil.copytree(ROOT / name, work / name)
    return work



#: (id, scenario, old text, new text, extra args, words of the one line)
SCENARIOS = [
    ("speed_inf", YANG_YAU, "speed_kmh = 100.0", "speed_kmh = inf", [],
     ["vehicle.speed_kmh", "finite"]),
    ("speed_huge", YANG_YAU, "speed_kmh = 100.0", "speed_kmh = 1e6", [], ["vehicle.speed_kmh"]),
    ("speed_crawl", YANG_YAU, "speed_kmh = 100.0", "speed_kmh = 1e-6", [],
     ["time steps", "needs about", "TiB", "--max-memory-gb"]),
    ("speed_bool", YANG_YAU, "speed_kmh = 100.0", "speed_kmh = true", [],
     ["vehicle.speed_kmh"]),
    ("dt_tiny", YANG_YAU, "[output]", "[solver]\ndt_s = 1e-9\n[output]", [],
     ["900,000,001 time steps", "needs about"]),
    ("free_vibration_huge", YANG_YAU, "stations_m = [12.5]",
     "stations_m = [12.5]\nfree_vibration_s = 1e9", [], ["output.free_vibration_s"]),
    ("approach_huge", YANG_YAU, 'profile = "smooth"', 'profile = "smooth"\napproach_m = 1e9',
     [], ["road.approach_m"]),
    ("dx_tiny", YANG_YAU, 'profile = "smooth"',
     'profile = "iso8608"\nclass = "A"\ndx_m = 1e-7', [], ["road grid", "needs about"]),
    ("band_above_nyquist", YANG_YAU, 'profile = "smooth"',
     'profile = "iso8608"\nclass = "A"\ndx_m = 0.5', [], ["road.band_cycles_m", "Nyquist"]),
    ("EI_inf", YANG_YAU, "EI_Nm2 = 8.323e9", "EI_Nm2 = inf", [], ["bridge.EI_Nm2", "finite"]),
    ("mass_vanishing", YANG_YAU, "mass_kg_m = 2303.0", "mass_kg_m = 1e-300", [],
     ["displacement_m", "NaN or infinite", "nothing was written"]),
    ("station_off", YANG_YAU, "stations_m = [12.5]", "stations_m = [125.0]", [],
     ["output.stations_m", "off the bridge"]),
    ("samples_cli", YANG_YAU, 'profile = "smooth"', 'profile = "iso8608"\nclass = "A"',
     ["--samples", "1000000000"], ["--samples"]),
    ("vehicle_number", YANG_YAU, '[vehicle]\ntype = "sprung_mass"',
     'vehicle = 5\n[vehiclex]\ntype = "sprung_mass"', [], ["vehicle"]),
]


@pytest.mark.parametrize("case", SCENARIOS, ids=[c[0] for c in SCENARIOS])
def test_hostile_scenario_is_one_line(case, tmp_path, capsys):
    _, source, old, new, extra, words = case
    text = source.read_text()
    assert old in text, old
    path = tmp_path / "in" / "s.toml"
    path.parent.mkdir()
    path.write_text(text.replace(old, new, 1))
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), *extra]) == 2
    line = one_error_line(capsys)
    assert str(path) in line or "--samples" in line, line
    for word in words:
        assert word in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


@pytest.mark.parametrize("old, new, words", [
    ("lane_y_m = 1.2", "lane_y_m = 100.0", ["vehicle.lane_y_m", "off the deck", "y = 101"]),
    ("lane_y_m = 1.2", "lane_y_m = 4.0", ["vehicle.lane_y_m", "y = 5"]),  # a wheel off
    ("stations_y_m = [1.2, 1.2]", "stations_y_m = [1.2, -30.0]",
     ["output.stations_y_m[1]", "off the deck"]),
    ("samples = 1", "samples = 100000", ["needs about", "GiB", "100,000 passage(s)"]),
])
def test_fe_bridge_scenario_checks_name_the_key(old, new, words, tmp_path, capsys):
    work = _copy_inputs(tmp_path)
    path = work / "scenarios" / "model1_example_bridge.toml"
    text = path.read_text()
    if old == "samples = 1":
        old, new = "seed = 1", "seed = 1\nsamples = 100000"
    assert old in text
    path.write_text(text.replace(old, new, 1))
    assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys)
    assert line.startswith(f"error: {path}: "), line
    for word in words:
        assert word in line, line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("raw, words", [
    (b"[vehicle]\nfile = 3\n", ["vehicle"]),
    (b"\xff\xfe[bridge]\n", ["not UTF-8"]),
    (b"[bridge\n", ["not valid TOML"]),
])
def test_scenario_files_that_are_not_scenarios(raw, words, tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_bytes(raw)
    assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys)
    assert str(path) in line and all(w in line for w in words), line


def test_a_vehicle_file_whose_vehicle_is_a_number(tmp_path, capsys):
    work = _copy_inputs(tmp_path)
    (work / "vehicles" / "heavy_two_axle_truck.toml").write_text("vehicle = 5\n")
    path = work / "scenarios" / "model1_example_bridge.toml"
    assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
    line = one_error_line(capsys)
    assert "heavy_two_axle_truck.toml" in line and "vehicle" in line


def test_a_study_path_that_is_a_folder(tmp_path, capsys):
    assert main(["daf", str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    assert str(tmp_path) in one_error_line(capsys)


#: (id, old text, new text, words)
STUDIES = [
    ("min_steps", "[road]", "[solver]\nmin_steps = 10000000000\n[road]", ["solver.min_steps"]),
    ("dx_tiny", 'class = "B"', 'class = "B"\ndx_m = 1e-9\nband_cycles_m = [0.05, 0.1]',
     ["needs about", "TiB"]),
    ("EI_inf", "EI_Nm2 = 3.5e10", "EI_Nm2 = inf", ["bridge.EI_Nm2", "finite"]),
    # 10^5 samples stream in chunks: about 1.4 GiB, within the default limit (and the
    # README's benchmark), so it is refused only below that (--max-memory-gb 0.5, below)
    ("samples_huge", "samples = 50", "samples = 100000", ["needs about", "GiB",
                                                         "--max-memory-gb"]),
    ("steps_budget", "[road]", "[solver]\ndt_s = 1e-8\n[road]", ["time steps", "--max-steps"]),
    ("mass_vanishing", "mass_kg_m = 10000.0", "mass_kg_m = 1e-300", ["NaN or infinite"]),
    ("speed_string", "speed_kmh = 60.0", 'speed_kmh = "60"', ["vehicle.speed_kmh"]),
]


@pytest.mark.parametrize("case", STUDIES, ids=[c[0] for c in STUDIES])
def test_hostile_study_is_one_line(case, tmp_path, capsys):
    _, old, new, words = case
    text = STUDY.read_text()
    assert old in text, old
    path = tmp_path / "in" / "study.toml"
    path.parent.mkdir()
    path.write_text(text.replace(old, new, 1))
    args = ["daf", str(path), "--out", str(tmp_path / "out"), "--quiet"]
    if case[0] != "samples_huge":
        args += ["--samples", "4"]
    if case[0] == "steps_budget":
        args += ["--max-memory-gb", "1e6"]  # so that the step limit is the one reached
    if case[0] == "samples_huge":
        args += ["--max-memory-gb", "0.5"]
    assert main(args) == 2
    line = one_error_line(capsys)
    assert str(path) in line, line
    for word in words:
        assert word in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]
