"""``fe-update daf``: bad input gives one line and exit 2; outputs are atomic; the numbers in
report.xlsx match Fryba's closed form for a moving force on a smooth road."""


import numpy as np
import pandas as pd
import pytest

from fe_update.cli import main
from fe_update.outputs import MARKER
from tests.daf.test_daf_closed_form import EI, L, P, fryba_midspan

SMOOTH = f"""
[study]
type = "response_statistics"
samples = 3
seed = 1
static = "closed_form"

[bridge]
span_m = {L}
EI_Nm2 = {EI}
mass_kg_m = 1.0e4
modes = 12
damping_ratio = 0.0

[vehicle]
type = "moving_force"
axle_loads_N = [{P}]
speed_kmh = 120.0

[road]
profile = "smooth"
approach_m = 0.0

[solver]
dt_s = 2e-4
"""


@pytest.mark.slow
def test_cli_smooth_road_report_matches_fryba(tmp_path, capsys):
    """report.xlsx 'results' DAF mean = Fryba's max midspan deflection / (P L^3/48EI) within
    0.5 %, std 0; the HTML is self-contained (base64 images, no external links)."""
    study = tmp_path / "s.toml"
    study.write_text(SMOOTH)
    out = tmp_path / "out"
    assert main(["daf", str(study), "--out", str(out), "--quiet"]) == 0
    row = pd.read_excel(out / "report.xlsx", sheet_name="results", engine="openpyxl").iloc[0]
    v = 120.0 / 3.6
    t = np.linspace(0.0, L / v, 40001)
    ref = fryba_midspan(t, v).max() / (P * L**3 / (48 * EI))
    assert row["daf_mean"] == pytest.approx(ref, rel=5e-3)
    assert row["daf_std"] == 0.0
    assert row["code_AASHTO LRFD"] == pytest.approx(1.33)
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == len(list(out.glob("*.png")))
    assert "http" not in html.split("<body>")[1].split("Code values")[0]


@pytest.mark.parametrize("edit, needle", [
    (("modes = 12", "modes = 12\nmodez = 3"), "bridge.modez"),
    (('profile = "smooth"', 'profile = "smooth"\nclass = "Q"'), "road.class"),
    (('type = "response_statistics"', 'type = "span_speed"'), "grid.speeds_kmh"),
    (("samples = 3", "samples = 0"), "study.samples"),
    (("axle_loads_N", "axle_loads_N = 1\nx_loads"), "vehicle"),
    ((f"span_m = {L}\nEI_Nm2 = {EI}\nmass_kg_m = 1.0e4\nmodes = 12",
      'type = "fe"\nmodel = "missing.toml"\nmodes = 12'), "s.toml: bridge.model"),
])
def test_bad_study_is_one_line_exit_2_and_old_output_kept(tmp_path, capsys, edit, needle):
    """Unknown key, bad value, missing grid: exit 2, one 'error:' line naming the key, no
    traceback, and an existing output folder is left untouched."""
    study = tmp_path / "s.toml"
    study.write_text(SMOOTH.replace(*edit))
    out = tmp_path / "out"
    out.mkdir()  # an earlier output folder
    (out / MARKER).write_text("")
    (out / "keep.txt").write_text("old")
    assert main(["daf", str(study), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err
    assert needle in err
    assert str(study) in err  # the message names the study file
    assert (out / "keep.txt").read_text() == "old"


def test_missing_file_and_bad_toml(tmp_path, capsys):
    """A missing file and invalid TOML are one-line errors naming the file."""
    assert main(["daf", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "nope.toml" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text("[study\n")
    assert main(["daf", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "bad.toml: not valid TOML" in capsys.readouterr().err


@pytest.mark.slow
def test_rerun_replaces_output_atomically(tmp_path):
    """A second run replaces the folder: the stale file is gone, no temporary folders remain."""
    study = tmp_path / "s.toml"
    study.write_text(SMOOTH)
    out = tmp_path / "out"
    out.mkdir()  # an earlier output folder
    (out / MARKER).write_text("")
    (out / "stale.txt").write_text("x")
    assert main(["daf", str(study), "--out", str(out), "--quiet"]) == 0
    assert not (out / "stale.txt").exists() and (out / "report.html").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_every_result_column_of_the_format_is_checked_finite():
    """Reference: the results columns ``docs/daf-study-format.md`` lists (a moment study's
    peaks carry ``_Nm``, a deflection study's ``_m``). The finite check before writing once
    named the peaks without their unit suffix and so skipped them."""
    from fe_update.cli.daf import result_columns

    for unit in ("_Nm", "_m"):
        table = ["speed_kmh", "span_m", "f1_hz", f"static_peak{unit}",
                 f"dynamic_peak_mean{unit}", "daf_mean", "daf_std", "daf_se", "daf_p95",
                 "n_samples", "loss_of_contact_fraction", "code_AASHTO LRFD"]
        assert result_columns(table) == ["f1_hz", f"static_peak{unit}",
                                         f"dynamic_peak_mean{unit}", "daf_mean", "daf_std",
                                         "daf_p95", "loss_of_contact_fraction"]
