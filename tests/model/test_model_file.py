"""Model file contract (shared/spec/bridge-model.md): unknown keys, missing keys and
out-of-range values are one-line InputErrors naming the key and the value; the CLI exits 2;
load -> dumps -> load is the identity."""

import tomllib
from pathlib import Path

import pytest

from fe_update.cli import main
from fe_update.errors import InputError
from fe_update.model import dumps_model, load_model, parse_model

ROOT = Path(__file__).resolve().parents[2]
MODELS = [ROOT / "models" / "example_bridge.toml", ROOT / "models" / "two_span_bridge.toml",
          ROOT / "models" / "three_span_benchmark.toml"]
EXAMPLE = MODELS[0]


def _edit(tmp_path, old: str, new: str) -> Path:
    text = EXAMPLE.read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    return path


BAD = [
    # (old text, new text, words the message must contain)
    ("thickness_m = 0.20", "thickness_m = 0.20\nthicknes_m = 0.3",
     ["unknown key", "deck.thicknes_m", "0.3"]),
    ("deck_width_m = 9.0\n", "", ["required key", "geometry.deck_width_m", "missing"]),
    ("thickness_m = 0.20", "thickness_m = -0.20", ["deck.thickness_m", "-0.2"]),
    ("poisson = 0.2\ndensity_kg_m3 = 2450\nadded", "poisson = 0.5\ndensity_kg_m3 = 2450\nadded",
     ["deck.poisson", "0.5"]),
    ("girder_spacing_m = 2.4", "girder_spacing_m = 3.5",
     ["geometry.girder_spacing_m", "3.5", "does not fit the deck"]),
    ("spans_m = [24.0]", "spans_m = [24.0, -3.0]", ["geometry.spans_m[1]", "-3.0"]),
]


@pytest.mark.parametrize("old, new, words", BAD, ids=["unknown", "missing", "negative_t",
                                                      "poisson", "spacing", "span"])
def test_bad_model_is_one_line_input_error(tmp_path, old, new, words):
    path = _edit(tmp_path, old, new)
    with pytest.raises(InputError) as info:
        load_model(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(path))
    for word in words:
        assert word in msg, msg


@pytest.mark.parametrize("old, new, words", BAD[:3], ids=["unknown", "missing", "negative_t"])
def test_bad_model_cli_exit_2(tmp_path, capsys, old, new, words):
    path = _edit(tmp_path, old, new)
    assert main(["modal", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err
    for word in words:
        assert word in err


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_round_trip(path):
    """load -> dumps -> parse gives an equal model; the values are the file's literals."""
    model = load_model(path)
    again = parse_model(tomllib.loads(dumps_model(model)))
    assert again == model
    raw = tomllib.loads(path.read_text())
    assert again.deck.thickness_m == raw["deck"]["thickness_m"]
    assert again.geometry.spans_m == raw["geometry"]["spans_m"]


def test_modal_cli_prints_no_negative_zero(capsys):
    """Reference: symmetry. The example's sensors at midspan (x = 12 m of its 24 m) sit on a
    node of every antisymmetric mode (bending 2, ...), so their ordinates there are zero to
    the printed digits; they read "0.0000" (five of them read "-0.0000")."""
    root = Path(__file__).resolve().parents[2]
    assert main(["modal", str(root / "models" / "example_bridge.toml"), "--sensors",
                 str(root / "field_data" / "example_bridge.xlsx")]) == 0
    out = capsys.readouterr().out
    assert "-0.0000" not in out and " 0.0000" in out
