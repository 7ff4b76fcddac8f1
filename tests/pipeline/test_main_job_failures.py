"""Issue 11, item 7: one run that cannot be identified does not sink ``update_model.py``.

The shipped example workbook with two of its runs: R1 as recorded, R2's record replaced by
white noise of the same RMS (what a logger gives when the accelerometers were not connected,
or the run sheet belongs to another passage). Reference: the job's documented contract, i.e.
exit code 3, the calibration and R1 written, R2 reported with its reason and misfit in the
terminal, its folder and summary.json; the misfit of pure noise is ~1 by construction.
"""

import contextlib
import dataclasses
import io
import json
from pathlib import Path

import numpy as np
import pytest

from fe_update.cli.main_job import EXIT_RUNS_FAILED, main
from fe_update.workbook import read_workbook, write_workbook

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.slow


def _workbook_with_a_bad_run(tmp_path: Path) -> Path:
    wb = read_workbook(ROOT / "field_data" / "example_bridge.xlsx")
    good, bad = wb.runs[0], wb.runs[1]
    rec = bad.record
    rms = np.sqrt(np.mean(rec.data**2, axis=0))
    noise = np.random.default_rng(5).standard_normal(rec.data.shape) * rms
    bad = dataclasses.replace(bad, record=dataclasses.replace(rec, data=noise))
    book = tmp_path / "one_bad_run.xlsx"
    write_workbook(book, dataclasses.replace(wb, ambient=None, runs=(good, bad)))
    return book


def test_a_run_that_cannot_be_identified_is_reported_and_the_rest_written(tmp_path):
    book = _workbook_with_a_bad_run(tmp_path)
    out = tmp_path / "out"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main([str(book), "--model", str(ROOT / "models" / "example_bridge.toml"),
                     "--out", str(out), "--no-progress", "--seed", "1", "--particles", "100"])
    stdout = buf.getvalue()
    assert code == EXIT_RUNS_FAILED == 3
    assert (out / "example_bridge.updated.toml").exists() and (out / "report.html").exists()
    assert (out / "identification" / "R1" / "report.html").exists()
    summary = json.loads((out / "identification" / "summary.json").read_text())
    status = {r["run"]: r["status"] for r in summary["runs"]}
    assert status == {"R1": "identified", "R2": "failed"} and summary["failed"] == ["R2"]
    failed = next(r for r in summary["runs"] if r["run"] == "R2")
    assert "explains almost none of the record" in failed["reason"]
    assert min(failed["misfit_ratio"].values()) > 0.9
    failure = json.loads((out / "identification" / "R2" / "failure.json").read_text())
    assert failure["reason"] == failed["reason"]
    assert "could not be identified" in (out / "identification" / "R2" / "report.html"
                                         ).read_text()
    assert "run R2: NOT IDENTIFIED" in stdout and "exit code 3" in stdout
    # the default (smc): R1's bridge had the damping law of the modes the updating used
    r1 = (out / "identification" / "R1" / "report.html").read_text()
    assert "Bridge damping: a Rayleigh law fitted to the damping of the" in r1
    # the survey's error carried in: said in the report, both stds in the summary
    assert "Survey error: the road estimate" in r1 and "Murphy &amp; Topel" in r1
    identified = next(r for r in summary["runs"] if r["run"] == "R1")
    assert set(identified["std_given_road"]) == set(identified["parameters"])


def test_a_workbook_without_runs_says_there_is_no_truck_to_identify(tmp_path):
    """An ambient-only workbook (what ``fe-update import`` writes): the calibration is
    written, exit 0, no identification folder, and the terminal says why (it said nothing)."""
    wb = read_workbook(ROOT / "field_data" / "example_bridge.xlsx")
    book = tmp_path / "ambient_only.xlsx"
    write_workbook(book, dataclasses.replace(wb, runs=(), vehicles={}))
    out = tmp_path / "out"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main([str(book), "--model", str(ROOT / "models" / "example_bridge.toml"),
                     "--out", str(out), "--no-progress"])
    assert code == 0 and (out / "example_bridge.updated.toml").exists()
    assert not (out / "identification").exists()
    assert f"{book}: no truck runs (sheet 'runs'), so no truck to identify" in buf.getvalue()
