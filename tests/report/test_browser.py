"""Every HTML report opened in headless Chromium (Debian's ``chromium``, installed by
tools/setup.sh): every image decodes, no console error, the page fits the screen's width and
a size budget, and a screenshot of the first screen is saved beside the report."""

import struct
from pathlib import Path

import numpy as np
import pytest

from fe_update.report import browser

pytestmark = pytest.mark.slow

#: budgets of a report page: file size (bytes) and rendered height (CSS px)
MAX_BYTES = 4_000_000
MAX_HEIGHT_PX = 40_000


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


def _check(html: Path) -> browser.PageCheck:
    if browser.find_chromium() is None:
        pytest.fail("chromium is not installed: run tools/setup.sh (apt-get install chromium)")
    c = browser.check_page(html)
    n_img = html.read_text(encoding="utf-8").count("<img ")
    assert len(c.images) == n_img > 0
    assert c.broken_images == []
    assert c.errors == []
    assert c.width_px <= browser.VIEWPORT[0], "the page is wider than the screen"
    assert c.height_px <= MAX_HEIGHT_PX and c.file_bytes <= MAX_BYTES
    assert c.screenshot == html.with_name("screenshot.png")
    assert _png_size(c.screenshot) == browser.VIEWPORT
    return c


def test_the_check_sees_a_broken_page(tmp_path):
    """Reference: a page made broken on purpose (an undecodable image, a console error, an
    exception) - the check must report all three."""
    page = tmp_path / "bad.html"
    page.write_text('<html><body><img alt="x" src="data:image/png;base64,AAAA">'
                    '<script>console.error("boom"); nosuchfunction();</script></body></html>')
    c = browser.check_page(page)
    assert len(c.broken_images) == 1
    assert any("boom" in e for e in c.errors) and any("exception" in e for e in c.errors)


def test_update_report_in_the_browser(update_result):
    _, paths = update_result
    _check(paths["html"])


def test_identification_report_in_the_browser(tmp_path):
    from fe_update.report.identify import write_report

    folder = write_report(_identification_result(), tmp_path / "id")
    _check(folder / "report.html")


def test_daf_report_in_the_browser(tmp_path):
    from fe_update.daf.studies import run_study
    from fe_update.daf.study_file import load_study
    from fe_update.report.daf import write_report
    from tests.daf.test_cli import SMOOTH

    study = tmp_path / "s.toml"
    study.write_text(SMOOTH)
    folder = write_report(run_study(load_study(study)), tmp_path / "daf")
    _check(folder / "report.html")


def test_oma_report_in_the_browser(tmp_path):
    from fe_update.oma import identify_modes, simulate_ambient
    from fe_update.report.oma import write_report
    from fe_update.workbook import Record
    from tests.oma._systems import deck_shapes

    s = deck_shapes()
    phi = np.array([s["bending 1"], s["torsion 1"], s["bending 2"]])
    t, acc = simulate_ambient(np.array([4.0, 9.0, 13.0]), np.full(3, 0.02), phi, 240.0, 50.0,
                              np.random.default_rng(4))
    ids = tuple(f"S{i}" for i in range(phi.shape[1]))
    result = identify_modes(Record(sheet="ambient", time_s=t, data=acc, sensor_ids=ids,
                                   sampling_rate_hz=50.0))
    xy = np.array([[x, y] for y in (-1.5, 1.5) for x in np.linspace(0.1, 0.9, 4) * 20.0])
    folder = write_report(result, xy, tmp_path / "oma")
    _check(folder / "report.html")


def _identification_result():
    """An identification result with the shapes of a real one (the page is under test)."""
    from fe_update.identify.result import IdentificationResult

    n, t = 400, np.linspace(0.0, 2.0, 400)
    names = ("front_sprung_mass_kg", "rear_sprung_mass_kg", "front_suspension_N_m")
    mean = np.array([5400.0, 11000.0, 1.2e6])
    wave = np.sin(2 * np.pi * 3 * t)[:, None]
    return IdentificationResult(
        run_id="R1", vehicle_model=1, names=names, aliases=("ms1", "ms2", "ks1"), mean=mean,
        std=0.02 * mean, ci95=np.vstack([0.96 * mean, 1.04 * mean]), prior_lower=0.5 * mean,
        prior_upper=1.5 * mean, fixed={"front_unsprung_mass_kg": 600.0}, time_s=t,
        history_mean=np.tile(mean, (n, 1)), history_std=np.tile(0.05 * mean, (n, 1)),
        ess=np.linspace(1000, 300, n), resampled=np.arange(n) % 50 == 0, log_likelihood=-12.0,
        noise_std_m_s2=np.array([0.01]), sensor_ids=("A1",), measured_acc_m_s2=0.1 * wave,
        predicted_acc_m_s2=0.095 * wave, wheel_labels=("front", "rear"),
        contact_force_N=np.tile([60e3, 120e3], (n, 1)) + 5e3 * wave,
        static_wheel_load_N=np.array([60e3, 120e3]), n_particles=1000, seed=0)
