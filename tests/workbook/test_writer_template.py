"""Writer round trip, the blank template, and ``fe-update template``."""

from __future__ import annotations

import numpy as np
import openpyxl
import pytest

from fe_update.cli import main
from fe_update.errors import InputError
from fe_update.workbook import (
    FieldWorkbook,
    Profile,
    Record,
    Sensor,
    TestInfo,
    read_workbook,
    write_template,
    write_workbook,
)
from fe_update.workbook import schema as S
from tests.workbook.conftest import SPEC_RUN_COLUMNS, SPEC_VEHICLE_COLUMNS, ambient_truth

RTOL = 1e-15  # openpyxl writes floats as "%.16g"


def _assert_same(a: FieldWorkbook, b: FieldWorkbook) -> None:
    assert a.test_info == b.test_info and a.sensors == b.sensors and a.vehicles == b.vehicles
    pairs = [(a.ambient, b.ambient)] + [(ra.record, rb.record) for ra, rb in zip(a.runs, b.runs)]
    for ra, rb in pairs:
        assert ra.sheet == rb.sheet and ra.sensor_ids == rb.sensor_ids
        np.testing.assert_allclose(ra.time_s, rb.time_s, rtol=RTOL, atol=0)
        np.testing.assert_allclose(ra.data, rb.data, rtol=RTOL, atol=0)
    assert [
        (r.run_id, r.vehicle_id, r.speed_kmh, r.lane_y_m, r.direction, r.entry_time_s)
        for r in a.runs
    ] == [
        (r.run_id, r.vehicle_id, r.speed_kmh, r.lane_y_m, r.direction, r.entry_time_s)
        for r in b.runs
    ]
    np.testing.assert_array_equal(a.modes.frequencies_hz, b.modes.frequencies_hz)
    np.testing.assert_allclose(a.modes.damping_ratios, b.modes.damping_ratios, rtol=RTOL)
    np.testing.assert_array_equal(a.modes.shapes, b.modes.shapes)
    assert a.modes.mode_numbers == b.modes.mode_numbers
    for name in ("chainage_m", "elevation_mm", "left_mm"):
        np.testing.assert_array_equal(getattr(a.profile, name), getattr(b.profile, name))
    assert b.profile.right_mm is None


@pytest.mark.parametrize("unit", ["m/s2", "g"])
def test_round_trip(unit, sheets, xlsx, tmp_path):
    """read(openpyxl-written) -> write_workbook -> read reproduces every value."""
    sheets["test_info"][4][1] = unit
    first = read_workbook(xlsx(sheets))
    out = tmp_path / "copy.xlsx"
    write_workbook(out, first)
    _assert_same(first, read_workbook(out))
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temp left
    # the contract's sheets in its order, each once (an empty 'ambient1' came along)
    names = openpyxl.load_workbook(out, read_only=True).sheetnames
    expected = ["test_info", "sensors", "ambient", "modes", "runs", "vehicles", "profile"]
    assert names[: len(expected)] == expected
    assert sorted(names[len(expected):]) == sorted({r.record.sheet for r in first.runs})


def test_writer_stores_g_divided_by_standard_gravity(tmp_path):
    """A record of 9.80665 m/s2 is written as 1 g when acceleration_unit is g."""
    t = np.arange(4) / 10.0
    wb = FieldWorkbook(
        path="mem",
        test_info=TestInfo("B", "2024-01-01", 10.0, "g"),
        sensors=(Sensor("A", 1.0, 0.0),),
        ambient=Record("ambient", t, np.full((4, 1), 9.80665), ("A",), 10.0),
        profile=Profile(np.array([0.0, 1.0]), np.array([0.0, 1.0]), right_mm=np.array([1, 2])),
    )
    out = tmp_path / "g.xlsx"
    write_workbook(out, wb)
    ws = openpyxl.load_workbook(out, read_only=True)["ambient"]
    assert [r[1] for r in ws.iter_rows(min_row=2, values_only=True)] == [1.0] * 4
    np.testing.assert_array_equal(read_workbook(out).profile.right_mm, [1.0, 2.0])


def test_failed_write_leaves_nothing(tmp_path):
    """A writer error (invalid record sheet name) leaves neither the file nor a temp file."""
    first = FieldWorkbook(
        path="mem",
        test_info=TestInfo("B", "", 10.0),
        sensors=(Sensor("A", 1.0, 0.0),),
        ambient=Record("ambient", np.arange(3) / 10, np.zeros((3, 1)), ("A",), 10.0),
    )
    bad_run = S.Run("R1", "T1", 30.0, 0.0, 1, "bad:name", 0.0, first.ambient)
    wb = FieldWorkbook(**{**first.__dict__, "runs": (bad_run,)})
    with pytest.raises(ValueError, match="not a valid Excel sheet name"):
        write_workbook(tmp_path / "x.xlsx", wb)
    assert list(tmp_path.iterdir()) == []


def test_template_layout(tmp_path):
    """Every contract sheet with its headers (read back with openpyxl), plus instructions."""
    path = tmp_path / "blank.xlsx"
    write_template(path)
    book = openpyxl.load_workbook(path, read_only=True)
    assert book.sheetnames == [
        "instructions",
        "test_info",
        "sensors",
        "ambient",
        "modes",
        "runs",
        "vehicles",
        "profile",
        "setups",
    ]

    def header(name):
        return next(book[name].iter_rows(max_row=1, values_only=True))

    assert header("setups") == ("setup_id", "record_sheet", "reference_sensors")

    assert header("sensors") == ("sensor_id", "x_m", "y_m", "direction")
    assert header("ambient") == ("time_s",)
    assert header("modes") == ("mode", "frequency_hz", "damping_pct")
    assert header("runs") == SPEC_RUN_COLUMNS
    assert header("vehicles") == SPEC_VEHICLE_COLUMNS
    assert header("profile") == ("chainage_m", "elevation_mm", "left_mm", "right_mm")
    keys = [r[0] for r in book["test_info"].iter_rows(min_row=2, values_only=True)]
    assert keys == ["bridge", "date", "sampling_rate_hz", "acceleration_unit", "highpass_hz",
                    "lowpass_hz"]
    text = " ".join(str(c) for r in book["instructions"].iter_rows(values_only=True) for c in r)
    assert "case-insensitive" in text and "m/s2" in text
    assert all(key in text for key in keys)  # every test_info key is explained
    book.close()


def test_blank_template_gives_the_no_sensors_error(tmp_path):
    path = tmp_path / "blank.xlsx"
    write_template(path)
    with pytest.raises(InputError) as info:
        read_workbook(path)
    assert str(info.value) == (
        f"{path}: sheet 'sensors': no sensors: only the header row (row 1) is filled in; add the "
        "data below it"
    )


def test_filled_template_is_read(tmp_path):
    """The template filled in by hand (openpyxl) reads; its instructions sheet is ignored."""
    path = tmp_path / "filled.xlsx"
    write_template(path)
    book = openpyxl.load_workbook(path)
    book["test_info"]["B4"] = 100
    book["sensors"].append(["S1", 6.0, -1.5, "Z"])
    t, data = ambient_truth(50)
    book["ambient"]["B1"] = "S1"
    for ti, row in zip(t.tolist(), data[:, 0].tolist()):
        book["ambient"].append([ti, row])
    book.save(path)
    wb = read_workbook(path)
    np.testing.assert_allclose(wb.ambient.data[:, 0], data[:, 0], rtol=RTOL, atol=0)
    assert (wb.modes, wb.runs, wb.profile, wb.test_info.acceleration_unit) == (
        None,
        (),
        None,
        "m/s2",
    )


def test_cli_template(tmp_path, capsys):
    """Writes once; refuses to overwrite (exit 2, one line, file untouched) unless --force."""
    path = tmp_path / "t.xlsx"
    assert main(["template", str(path)]) == 0
    capsys.readouterr()
    before = (path.read_bytes(), path.stat().st_mtime_ns)
    assert main(["template", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == f"error: {path}: already exists; pass --force to overwrite it\n"
    assert (path.read_bytes(), path.stat().st_mtime_ns) == before
    assert main(["template", str(path), "--force"]) == 0
    assert openpyxl.load_workbook(path, read_only=True).sheetnames[0] == "instructions"


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("t.csv", "{path}: expected a file name ending in .xlsx"),
    ],
)
def test_cli_template_bad_output_writes_nothing(name, message, tmp_path, capsys):
    path = tmp_path / name
    assert main(["template", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == "error: " + message.format(path=path, parent=path.parent) + "\n"
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_cli_template_makes_missing_folders(tmp_path, capsys):
    """Like every other output (fe_update.outputs): the missing folders of OUT.xlsx are made,
    and nothing but the workbook is left in them (no temporary or lock file)."""
    path = tmp_path / "field" / "2027-01" / "t.xlsx"
    assert main(["template", str(path)]) == 0
    assert openpyxl.load_workbook(path, read_only=True).sheetnames[0] == "instructions"
    assert [p.name for p in path.parent.iterdir()] == ["t.xlsx"]


@pytest.mark.parametrize("engine", ["openpyxl", "calamine"])
def test_record_sheets_round_trip_bit_for_bit(engine, tmp_path):
    """Reference: the random arrays given to the writer; repr() text reads back exactly."""
    rng = np.random.default_rng(7)
    ids = tuple(f"A{i:02d}" for i in range(12))
    t = np.arange(2000) / 256.0
    data = rng.standard_normal((2000, 12)) * 10.0 ** rng.integers(-6, 2, size=(2000, 12))
    wb = FieldWorkbook(
        path="mem",
        test_info=TestInfo("B", "", 256.0),
        sensors=tuple(Sensor(s, float(i), 0.0) for i, s in enumerate(ids)),
        ambient=Record("ambient", t, data, ids, 256.0),
    )
    out = tmp_path / "big.xlsx"
    write_workbook(out, wb)
    back = read_workbook(out, engine=engine)
    np.testing.assert_array_equal(back.ambient.time_s, t)
    np.testing.assert_array_equal(back.ambient.data, data)
