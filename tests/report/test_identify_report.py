"""The identification report of the default (SMC) method: every file, the fit sheet, the
item-8 plots and the plain verdict (issue 11, item 8). Reference: the result object the report
is made from (the report must say what the identification found, in its own words)."""

from __future__ import annotations

import json
from html import unescape

import pandas as pd
import pytest

from fe_update.report.identify import write_report
from tests.identify.test_identify_vehicle import short_case


def test_smc_report_has_fit_prior_posterior_and_predictive_band(tmp_path):
    res = short_case(seed=11, method="smc")
    write_report(res, tmp_path)
    for name in ("report.xlsx", "report.html", "identification.json", "prior_posterior.png",
                 "residuals.png", "acceleration_fit.png", "ess.png"):
        assert (tmp_path / name).is_file(), name
    sheets = pd.read_excel(tmp_path / "report.xlsx", sheet_name=None, engine="calamine")
    fit = sheets["fit"]
    d = res.diagnostics
    assert list(fit["sensor"]) == list(res.sensor_ids)
    assert list(fit["residual_rms_m_s2"]) == pytest.approx(list(d.residual_rms), rel=1e-9)
    acc = sheets["acceleration"]
    sid = res.sensor_ids[0]
    assert (acc[f"band95_low_{sid}"] <= acc[f"band95_high_{sid}"]).all()
    assert len(sheets["progressive"]) == res.ess.size
    html = unescape((tmp_path / "report.html").read_text())
    assert d.verdict in html and "What it assumed" in html
    # the smc prior columns are its quantiles (a 95 % high above a "prior high" read as a bug)
    assert "prior 2.5 %" in html and "prior 97.5 %" in html and "prior high" not in html
    # the run details' std per sensor is the error model's estimate, not the logger noise,
    # and the xlsx says what its prior columns hold
    sid = res.sensor_ids[0]
    assert f"estimated error std at {sid}" in html and f"noise std at {sid}" not in html
    info = dict(zip(sheets["info"].iloc[:, 0], sheets["info"].iloc[:, 1]))
    assert info[f"noise_std_m_s2_{sid}"] == pytest.approx(d.sigma_hat[0], rel=1e-9)
    assert info["prior_columns"] == "the prior's 2.5 % and 97.5 % quantiles"
    assert "prior_lower / prior_upper" not in html  # the page's headers say it
    doc = json.loads((tmp_path / "identification.json").read_text())
    assert doc["method"] == "smc" and doc["fit"]["verdict"] == d.verdict



def test_stated_choices_read_in_words_on_the_page_and_by_key_in_the_json(tmp_path):
    """Reference: the report's parameter words (written by hand). A stated choice that names
    a parameter by key reads in words on the page; identification.json keeps the key."""
    import dataclasses

    res = short_case(seed=11, method="smc")
    key = next(n for n in res.names if n.endswith("_suspension_N_m"))
    res = dataclasses.replace(res, choices=res.choices + (f"(most: {key})",))
    write_report(res, tmp_path)
    page = unescape((tmp_path / "report.html").read_text())
    axle = key.split("_")[0]
    assert f"(most: {axle} suspension stiffness" in page and f"(most: {key})" not in page
    assert f"(most: {key})" in json.loads((tmp_path / "identification.json").read_text())[
        "choices"]
