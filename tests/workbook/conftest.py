"""Field-test workbooks written cell by cell with openpyxl, independently of our writer.

``truth`` holds the values the sheets are built from (analytic signals), so tests compare
the reader's output against numbers computed here, not against the reader itself.
"""

from __future__ import annotations

import copy

import numpy as np
import openpyxl
import pytest

FS = 100.0
SENSORS = [("S1", 6.0, -1.5), ("S2", 12.0, 0.5), ("S3", 18.0, 1.5)]
AMPLITUDES = np.array([0.01, 0.02, 0.03])  # m/s2
FREQS = np.array([2.0, 3.0, 5.0])  # Hz
N_AMBIENT = 200
N_RUN = 300
#: the columns of sheets 'runs' and 'vehicles' as shared/spec/field-workbook.md lists them
#: (written from the spec, not taken from fe_update.workbook.schema, so a test catches a drift)
SPEC_RUN_COLUMNS = ("run_id", "vehicle_id", "speed_kmh", "lane_y_m", "direction",
                    "record_sheet", "entry_time_s")
SPEC_VEHICLE_COLUMNS = ("vehicle_id", "axle_count", "axle_spacing_m", "track_width_m",
                        "front_axle_load_kN", "rear_axle_load_kN")


def ambient_truth(n: int = N_AMBIENT) -> tuple[np.ndarray, np.ndarray]:
    """Time (n,) = i / FS and data (n, 3) = a_k sin(2 pi f_k t)."""
    t = np.arange(n) / FS
    return t, AMPLITUDES * np.sin(2 * np.pi * FREQS * t[:, None])


def run_truth(n: int = N_RUN) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) / FS
    return t, 0.1 * np.arange(1, 4) * np.cos(2 * np.pi * 1.5 * t[:, None])


def record_rows(t, data, ids=("S1", "S2", "S3")) -> list[list]:
    return [["time_s", *ids]] + [[float(ti), *map(float, row)] for ti, row in zip(t, data)]


def good_sheets() -> dict[str, list[list]]:
    """Sheet name -> rows (row 1 = header) of a complete, valid workbook."""
    return {
        "test_info": [
            ["key", "value"],
            ["bridge", "Test bridge"],
            ["date", "2024-05-01"],
            ["sampling_rate_hz", FS],
            ["acceleration_unit", "m/s2"],
        ],
        "sensors": [["sensor_id", "x_m", "y_m", "direction"]]
        + [[sid, x, y, "Z"] for sid, x, y in SENSORS],
        "ambient": record_rows(*ambient_truth()),
        "modes": [
            ["mode", "frequency_hz", "damping_pct", "S1", "S2", "S3"],
            [1, 3.1, 1.5, 0.5, 1.0, 0.5],
            [2, 7.9, None, 1.0, 0.0, -1.0],
        ],
        "runs": [
            list(SPEC_RUN_COLUMNS),
            ["R1", "T1", 36.0, -1.2, 1, "run_1", 0.5],
            ["R2", "T1", 54.0, 1.2, -1, "run_1", 1.0],
        ],
        "vehicles": [
            list(SPEC_VEHICLE_COLUMNS),
            ["T1", 2, 4.2, 1.9, 60.0, 120.0],
        ],
        "profile": [
            ["chainage_m", "elevation_mm", "left_mm"],
            [0.0, 0.0, 0.1],
            [1.0, 0.5, 0.4],
            [2.0, -0.3, -0.2],
        ],
        "run_1": record_rows(*run_truth()),
    }


def write_sheets(path, sheets: dict[str, list[list]]) -> None:
    """Write the sheets with plain openpyxl (normal mode, cell by cell)."""
    book = openpyxl.Workbook()
    book.remove(book.active)
    for name, rows in sheets.items():
        ws = book.create_sheet(name)
        for r, row in enumerate(rows, start=1):
            for c, value in enumerate(row, start=1):
                if value is not None:
                    ws.cell(row=r, column=c, value=value)
    book.save(path)


@pytest.fixture
def sheets():
    """A fresh, mutable copy of the good sheets."""
    return copy.deepcopy(good_sheets())


@pytest.fixture
def xlsx(tmp_path):
    """``xlsx(sheets, name="field.xlsx") -> path`` writes a workbook into tmp_path."""

    def make(sheets_, name: str = "field.xlsx"):
        path = tmp_path / name
        write_sheets(path, sheets_)
        return path

    return make
