"""Multi-setup OMA (pyOMA2 PreGER) on a synthetic roving test with a known truth.

Reference: the modes of the TRUE example bridge on a mesh twice as fine as the model file's
(all modes below 100 Hz), which :mod:`fe_update.examples.ambient` used to simulate each setup
under its own traffic (independent realisations), with gain errors, the logger's anti-alias
filter and 5 % noise. Four reference sensors stay put; three setups of eight roving sensors
cover 24 more positions. The merged shapes over all 28 sensors are compared with the true
shapes at those sensors (MAC), the frequencies with the true frequencies.
"""

import numpy as np
import pytest

from fe_update.examples.ambient import AmbientSpec, simulate_traffic_ambient
from fe_update.examples.field_test import true_model
from fe_update.fe.modal import mac_matrix
from fe_update.model import load_model
from fe_update.oma import fe_guide
from fe_update.oma.multisetup import identify_multisetup, merged_sensor_ids
from fe_update.workbook import (
    FieldWorkbook,
    Record,
    Sensor,
    Setup,
    TestInfo,
    read_workbook,
    write_workbook,
)
from tests.oma.test_oma_example import ROOT

pytestmark = pytest.mark.slow

CHANGES = {"deck.E_Pa": 0.9, "girder.E_Pa": 1.05}
REFS = (("R1", 6.0, -3.6), ("R2", 6.0, 1.2), ("R3", 17.0, -1.2), ("R4", 17.0, 3.6))
ROVING_X = ((2.0, 9.0), (11.0, 14.0), (19.0, 22.0))   # two stations per setup, 4 girders each
DURATION_S = 300.0


@pytest.fixture(scope="module")
def multisetup(tmp_path_factory):
    model = load_model(ROOT / "models" / "example_bridge.toml")
    true = true_model(model, CHANGES)
    girders = model.geometry.girder_y
    refs = tuple(Sensor(s, x, y) for s, x, y in REFS)
    setups, roving_all, truth = [], [], None
    spec = AmbientSpec(duration_s=DURATION_S)
    for k, xs in enumerate(ROVING_X):
        roving = tuple(Sensor(f"S{k + 1}-{i}", x, y) for i, (x, y) in
                       enumerate((x, y) for x in xs for y in girders))
        sensors = refs + roving
        xy = np.array([[s.x_m, s.y_m] for s in sensors])
        t, acc, truth_k = simulate_traffic_ambient(true, xy, spec, np.random.default_rng(100 + k))
        record = Record(f"setup_{k + 1}", t, acc, tuple(s.sensor_id for s in sensors), 100.0)
        setups.append(Setup(f"S{k + 1}", record, tuple(s.sensor_id for s in refs)))
        roving_all.extend(roving)
        truth = truth_k                     # the modes are the same in every setup
    all_sensors = refs + tuple(roving_all)
    book = tmp_path_factory.mktemp("ms") / "multisetup.xlsx"
    write_workbook(book, FieldWorkbook(str(book), TestInfo("ms", "2026-01-01", 100.0),
                                       all_sensors, setups=tuple(setups)))
    return model, true, all_sensors, book, truth


def test_workbook_round_trip_of_setups(multisetup):
    """The setups sheet and the setup records read back as written (sensor subsets)."""
    _, _, _, book, _ = multisetup
    wb = read_workbook(book)
    assert [s.setup_id for s in wb.setups] == ["S1", "S2", "S3"]
    assert wb.ambient is None
    for st in wb.setups:
        assert st.reference_ids == ("R1", "R2", "R3", "R4")
        assert len(st.record.sensor_ids) == 12


def test_check_workbook_lists_the_setups(multisetup, capsys):
    """``fe-update check-workbook`` names each setup with its sheet, length and roving
    sensors (the fixture's: 8 roving sensors per setup, 300 s at 100 Hz)."""
    from fe_update.cli import main

    _, _, _, book, _ = multisetup
    assert main(["check-workbook", str(book)]) == 0
    out = capsys.readouterr().out
    assert "setups: 3 (references R1, R2, R3, R4)" in out
    for k in (1, 2, 3):
        roving = ", ".join(f"S{k}-{i}" for i in range(8))
        n = int(DURATION_S * 100)
        assert (f"  S{k}: sheet 'setup_{k}', {n} samples, {(n - 1) / 100:g} s, "
                f"roving {roving}") in out


def test_merged_shapes_and_frequencies_against_truth(multisetup):
    """Reference: the true fine-mesh modes at the 28 sensors. Each visible true mode below
    20 Hz is found (frequency within 1 %, merged shape MAC > 0.9 over all 28 sensors: the
    roving parts are scaled onto the references by PreGER), or is absent from the
    stabilisation diagram itself (fewer than 5 orders hold a pole within 3 % with MAC >= 0.7
    to the true shape). At least five are found (measured: bending 1-4, torsion 1; torsion 2
    is too weakly excited at these references)."""
    model, _, _, book, truth = multisetup
    wb = read_workbook(book)
    ids = merged_sensor_ids(wb.setups)
    xy_by_id = {s.sensor_id: (s.x_m, s.y_m) for s in wb.sensors}
    xy = np.array([xy_by_id[i] for i in ids])
    guide = fe_guide(model, xy, max_hz=40.0)
    res = identify_multisetup(wb.setups, guide_frequencies_hz=guide.frequencies_hz,
                              guide_shapes=guide.shapes)
    assert res.sensor_ids == ids
    true_shapes = truth.modes.vertical_at(xy)
    f_true = truth.modes.frequencies_hz
    st = res.stabilisation
    found = 0
    for i, d in enumerate(truth.modes.descriptions):
        if f_true[i] > 20.0 or not d.startswith(("vertical", "torsion")):
            continue
        mac = mac_matrix(res.shapes, true_shapes[i:i + 1])[:, 0]
        j = int(np.argmax(mac))
        if mac[j] > 0.9:
            assert abs(res.frequencies_hz[j] / f_true[i] - 1) < 0.01, (d, res.frequencies_hz[j])
            found += 1
            continue
        near = st.physical & (np.abs(st.frequencies_hz / f_true[i] - 1) < 0.03)
        pole_mac = mac_matrix(st.shapes[near], true_shapes[i:i + 1])[:, 0]
        assert np.unique(st.orders[near][pole_mac >= 0.7]).size < 5, d
    assert found >= 5
