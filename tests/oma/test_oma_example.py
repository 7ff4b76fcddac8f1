"""OMA of the shipped example workbooks against their truth files (independent data).

Reference: ``field_data/<bridge>.truth.json``. The ambient records were made by
:mod:`fe_update.examples.ambient`: traffic crossing the TRUE bridge on a mesh twice as fine
as the model file's, with all its modes below 100 Hz, per-mode damping, +-2 % sensor gains,
the logger's anti-alias filter and 5 % noise. The OMA is guided by the NOMINAL model file
(the engineer's model, not the truth), as ``fe-update oma --model`` and the updating do.

Target (issue 12, item 6): every true mode of a family vertical sensors see below 30 Hz is
found, or the miss has a stated reason that the stabilisation diagram confirms: at most a few
poles resemble the TRUE shape there (the mode is not in the record).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from fe_update.fe.modal import mac_matrix
from fe_update.model import load_model
from fe_update.oma import fe_guide, guide_report, identify_modes
from fe_update.oma.selection import complex_mac_matrix
from fe_update.workbook import Record, read_workbook

ROOT = Path(__file__).resolve().parents[2]
BRIDGES = ("example_bridge", "two_span_bridge")
F_MAX = 30.0

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module", params=BRIDGES)
def identified(request):
    book = ROOT / "field_data" / f"{request.param}.xlsx"
    wb = read_workbook(book)
    guide = fe_guide(load_model(ROOT / "models" / f"{request.param}.toml"), wb.sensor_xy,
                     max_hz=40.0)
    res = identify_modes(wb.ambient, guide_frequencies_hz=guide.frequencies_hz,
                         guide_shapes=guide.shapes)
    truth = json.loads(book.with_suffix(".truth.json").read_text())
    return request.param, res, guide, truth


def _visible(truth):
    t = truth["modes"]
    f = np.array(t["frequencies_hz"])
    return [i for i, d in enumerate(t["descriptions"])
            if d.startswith(("vertical bending", "torsion")) and f[i] < F_MAX]


def _match(res, truth, i):
    """Identified mode matching true mode i (MAC > 0.85 within 3 %), or -1."""
    t = truth["modes"]
    f_true = t["frequencies_hz"][i]
    mac = mac_matrix(res.shapes, np.array(t["shapes_at_sensors"][i])[None, :])[:, 0]
    ok = (mac > 0.85) & (np.abs(res.frequencies_hz / f_true - 1) < 0.03)
    return int(np.argmax(np.where(ok, mac, -1))) if ok.any() else -1


def test_visible_modes_below_30_hz_found_or_absent_from_the_record(identified):
    """Each visible true mode below 30 Hz: found within 1 % in frequency (traffic excitation
    of 300 s scatters SSI frequencies by a few tenths of a per cent), or missing from the
    stabilisation diagram itself (fewer than 5 model orders hold a pole within 3 % whose
    shape has MAC >= 0.7 with the TRUE shape). At least 80 % of them must be found."""
    name, res, _, truth = identified
    t = truth["modes"]
    s = res.stabilisation
    found = []
    for i in _visible(truth):
        j = _match(res, truth, i)
        if j >= 0:
            found.append(i)
            assert abs(res.frequencies_hz[j] / t["frequencies_hz"][i] - 1) < 0.01, \
                (name, t["descriptions"][i])
            continue
        near = s.physical & (np.abs(s.frequencies_hz / t["frequencies_hz"][i] - 1) < 0.03)
        mac = complex_mac_matrix(s.shapes[near], np.array(t["shapes_at_sensors"][i])[None])
        orders = np.unique(s.orders[near][mac[:, 0] >= 0.7])
        assert orders.size < 5, (name, t["descriptions"][i], orders.size)
    assert len(found) >= 0.8 * len(_visible(truth)), (name, len(found))


def test_close_modes_one_to_three_percent_apart_are_separated(identified):
    """Reference: pairs of visible true modes 1-3 % apart below 30 Hz (example: bending 5 and
    torsion 5, 1.5 %; two-span: bending 5 and torsion 3, 2.4 %). Both of each pair are found
    as two modes, with the shape of each (MAC > 0.85)."""
    name, res, _, truth = identified
    t = truth["modes"]
    f = np.array(t["frequencies_hz"])
    vis = _visible(truth)
    pairs = [(a, b) for a in vis for b in vis if a < b and 0.01 <= f[b] / f[a] - 1 <= 0.03]
    assert pairs, name
    for a, b in pairs:
        ja, jb = _match(res, truth, a), _match(res, truth, b)
        assert ja >= 0 and jb >= 0 and ja != jb, (name, t["descriptions"][a], t["descriptions"][b])


def test_guide_report_names_every_miss(identified):
    """Every FE guide mode below 30 Hz is either matched or has a reason; a mode the guide
    recovered is marked as such."""
    _, res, guide, _ = identified
    rows = [r for r in guide_report(res, guide) if r["fe_hz"] < F_MAX]
    assert rows
    for r in rows:
        assert (r["measured"] >= 0) != bool(r["reason"])


def _found(res, truth) -> int:
    t = truth["modes"]
    hits = 0
    for i in _visible(truth):
        j = _match(res, truth, i)
        if j >= 0:
            assert abs(res.frequencies_hz[j] / t["frequencies_hz"][i] - 1) < 0.01
            hits += 1
    return hits


def test_guide_recovers_modes_the_automatic_selection_misses_on_short_records():
    """With 15 minutes every visible mode below 30 Hz is found without help; on the three
    5-minute excerpts of the example's record the automatic selection misses some (measured:
    bending 3, bending 5, torsion 5 in the first, bending 3 in the third). With the FE guide
    each excerpt gives at least as many correct modes (within 1 %, MAC > 0.85 with the TRUE
    shape), and at least two more in all."""
    book = ROOT / "field_data" / "example_bridge.xlsx"
    wb = read_workbook(book)
    truth = json.loads(book.with_suffix(".truth.json").read_text())
    guide = fe_guide(load_model(ROOT / "models" / "example_bridge.toml"), wb.sensor_xy,
                     max_hz=40.0)
    a = wb.ambient
    plain = guided = 0
    for start in range(0, a.n_samples - 29_999, 30_000):
        part = Record("ambient", a.time_s[start:start + 30_000], a.data[start:start + 30_000],
                      a.sensor_ids, a.sampling_rate_hz)
        n_plain = _found(identify_modes(part), truth)
        n_guided = _found(identify_modes(part, guide_frequencies_hz=guide.frequencies_hz,
                                         guide_shapes=guide.shapes), truth)
        assert n_guided >= n_plain
        plain, guided = plain + n_plain, guided + n_guided
    assert guided >= plain + 2


def test_longitudinal_mode_not_reported(identified):
    """A longitudinal mode has (almost) no vertical motion at the sensors."""
    _, res, _, truth = identified
    t = truth["modes"]
    lon = [f for f, d in zip(t["frequencies_hz"], t["descriptions"])
           if d.startswith("longitudinal") and f < F_MAX]
    assert lon
    for f in lon:
        assert np.all(np.abs(res.frequencies_hz / f - 1) > 0.005)


def test_cli_pairs_each_mode_with_the_fe_mode_of_its_true_shape(tmp_path, capsys):
    """Reference: ``field_data/example_bridge.truth.json`` (the TRUE bridge on a mesh twice
    as fine). ``fe-update oma --model`` with the NOMINAL model pairs every identified mode
    that matches a true vertical mode with the FE mode of the same family and order
    ("vertical bending 2" with "vertical bending 2"), within 25 % in frequency: the window
    keeps bending 2 (13.2 Hz) from an FE mode at 48.9 Hz whose shape looks alike at 12
    sensors. Every such mode has a partner: the FE modes reach the top of the band."""
    from fe_update.cli import main

    book = ROOT / "field_data" / "example_bridge.xlsx"
    out = tmp_path / "modes.json"
    assert main(["oma", str(book), "--model", str(ROOT / "models" / "example_bridge.toml"),
                 "--json", str(out)]) == 0
    assert "no FE partner" not in capsys.readouterr().out
    data = json.loads(out.read_text())
    truth = json.loads(book.with_suffix(".truth.json").read_text())
    t = truth["modes"]

    class Identified:  # the fields _match reads
        frequencies_hz = np.array(data["frequencies_hz"])
        shapes = np.array(data["shapes"])

    partner = {p["mode"]: p for p in data["fe_pairing"]}
    checked = 0
    for i in _visible(truth):
        j = _match(Identified, truth, i)
        if j < 0:
            continue
        assert j in partner, (t["descriptions"][i], Identified.frequencies_hz[j])
        assert partner[j]["fe_description"] == t["descriptions"][i], (j, partner[j])
        assert abs(Identified.frequencies_hz[j] / partner[j]["fe_frequency_hz"] - 1) <= 0.25
        checked += 1
    assert checked >= 8
