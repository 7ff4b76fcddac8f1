"""`fe-update simulate`: spec columns, batch output, one-line errors with nothing written."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fe_update.cli import main

ROOT = Path(__file__).resolve().parents[2]
SPEC_EXAMPLE = ROOT / "scenarios" / "yang_yau_sprung_mass.toml"


def test_spec_example_writes_spec_columns(tmp_path):
    """Reference: shared/spec/vbi-scenario.md columns and conventions; and static beam theory:
    the deflection is positive downward with its peak near P L^3/(48 EI) times a DAF of a few
    percent (Yang & Yau 1997 report a DAF below 1.1 at 100 km/h), contact force = Mv g at the
    entrance."""
    out = tmp_path / "run"
    assert main(["simulate", str(SPEC_EXAMPLE), "--out", str(out)]) == 0
    df = pd.read_csv(out / "response.csv")
    assert list(df.columns) == [
        "time_s",
        "disp_m_x12.5",
        "vel_m_s_x12.5",
        "acc_m_s2_x12.5",
        "contact_N_axle1",
    ]
    assert df["time_s"].iloc[0] == 0.0
    assert df["time_s"].iloc[-1] == pytest.approx(25.0 / (100 / 3.6), abs=1e-3)
    static = 5750 * 9.81 * 25.0**3 / (48 * 8.323e9)
    daf = df["disp_m_x12.5"].max() / static
    assert 1.0 < daf < 1.1
    assert df["contact_N_axle1"].iloc[0] == pytest.approx(5750 * 9.81, rel=1e-9)
    assert (out / "deflection.png").is_file() and (out / "contact_forces.png").is_file()


def test_batch_writes_mean_and_std(tmp_path, capsys):
    """Reference: the per-sample runs of the same seed — response.csv is their mean and
    response_std.csv their standard deviation (numpy over the batch); the terminal's peak is
    the mean of the samples' peaks (not the peak of the mean history), and says so."""
    scn = tmp_path / "s.toml"
    text = SPEC_EXAMPLE.read_text().replace(
        'profile = "smooth"            # smooth | iso8608 '
        '(with class = "A".."H", seed = int) | ...',
        'profile = "iso8608"\nclass = "C"\nseed = 4',
    )
    scn.write_text(text + "\n[solver]\ndt_s = 0.002\n")
    assert main(["simulate", str(scn), "--out", str(tmp_path / "b"), "--samples", "3"]) == 0
    mean = pd.read_csv(tmp_path / "b" / "response.csv")
    std = pd.read_csv(tmp_path / "b" / "response_std.csv")
    from fe_update.scenario import prepare

    res = prepare(scn, samples=3).stepper.simulate()
    keep = res.time_s >= -1e-12
    np.testing.assert_allclose(
        mean["disp_m_x12.5"], res.disp_m[:, keep, 0].mean(0), rtol=1e-9, atol=1e-15
    )
    np.testing.assert_allclose(std["contact_N_axle1"], res.contact_N[:, keep, 0].std(0), rtol=1e-9)
    assert std["contact_N_axle1"].max() > 0
    peaks = res.disp_m[:, keep, 0].max(axis=1)
    line = next(ln for ln in capsys.readouterr().out.splitlines() if "peak deflection" in ln)
    assert line == (f"x = 12.5 m: peak deflection, mean over 3 samples {peaks.mean() * 1e3:.4f} "
                    f"mm (std {peaks.std() * 1e3:.4f} mm)")


@pytest.mark.parametrize(
    "edit, needle",
    [
        (("stiffness_N_m = 1.595e6", "stifness_N_m = 1.595e6"), "vehicle.stifness_N_m"),
        (("speed_kmh = 100.0", "speed_kmh = -5.0"), "vehicle.speed_kmh"),
        (('profile = "smooth"', 'profile = "iso8608"'), "road"),
        (("stations_m = [12.5]", "stations_m = [40.0]"), "stations_m"),
    ],
)
def test_bad_scenario_is_one_line_exit_2_nothing_written(tmp_path, capsys, edit, needle):
    """Reference: COMMON.md error standard — one line naming the key, exit 2, no output."""
    scn = tmp_path / "bad.toml"
    scn.write_text(SPEC_EXAMPLE.read_text().replace(*edit))
    out = tmp_path / "out"
    assert main(["simulate", str(scn), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error:") and needle in err
    assert "Traceback" not in err
    assert not out.exists()
    assert not any(p.name.startswith(".simulate-") for p in tmp_path.iterdir())


def test_measured_profile_from_workbook(tmp_path):
    """Reference: the workbook's profile sheet read independently with openpyxl (pandas):
    the road under the wheels equals the surveyed elevations (mm -> m) at the surveyed
    chainages within 0.1 mm (the survey is resampled on the 0.02 m road grid), and the run
    writes the spec columns."""
    from fe_update.scenario import prepare

    scn = tmp_path / "measured.toml"
    scn.write_text(
        f'[bridge]\nmodel = "{ROOT / "models" / "example_bridge.toml"}"\nmodes = 6\n'
        f'[vehicle]\nfile = "{ROOT / "vehicles" / "heavy_two_axle_truck.toml"}"\n'
        f'speed_kmh = 40.0\n[road]\nprofile = "measured"\n'
        f'workbook = "{ROOT / "field_data" / "example_bridge.xlsx"}"\n'
        f"[output]\nstations_m = [12.0]\nplots = false\n"
    )
    sheet = pd.read_excel(ROOT / "field_data" / "example_bridge.xlsx", sheet_name="profile",
                          engine="openpyxl")
    road = prepare(scn).stepper.road
    x = sheet["chainage_m"].to_numpy()
    inside = (x >= road.x_m[0]) & (x <= road.x_m[-1])
    left = "left_mm" if "left_mm" in sheet else "elevation_mm"  # a two-track survey: track 0
    np.testing.assert_allclose(road.elevation(0, x[inside])[0],
                               sheet[left].to_numpy()[inside] * 1e-3, atol=1e-4, rtol=0)
    assert main(["simulate", str(scn), "--out", str(tmp_path / "m")]) == 0
    cols = pd.read_csv(tmp_path / "m" / "response.csv").columns.tolist()
    assert cols == ["time_s", "disp_m_x12.0", "vel_m_s_x12.0", "acc_m_s2_x12.0",
                    "contact_N_front", "contact_N_rear"]
