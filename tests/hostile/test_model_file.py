"""Hostile bridge model files (issue 13): each is refused with one line that names the file
and the key, exit code 2, before any FE work; nothing is written."""

from __future__ import annotations

from pathlib import Path

import pytest

from fe_update.cli import main
from fe_update.errors import ModelError
from fe_update.fe.modal import modal_analysis
from fe_update.model import load_model, parse_model

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "example_bridge.toml"

#: (id, old text, new text, words the one line must hold)
CASES = [
    ("span_inf", "spans_m = [24.0]", "spans_m = [inf]", ["geometry.spans_m[0]", "finite"]),
    ("span_nan", "spans_m = [24.0]", "spans_m = [nan]", ["geometry.spans_m[0]", "finite"]),
    ("span_huge", "spans_m = [24.0]", "spans_m = [1e9]", ["geometry.spans_m[0]", "1000000000"]),
    ("deck_E_inf", "E_Pa = 2.6e10", "E_Pa = inf", ["deck.E_Pa", "inf", "finite"]),
    ("deck_E_tiny", "E_Pa = 2.6e10", "E_Pa = 1e-300", ["deck.E_Pa", "1e-300"]),
    ("no_mass", "density_kg_m3 = 2450\nadded_mass_kg_m2 = 120",
     "density_kg_m3 = 0\nadded_mass_kg_m2 = 0", None),  # girder density zeroed below
    ("eps_million", "elements_per_span = 24", "elements_per_span = 1000000",
     ["mesh.elements_per_span", "1000000"]),
    ("wide_deck", "deck_width_m = 9.0", "deck_width_m = 1e5", ["geometry.deck_width_m"]),
    ("girders_bool", "girder_count = 4", "girder_count = true",
     ["geometry.girder_count", "= true", "a boolean is not a number", "integer"]),
    ("thickness_bool", "thickness_m = 0.20", "thickness_m = false",
     ["deck.thickness_m", "= false", "a boolean is not a number"]),
    ("girders_float", "girder_count = 4", "girder_count = 4.5", ["geometry.girder_count"]),
    ("girders_string", "girder_count = 4", 'girder_count = "4"', ["geometry.girder_count"]),
    ("name_nul", 'name = "example_bridge"', 'name = "a\\u0000b"', ["name", "file name"]),
    ("name_slash", 'name = "example_bridge"', 'name = "../../etc"', ["name", "file name"]),
    ("name_empty", 'name = "example_bridge"', 'name = ""', ["name"]),
    ("name_dots", 'name = "example_bridge"', 'name = ".."', ["name", "file name"]),
    ("name_number", 'name = "example_bridge"', "name = 7", ["name", "7"]),
    ("spans_table", "spans_m = [24.0]", "spans_m = 24.0", ["geometry.spans_m"]),
    ("deck_not_table", "[deck]\n", "deck = 3\n[deckx]\n", ["deck"]),
    ("bound_unphysical", "lower = 2.0e8", "lower = -1.0",
     ["bearings.vertical_N_m", "physical range"]),
    ("bound_inf", "upper = 3.4e10", "upper = inf", ["upper", "finite"]),
    ("seed_negative", "seed = 1", "seed = -3", ["update.seed", "-3"]),
    ("too_many_spans", "spans_m = [24.0]", "spans_m = [" + "1.0, " * 200 + "1.0]",
     ["geometry.spans_m"]),
    ("unknown_key", "[mesh]\n", "[mesh]\nelements_per_spam = 3\n", ["mesh.elements_per_spam"]),
]


def _write(tmp_path: Path, old: str, new: str) -> Path:
    text = EXAMPLE.read_text()
    assert old in text, old
    text = text.replace(old, new, 1)
    if new.startswith("density_kg_m3 = 0"):
        text = text.replace("density_kg_m3 = 2450", "density_kg_m3 = 0")
    path = tmp_path / "in" / "model.toml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(text)
    return path


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_hostile_model_is_one_line_naming_file_and_key(case, tmp_path, capsys):
    _, old, new, words = case
    path = _write(tmp_path, old, new)
    out = tmp_path / "modes.json"
    assert main(["modal", str(path), "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    assert err[0].startswith(f"error: {path}: "), err[0]
    for word in words or ["no mass", "density"]:
        assert word in err[0], err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


@pytest.mark.parametrize("raw, words", [
    (b'name = "\xff\xfe"\n', ["not UTF-8"]),
    (b"\xef\xbb\xbfname = 1\n", ["not valid TOML"]),  # a BOM: tomllib refuses it
    (b"name = \"x\"\n" * 2, ["not valid TOML"]),
    (b"\x00" * 64, ["not valid TOML"]),
])
def test_model_file_that_is_not_toml_text(raw, words, tmp_path, capsys):
    path = tmp_path / "m.toml"
    path.write_bytes(raw)
    assert main(["modal", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: ")
    assert all(w in err[0] for w in words), err[0]


def test_update_bounds_must_contain_the_starting_value(tmp_path, capsys, monkeypatch):
    """A cross-field check of the updating run (not of the file: a model used for a modal
    analysis may carry bounds written for other values)."""
    monkeypatch.chdir(ROOT)
    path = _write(tmp_path, "lower = 1.8e10", "lower = 2.7e10")
    assert main(["modal", str(path), "--modes", "2"]) == 0
    capsys.readouterr()
    assert main(["update", "--model", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: ")
    assert "deck.E_Pa" in err[0] and "outside the bounds" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


def test_a_model_path_that_is_a_folder(tmp_path, capsys):
    assert main(["modal", str(tmp_path)]) == 2
    assert "is not a file" in capsys.readouterr().err


def test_a_single_girder_names_the_key_not_the_bearings():
    """The spec allows one girder, but on one bearing per support line the bridge turns
    freely about the bearing line: a mechanism, reported by the key that causes it."""
    data = load_model(EXAMPLE).model_dump(exclude_none=True)
    data["geometry"].update(girder_count=1, girder_spacing_m=0.0)
    model = parse_model(data)
    with pytest.raises(ModelError, match="geometry.girder_count = 1") as info:
        modal_analysis(model, 6)
    assert "example_bridge" in str(info.value) and "[bearings]" not in str(info.value)


def test_all_shipped_models_still_load():
    for path in sorted((ROOT / "models").glob("*.toml")):
        assert load_model(path).name == path.stem
