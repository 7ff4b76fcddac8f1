"""Property-based tests (Hypothesis) of every input file around the shipped examples.

Each example is a shipped model, scenario, vehicle or study file with one or two mutations:
a value of the wrong type (string, bool, array, table), a non-finite number, an
out-of-range number (negative, zero, 1e-300, 1e300, huge integers), a missing key or an
unknown key. The property (issue 13): the command either succeeds and writes its output, or
exits with code 2 and one line on stderr that names an input file, and then leaves nothing
behind. The examples are derandomised (the same ones on every run: the suite is a
regression test, not a lottery); the failures found while writing this file are kept below
as explicit cases (``CORPUS``).

Work limits keep every example fast: ``--max-memory-gb 0.25 --max-steps 3e6`` turn an
absurd but valid size into a quick, one-line refusal (which the property accepts).
"""

from __future__ import annotations

import contextlib
import copy
import math
import os
import shutil
import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, assume, currently_in_test_context, event, given, settings
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument

from fe_update.cli import main

ROOT = Path(__file__).resolve().parents[2]
LIMITS = ["--max-memory-gb", "0.25", "--max-steps", "3e6"]
#: examples per file kind (CI: 40; explore with FE_UPDATE_HYPOTHESIS_EXAMPLES=1000 and
#: FE_UPDATE_HYPOTHESIS_RANDOM=1 for fresh examples)
EXAMPLES = int(os.environ.get("FE_UPDATE_HYPOTHESIS_EXAMPLES", "40"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, database=None,
                    derandomize=not os.environ.get("FE_UPDATE_HYPOTHESIS_RANDOM"),
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])

#: replacement values of the wrong type or out of range
HOSTILE_VALUES = st.one_of(
    st.sampled_from([math.inf, -math.inf, math.nan, 0, 0.0, -1, -1.0, 1e-300, 1e300,
                     2**63, -(2**63), 10**30, True, False, "", "x", "1e3", "\x00", [], [1.0],
                     {}, {"a": 1}]),
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.text(max_size=5),
)


def _leaves(data, prefix=()) -> list[tuple]:
    """Paths of every value of a TOML document (tables recursed, list items included)."""
    out = []
    items = data.items() if isinstance(data, dict) else enumerate(data)
    for key, value in items:
        path = (*prefix, key)
        if isinstance(value, dict):
            out.append(path)
            out += _leaves(value, path)
        elif isinstance(value, list):
            out.append(path)
            if value and not isinstance(value[0], dict):
                out += [(*path, i) for i in range(len(value))]
            else:
                out += [p for i, v in enumerate(value) for p in _leaves(v, (*path, i))]
        else:
            out.append(path)
    return out


def _parent(doc, path):
    node = doc
    for key in path[:-1]:
        node = node[key]
    return node


@st.composite
def mutated(draw, base: dict):
    """``base`` with one or two mutations (replace, delete, add an unknown key)."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 2))):
        paths = _leaves(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _parent(doc, path)
        kind = draw(st.sampled_from(["replace", "replace", "replace", "scale", "delete",
                                     "unknown"]))
        value = parent[path[-1]]
        if kind == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
            # a plausible other value of the same type: the success path is exercised too
            factor = draw(st.floats(0.5, 2.0))
            parent[path[-1]] = type(value)(value * factor) if value else value
        elif kind in ("replace", "scale"):  # a copy: sampled lists and tables are shared
            parent[path[-1]] = copy.deepcopy(draw(HOSTILE_VALUES))
        elif kind == "delete":
            del parent[path[-1]]
        else:
            table = parent if isinstance(parent, dict) else doc
            table[draw(st.sampled_from(["typo", "E_pa", "speed", "sample", "x"]))] = 1.0
    return doc


def _write(doc: dict, path: Path) -> None:
    """Write ``doc`` as TOML; an example TOML cannot hold (e.g. a NUL in a key) is not one."""
    try:
        path.write_text(tomli_w.dumps(doc), encoding="utf-8")
    except (TypeError, ValueError):
        assert currently_in_test_context(), "a corpus case must be writable TOML"
        assume(False)


def _check(code: int, err: str, inputs: list[Path], out: Path, leftovers: list[Path]) -> None:
    """The property: success with output, or exit 2 with one line naming an input and
    nothing left behind."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    with contextlib.suppress(InvalidArgument):  # outside @given (the corpus): no events
        event(f"exit {code}")
    if code == 0:
        assert out.exists(), "success without output"
        return
    assert code == 2, err
    assert len(lines) == 1, lines
    assert lines[0].startswith("error: ") and "Traceback" not in lines[0]
    assert any(str(p) in lines[0] for p in inputs), lines[0]
    for folder in leftovers:
        names = sorted(p.name for p in folder.iterdir() if p.name != "in")
        assert names == [], f"left behind: {names}"


def _run(capsys, argv) -> tuple[int, str]:
    capsys.readouterr()
    code = main(argv)
    return code, capsys.readouterr().err


# ---------------------------------------------------------------------------- model files
MODEL = tomllib.loads((ROOT / "models" / "example_bridge.toml").read_text())


def _single_file_case(doc: dict, tmp: Path, capsys, name: str, argv) -> None:
    """Write ``doc`` as ``in/<name>`` of a fresh folder and run ``argv(path, out)``."""
    work = tmp / "case"
    shutil.rmtree(work, ignore_errors=True)
    (work / "in").mkdir(parents=True)
    path = work / "in" / name
    _write(doc, path)
    out = work / "out"
    code, err = _run(capsys, argv(path, out))
    _check(code, err, [path], out, [work])


def _model_case(doc: dict, tmp: Path, capsys) -> None:
    _single_file_case(doc, tmp, capsys, "model.toml", lambda path, out: [
        "modal", str(path), "--modes", "3", "--json", str(out), *LIMITS])


@SETTINGS
@given(doc=mutated(MODEL))
def test_model_files(doc, tmp_path, capsys):
    _model_case(doc, tmp_path, capsys)


# ---------------------------------------------------------------------------- scenarios
YANG_YAU = tomllib.loads((ROOT / "scenarios" / "yang_yau_sprung_mass.toml").read_text())
YANG_YAU["output"]["plots"] = False  # keep each success fast


def _scenario_case(doc: dict, tmp: Path, capsys, vehicle: dict | None = None) -> None:
    work = tmp / "case"
    shutil.rmtree(work, ignore_errors=True)
    (work / "in").mkdir(parents=True)
    path = work / "in" / "scenario.toml"
    inputs = [path]
    if vehicle is not None:
        vpath = work / "in" / "truck.toml"
        _write(vehicle, vpath)
        inputs.append(vpath)
    _write(doc, path)
    out = work / "out"
    code, err = _run(capsys, ["simulate", str(path), "--out", str(out), *LIMITS])
    _check(code, err, inputs, out, [work])


@SETTINGS
@given(doc=mutated(YANG_YAU))
def test_scenario_files(doc, tmp_path, capsys):
    _scenario_case(doc, tmp_path, capsys)


TRUCK = tomllib.loads((ROOT / "vehicles" / "heavy_two_axle_truck.toml").read_text())
TRUCK_SCENARIO = {"bridge": {"type": "beam", "span_m": 20.0, "EI_Nm2": 2e10,
                             "mass_kg_m": 8000.0, "modes": 6},
                  "vehicle": {"file": "truck.toml", "speed_kmh": 60.0},
                  "output": {"stations_m": [10.0], "plots": False}}


@SETTINGS
@given(vehicle=mutated(TRUCK))
def test_vehicle_files(vehicle, tmp_path, capsys):
    _scenario_case(TRUCK_SCENARIO, tmp_path, capsys, vehicle=vehicle)


# ---------------------------------------------------------------------------- studies
STUDY = tomllib.loads((ROOT / "studies" / "response_statistics_model1.toml").read_text())


def _study_case(doc: dict, tmp: Path, capsys) -> None:
    _single_file_case(doc, tmp, capsys, "study.toml", lambda path, out: [
        "daf", str(path), "--out", str(out), "--samples", "2", "--quiet", *LIMITS])


@SETTINGS
@given(doc=mutated(STUDY))
def test_study_files(doc, tmp_path, capsys):
    _study_case(doc, tmp_path, capsys)


# ---------------------------------------------------------------------------- corpus
def _set(doc: dict, path: tuple, value) -> dict:
    doc = copy.deepcopy(doc)
    _parent(doc, path)[path[-1]] = value
    return doc


#: failures the properties found while this file was written, kept as regression cases
CORPUS = [
    ("model", ("geometry", "spans_m", 0), math.inf),
    # LinAlgError "Singular matrix" in the vehicle's static equilibrium (tracebacks)
    ("vehicle", ("vehicle", "front_tyre_N_m"), 1.8335187277475125e-208),
    ("study", ("vehicle", "front_suspension_N_m"), 1e300),
]

def _vehicle_case(doc: dict, tmp: Path, capsys) -> None:
    _scenario_case(TRUCK_SCENARIO, tmp, capsys, vehicle=doc)


RUNNERS = {"model": (MODEL, _model_case), "scenario": (YANG_YAU, _scenario_case),
           "vehicle": (TRUCK, _vehicle_case), "study": (STUDY, _study_case)}


@pytest.mark.parametrize("kind, path, value", CORPUS,
                         ids=[f"{k}:{'.'.join(map(str, p))}={v!r}" for k, p, v in CORPUS])
def test_corpus(kind, path, value, tmp_path, capsys):
    base, run = RUNNERS[kind]
    run(_set(base, path, value), tmp_path, capsys)
