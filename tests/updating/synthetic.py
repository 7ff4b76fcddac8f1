"""Synthetic field data for the updating tests: a coarse copy of the example bridge with known
('true') parameter values, whose vertical modes at the sensors form the 'modes' sheet.

The truth is the set of parameter values the generator used, so the calibration is checked
against the generator's input, not against its own output.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import tomli_w

from fe_update.fe import modal_analysis
from fe_update.model import load_model, with_values
from fe_update.workbook import FieldWorkbook, MeasuredModes, Sensor, TestInfo, write_workbook

ROOT = Path(__file__).resolve().parents[2]
TRUTH = {"deck.E_Pa": 3.0e10, "girder.E_Pa": 3.3e10, "bearings.vertical_N_m": 8.0e8}
SENSOR_X = (4.0, 8.0, 12.0, 16.0, 20.0)


def coarse_model_file(folder: Path, **update) -> Path:
    """The example model with a coarser mesh (fast FE runs); ``update`` edits [update].

    The synthetic 'modes' sheets below come from this very mesh, so there is no
    discretisation error to correct: ``mesh_correction`` is off unless ``update`` says so.
    """
    data = tomllib.loads((ROOT / "models" / "example_bridge.toml").read_text())
    data["mesh"] = {"elements_per_span": 12, "elements_per_girder_bay": 1}
    data["update"].update({"mesh_correction": False, **update})
    path = folder / "coarse_bridge.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def synthetic_workbook(folder: Path, model_path: Path, n_modes: int = 4,
                       truth: dict | None = None) -> Path:
    """A workbook whose 'modes' sheet holds the lowest n_modes vertical modes of the truth."""
    model = with_values(load_model(model_path), truth or TRUTH)
    girders = model.geometry.girder_y
    sensors = tuple(Sensor(f"A{i}{j}", x, y) for i, x in enumerate(SENSOR_X)
                    for j, y in enumerate(girders))
    xy = np.array([[s.x_m, s.y_m] for s in sensors])
    modes = modal_analysis(model, 16)
    vertical = [i for i, d in enumerate(modes.descriptions)
                if not d.startswith(("lateral", "longitudinal"))][:n_modes]
    shapes = modes.vertical_at(xy)[vertical]
    measured = MeasuredModes(
        frequencies_hz=modes.frequencies_hz[vertical], damping_ratios=np.full(n_modes, 0.02),
        shapes=shapes / np.abs(shapes).max(axis=1, keepdims=True),
        sensor_ids=tuple(s.sensor_id for s in sensors), mode_numbers=tuple(range(1, n_modes + 1)))
    wb = FieldWorkbook(path=str(folder / "synthetic.xlsx"),
                       test_info=TestInfo("coarse bridge", "2024-01-01", 100.0),
                       sensors=sensors, modes=measured)
    write_workbook(folder / "synthetic.xlsx", wb)
    return folder / "synthetic.xlsx"
