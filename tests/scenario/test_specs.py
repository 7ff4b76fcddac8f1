"""One spec and builder layer: scenario and study files share the bridge, vehicle, road and
solver specs, numbers are strict and finite, errors are one line naming the file and the key,
and the builders give the same VBI objects as the VBI core's own constructors."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from fe_update.daf.studies import run_cell
from fe_update.daf.study_file import StudyFile, load_study, parse_study
from fe_update.errors import InputError
from fe_update.scenario import build_vehicle, load_scenario, parse_scenario, vehicle_spec
from fe_update.scenario.files import Scenario
from fe_update.vbi.vehicles import model1, model3

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
STUDIES = sorted((ROOT / "studies").glob("*.toml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_shipped_scenario_validates(path):
    assert isinstance(load_scenario(path), Scenario)


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_every_shipped_study_validates(path):
    assert isinstance(load_study(path), StudyFile)


def test_scenario_and_study_vehicles_are_one_spec():
    """The same vehicle table validates to the same class in both file formats."""
    truck = tomllib.loads((ROOT / "vehicles" / "heavy_two_axle_truck.toml").read_text())
    truck = truck.get("vehicle", truck)
    scn = parse_scenario({"bridge": {"span_m": 25.0, "EI_Nm2": 1e10, "mass_kg_m": 5e3},
                          "vehicle": {**truck, "speed_kmh": 60.0},
                          "output": {"stations_m": [12.5]}})
    study = parse_study({"study": {"type": "response_statistics"},
                         "bridge": {"span_m": 25.0, "EI_Nm2": 1e10, "mass_kg_m": 5e3},
                         "vehicle": {**truck, "speed_kmh": 60.0}})
    assert type(scn.vehicle) is type(study.vehicle)
    assert scn.vehicle == study.vehicle


SCN = """
[bridge]
span_m = 25.0
EI_Nm2 = 8.323e9
mass_kg_m = 2303.0
[vehicle]
type = "sprung_mass"
mass_kg = 5750.0
stiffness_N_m = 1.595e6
speed_kmh = 100.0
[output]
stations_m = [12.5]
"""


@pytest.mark.parametrize("old, new, words", [
    ("mass_kg = 5750.0", "mass_kg = true", ["vehicle.mass_kg", "= true", "boolean is not a number",
                                            "expected a valid number"]),
    ("mass_kg = 5750.0", 'mass_kg = "5750"', ["vehicle.mass_kg", "'5750'"]),
    ("EI_Nm2 = 8.323e9", "EI_Nm2 = inf", ["bridge.EI_Nm2", "finite"]),
    ("span_m = 25.0", "span_m = nan", ["bridge.span_m", "finite"]),
    ("speed_kmh = 100.0", "sped_kmh = 100.0", ["unknown key", "vehicle.sped_kmh",
                                               "did you mean 'speed_kmh'"]),
    ("stations_m = [12.5]", "stations_m = [12.5, -inf]", ["output.stations_m[1]", "finite"]),
    ("mass_kg = 5750.0", "mass_kg = -5.0", ["vehicle.mass_kg", "= -5.0: expected > 0"]),
])
def test_bad_values_are_one_line_naming_file_and_key(tmp_path, old, new, words):
    path = tmp_path / "s.toml"
    path.write_text(SCN.replace(old, new))
    with pytest.raises(InputError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert msg.startswith(str(path)) and "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_unreadable_files_are_one_line(tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes("name = 'Br\xfccke'\n".encode("latin-1"))
    with pytest.raises(InputError, match="not UTF-8"):
        load_scenario(bad)
    with pytest.raises(InputError, match="is not a file"):
        load_study(tmp_path)
    vehicle = tmp_path / "v.toml"
    vehicle.write_text("vehicle = 3\n")
    scn = tmp_path / "s.toml"
    scn.write_text(SCN.replace('type = "sprung_mass"', 'file = "v.toml"\ntype = "sprung_mass"'))
    with pytest.raises(InputError, match="expected a table of vehicle keys"):
        load_scenario(scn)


def test_build_vehicle_matches_the_vbi_constructor():
    """Reference: the VBI core's own Model-1 constructor with the same keys; the builder
    adds nothing and broadcasts identical members."""
    keys = {"axle_spacing_m": 4.27, "track_width_m": 1.8, "front_sprung_mass_kg": 7000.0,
                "front_unsprung_mass_kg": 1500.0, "front_suspension_N_m": 2.47e6,
                "front_suspension_damping_Ns_m": 3.0e4, "front_tyre_N_m": 3.74e6,
                "rear_sprung_mass_kg": 10735.0, "rear_unsprung_mass_kg": 1000.0,
                "rear_suspension_N_m": 4.23e6, "rear_suspension_damping_Ns_m": 4.0e4,
                "rear_tyre_N_m": 4.6e6}
    direct = model1(**keys)
    built = build_vehicle({"type": "model1", **keys}, n_batch=3)
    assert built.n_batch == 3
    for name in ("M", "C", "K", "contact_k_N_m", "static_load_N"):
        a, b = getattr(direct, name), getattr(built, name)
        assert np.array_equal(np.broadcast_to(a, b.shape), b), name


def test_model3_study_cell_runs_and_tends_to_the_static_limit():
    """The shipped Model-3 studies crashed in the old study-to-vehicle adapter (optional
    body keys were None). Reference: at crawl speed on a smooth road the dynamic response of
    a linear bridge tends to the static one, DAF -> 1 (Fryba 1972, alpha -> 0)."""
    study = load_study(ROOT / "studies" / "mass_settlement_model3.toml")
    data = study.model_dump(by_alias=True)
    data["study"].update(samples=2)
    data["road"].update(profile="smooth")
    del data["road"]["class"], data["road"]["samples"]
    data["vehicle"].update(speed_kmh=2.0)
    cell = run_cell(parse_study(data), np.random.default_rng(0), params={})
    assert abs(cell.daf.mean - 1.0) < 0.01


def test_vehicle_spec_refuses_a_bool_count():
    with pytest.raises(InputError, match="body_modes"):
        vehicle_spec({"type": "model3", **_model3_keys(), "body_modes": True})


def _model3_keys():
    corner = {}
    for c in ("front_left", "front_right", "rear_left", "rear_right"):
        corner.update({f"{c}_unsprung_mass_kg": 600.0, f"{c}_suspension_N_m": 1e6,
                       f"{c}_suspension_damping_Ns_m": 1e4, f"{c}_tyre_N_m": 2e6})
    return dict(sprung_mass_kg=15000.0, pitch_inertia_kg_m2=1e5, roll_inertia_kg_m2=2e4,
                front_axle_to_cg_m=2.5, axle_spacing_m=4.5, track_width_m=1.8, **corner)


def test_model3_builder_matches_the_vbi_constructor():
    direct = model3(**_model3_keys())
    built = build_vehicle({"type": "model3", **_model3_keys()})
    assert np.array_equal(direct.K, built.K) and np.array_equal(direct.static_load_N,
                                                                built.static_load_N)
