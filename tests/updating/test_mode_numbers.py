"""Measured modes keep the numbers the workbook gives them, through the whole update."""

import dataclasses

import numpy as np
import pytest

from fe_update.model import load_model
from fe_update.report.update_xlsx import report_tables
from fe_update.updating.calibrate import options_from_model, update_bridge_model
from fe_update.workbook import read_workbook
from tests.updating.synthetic import coarse_model_file, synthetic_workbook

pytestmark = pytest.mark.slow

#: the numbers written on the modes sheet (a gap and no mode 1)
NUMBERS = (2, 3, 5, 7)


def test_sheet_numbers_name_the_modes_in_every_table(tmp_path):
    """A 'modes' sheet numbered 2, 3, 5, 7 (say, the modes an OMA tool found, numbered by it):
    the frequency, MAC, design, coefficient and statistics tables name each mode by its
    number on the sheet, not by its row (reference: the numbers and frequencies written on
    the sheet; the notes: tests/pipeline/test_update_model.py)."""
    model_path = coarse_model_file(tmp_path)
    wb = read_workbook(synthetic_workbook(tmp_path, model_path, n_modes=4))
    wb = dataclasses.replace(wb, modes=dataclasses.replace(wb.modes, mode_numbers=NUMBERS))
    model = load_model(model_path)
    res = update_bridge_model(model, wb, workbook_name="wb", source_model=str(model_path),
                              options=options_from_model(model, max_rounds=1))
    sheet_hz = dict(zip(NUMBERS, wb.modes.frequencies_hz))
    t = report_tables(res)
    freqs = t["frequencies"]
    assert set(freqs["mode"]) <= set(NUMBERS) and len(freqs) >= 3
    np.testing.assert_allclose(freqs["measured_Hz"], [sheet_hz[n] for n in freqs["mode"]],
                               rtol=1e-12)
    assert [label.split()[1] for label in t["mac"].index] == [str(n) for n in
                                                              res.measured.mode_numbers]
    assert set(res.measured.mode_numbers) <= set(NUMBERS)
    for name in ("rs_coefficients", "rs_statistics"):
        assert set(t[name]["mode"]) == set(freqs["mode"]), name
    assert {f"f{n}_Hz" for n in freqs["mode"]} <= set(t["design"].columns)
