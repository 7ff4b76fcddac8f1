"""The work budget (issue 13): estimates are upper bounds of what the job really needs, and a
job past the limit is refused in one line that gives the estimate, before it starts."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import scipy.sparse.linalg as sla

from fe_update import budget
from fe_update.cli import main
from fe_update.fe.bridge import build_bridge
from fe_update.fe.size import factor_nonzeros, modal_estimate, reduced_dofs
from fe_update.model import load_model, parse_model

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "example_bridge.toml"


def _mesh(eps: int, bays: int, width: float = 9.0):
    data = load_model(EXAMPLE).model_dump(exclude_none=True)
    data["mesh"].update(elements_per_span=eps, elements_per_girder_bay=bays)
    data["geometry"]["deck_width_m"] = width
    return parse_model(data)


@pytest.mark.parametrize("eps, bays, width", [(24, 2, 9.0), (96, 2, 9.0), (48, 2, 30.0),
                                              (30, 6, 20.0)])
def test_factor_estimate_bounds_the_measured_superlu_factor(eps, bays, width):
    """Reference: nnz(L) + nnz(U) of SuperLU with the ordering modal_analysis uses."""
    model = _mesh(eps, bays, width)
    bridge = build_bridge(model)
    assert reduced_dofs(model) >= bridge.n_dof >= 0.97 * reduced_dofs(model)
    A = (bridge.K + bridge.M).tocsc()
    lu = sla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    measured = lu.L.nnz + lu.U.nnz
    assert measured <= factor_nonzeros(model) <= 2.5 * measured


_PEAK = """
import json, sys
from pathlib import Path
from fe_update.fe.modal import modal_analysis
from fe_update.fe.size import modal_estimate
from fe_update.model import load_model, parse_model

def status(key):
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key):
            return int(line.split()[1]) * 1024

data = load_model(sys.argv[1]).model_dump(exclude_none=True)
data["mesh"].update(elements_per_span=int(sys.argv[2]), elements_per_girder_bay=int(sys.argv[3]))
model = parse_model(data)
Path("/proc/self/clear_refs").write_text("5")  # reset the high-water mark VmHWM to VmRSS
before = status("VmRSS")
modal_analysis(model, 10)
peak = status("VmHWM") - before
print(json.dumps({"peak": peak, "estimate": modal_estimate(model, 10).memory_bytes}))
"""


@pytest.mark.parametrize("eps, bays", [(96, 4), (200, 2)])
def test_memory_estimate_bounds_the_measured_peak(eps, bays):
    """Reference: the rise of the resident set's high-water mark (VmHWM, reset before the
    run) of a fresh process running the modal analysis."""
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(_PEAK), str(EXAMPLE),
                           str(eps), str(bays)], capture_output=True, text=True, cwd=ROOT,
                          check=True)
    got = json.loads(proc.stdout)
    assert got["peak"] <= got["estimate"] <= 4.0 * got["peak"], got


def test_a_mesh_past_the_limit_is_refused_in_one_line_with_the_estimate(tmp_path, capsys):
    text = EXAMPLE.read_text().replace("elements_per_span = 24", "elements_per_span = 5000")
    path = tmp_path / "fine.toml"
    path.write_text(text)
    assert main(["modal", str(path), "--max-memory-gb", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"error: {path}: ") and "5001 x 9 deck stations" in err[0]
    assert "needs about" in err[0]
    assert "limit of 1.0 GiB" in err[0] and "--max-memory-gb" in err[0]
    est = modal_estimate(load_model(path), 10).memory_bytes
    assert f"{est / 2**30:.1f} GiB" in err[0]


def test_a_raised_limit_lets_the_job_start():
    model = _mesh(24, 2)
    need = modal_estimate(model, 10).memory_bytes
    with budget.limits(memory_gb=0.5 * need / 2**30), pytest.raises(budget.BudgetError):
        budget.require(modal_estimate(model, 10))
    with budget.limits(memory_gb=2 * need / 2**30):
        budget.require(modal_estimate(model, 10))
    assert budget.current() == budget.Limits()  # restored


@pytest.mark.parametrize("value", [0.0, -1.0, float("inf"), float("nan")])
def test_limits_must_be_positive_and_finite(value):
    with pytest.raises(budget.InputError), budget.limits(memory_gb=value):
        pass


def test_steps_limit():
    est = budget.Estimate("a passage", memory_bytes=1.0, steps=2e9, hint="raise dt_s")
    with pytest.raises(budget.BudgetError, match=r"2,000,000,000 time steps.*1,000,000,000"):
        budget.require(est)
    with budget.limits(steps=3e9):
        assert budget.require(est) is est


def test_nan_estimates_are_refused():
    with pytest.raises(budget.BudgetError):
        budget.require(budget.Estimate("x", memory_bytes=float("nan")))


def test_format():
    assert budget.format_bytes(1.5 * 2**40) == "1.5 TiB"
    assert budget.format_bytes(3 * 2**20) == "3.0 MiB"
    assert budget.array_bytes(1e6, 1e6) == 8e12


def test_update_model_refuses_an_identification_too_large_before_the_updating(tmp_path, capsys,
                                                                            monkeypatch):
    """The identification comes after minutes of updating: its budget is checked first."""
    import time

    from fe_update.cli.main_job import main as main_job

    monkeypatch.chdir(ROOT)
    t0 = time.process_time()
    assert main_job(["--particles", "200000", "--out", str(tmp_path / "out"),
                     "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "identifying run 'R1' (200,000 particles" in err[0]
    assert "needs about" in err[0] and err[0].startswith("error: field_data/example_bridge.xlsx")
    assert time.process_time() - t0 < 20  # no FE run was started (the updating takes ~25 s)
    assert list(tmp_path.iterdir()) == []


_DAF_PEAK = """
import json, sys
from pathlib import Path
import numpy as np
from fe_update.daf import cells
from fe_update.daf.budget import study_estimate
from fe_update.daf.study_file import load_study, parse_study
from fe_update.scenario.budget import BASE_BYTES

def status(key):
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key):
            return int(line.split()[1]) * 1024

cells.MEMORY_BUDGET_BYTES = float(sys.argv[2])  # a small budget: the cell runs in chunks
truck = load_study(Path(sys.argv[1]) / "studies" / "span_speed_model1.toml").vehicle.model_dump()
study = parse_study({
    "study": {"type": "response_statistics", "samples": int(sys.argv[3]), "seed": 1},
    "bridge": {"span_m": 20.0, "EI_Nm2": 2.0e10, "mass_kg_m": 8.0e3, "modes": 4},
    "vehicle": {k: v for k, v in truck.items() if v is not None},
    "road": {"class": "B", "approach_m": 5.0, "band_cycles_m": [0.05, 1.0], "dx_m": 0.1},
    "solver": {"f_cap_hz": 20.0, "min_steps": 100}})
Path("/proc/self/clear_refs").write_text("5")  # reset the high-water mark VmHWM to VmRSS
before = status("VmRSS")
cells.run_cell(study, np.random.default_rng(3), keep_response=True)
peak = status("VmHWM") - before
est = study_estimate(study, 1).memory_bytes - BASE_BYTES
print(json.dumps({"peak": peak, "estimate": est}))
"""


@pytest.mark.parametrize("budget_mb, samples", [(8, 3000), (32, 600)])
def test_daf_estimate_bounds_a_chunked_cell(budget_mb, samples):
    """Reference: the rise of VmHWM (reset before the run) of a fresh process running one
    DAF cell whose samples stream in chunks of ``budget_mb`` of history. The estimate took
    every sample as one batch, so ``--samples 100000`` was refused at 110 GiB; it now takes
    one chunk, and still bounds the measured peak (within 8 x of it)."""
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(_DAF_PEAK), str(ROOT),
                           str(budget_mb * 1e6), str(samples)], capture_output=True, text=True,
                          cwd=ROOT, check=True)
    got = json.loads(proc.stdout)
    assert got["peak"] <= got["estimate"] <= 8.0 * got["peak"], got
