"""SIGINT and SIGTERM stop every command cleanly (issue 13, "Signals").

Each case starts the real command in a subprocess, sends a real signal to its main process at
a chosen moment and checks the contract: worker processes terminated, no /dev/shm folder of
joblib left, the temporary folder removed, an earlier output left intact, exit code 128 + the
signal number (130 for SIGINT, 143 for SIGTERM) and exactly one line on stderr after the
progress lines saying the run was interrupted.
"""

from __future__ import annotations

import signal
import textwrap
from pathlib import Path

import pytest

from fe_update.outputs import LOCK_SUFFIX, MARKER, staged_folder
from tests.hostile import _proc

ROOT = _proc.ROOT
UPDATE = ["update_model.py", "--skip-identify", "--jobs", "2", "--rounds", "1"]


def _earlier_output(out: Path) -> None:
    with staged_folder(out) as tmp:
        (tmp / "old.txt").write_text("an earlier report")


def _assert_old_output_intact(out: Path) -> None:
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "old.txt"])
    assert (out / "old.txt").read_text() == "an earlier report"


def _assert_nothing_else(folder: Path, names: list[str]) -> None:
    """No temporary folder (.X.tmp-*), moved-aside folder or lock file is left."""
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)


def _last_line(outcome: _proc.Outcome) -> str:
    return outcome.stderr_lines[-1]


def _assert_interrupted(outcome: _proc.Outcome, signum: int) -> None:
    assert outcome.returncode == 128 + signum, outcome.stderr[-2000:]
    assert "Traceback" not in outcome.stderr
    line = _last_line(outcome)
    assert line.startswith(f"interrupted ({signal.Signals(signum).name})"), line
    # progress lines come before; after the first "interrupted" line nothing else follows
    assert [ln for ln in outcome.stderr_lines if ln.startswith("interrupted")] == [line]


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_update_model_stopped_during_the_parallel_fe_runs(tmp_path, signum):
    """The issue's case: a signal while loky workers run the FE design points."""
    out = tmp_path / "report"
    _earlier_output(out)
    outcome = _proc.signal_when([*UPDATE, "--out", str(out)], "FE runs: ", signum,
                                min_workers=2)
    assert len(outcome.workers_before) >= 2  # the workers were running when it was sent
    _assert_interrupted(outcome, signum)
    assert "before its outputs were written" in _last_line(outcome)
    assert outcome.workers_left == set()
    assert outcome.shm_left == []
    _assert_old_output_intact(out)
    _assert_nothing_else(tmp_path, ["report"])


def test_update_model_stopped_while_worker_processes_identify_the_runs(tmp_path):
    """SIGTERM while loky workers identify the truck runs (``update_model.py`` spreads the
    runs over ``--jobs`` workers): the workers stop, nothing is written."""
    out = tmp_path / "report"
    outcome = _proc.signal_when(["update_model.py", "--jobs", "2", "--rounds", "1", "--out",
                                 str(out)], "identifying the trucks of", signal.SIGTERM,
                                min_workers=2, delay_s=1.0)
    assert len(outcome.workers_before) >= 2
    _assert_interrupted(outcome, signal.SIGTERM)
    assert "before its outputs were written" in _last_line(outcome)
    assert outcome.workers_left == set()
    assert outcome.shm_left == []
    _assert_nothing_else(tmp_path, [])


_HOOK = """
import importlib, sys, time
target = importlib.import_module("{module}")
real = target.{name}
def hooked(*args, **kwargs):
    {before}
    print("HOOK reached", file=sys.stderr, flush=True)
    time.sleep({sleep})
    return real(*args, **kwargs)
target.{name} = hooked
from {main_module} import main
sys.exit(main(sys.argv[1:]))
"""


def _hooked(module: str, name: str, main_module: str, sleep: float, before: str = "pass"):
    """``python -c`` code running ``main`` with ``module.name`` delayed by ``sleep`` s."""
    return ["-c", textwrap.dedent(_HOOK).format(module=module, name=name, before=before,
                                                sleep=sleep, main_module=main_module)]


def test_sigterm_while_the_outputs_are_written_removes_the_temporary_folder(tmp_path):
    """The issue's other case: SIGTERM while report.xlsx, the figures ... are being written
    left a .X.tmp-* folder. The report writer is held inside the temporary folder."""
    out = tmp_path / "report"
    _earlier_output(out)
    code = _hooked("fe_update.report", "write_update_outputs", "fe_update.cli.main_job", 60,
                   before="real(*args, **kwargs)")
    outcome = _proc.signal_when([*code, *UPDATE[1:], "--out", str(out)], "HOOK reached\n")
    _assert_interrupted(outcome, signal.SIGTERM)
    _assert_old_output_intact(out)
    _assert_nothing_else(tmp_path, ["report"])


def test_a_signal_during_the_final_renames_waits_until_they_are_done(tmp_path):
    """A signal while the finished folder replaces the old one is held back: the new output
    is complete and in place, and the run still exits 143 saying so."""
    out = tmp_path / "sim"
    _earlier_output(out)
    code = _hooked("fe_update.outputs", "_publish", "fe_update.cli", 2)
    scenario = ROOT / "scenarios" / "yang_yau_sprung_mass.toml"
    outcome = _proc.signal_when([*code, "simulate", str(scenario), "--out", str(out)],
                                "HOOK reached\n")
    _assert_interrupted(outcome, signal.SIGTERM)
    assert "after the outputs were written" in _last_line(outcome)
    assert sorted(p.name for p in out.glob("*.csv")) == ["response.csv"]
    assert not (out / "old.txt").exists()
    _assert_nothing_else(tmp_path, ["sim"])


def test_daf_with_worker_processes_stops_them(tmp_path):
    """``fe-update daf --jobs 2`` spreads cells over loky workers; SIGTERM stops them all."""
    out = tmp_path / "daf"
    study = ROOT / "studies" / "axle_spacing_settlement_model2.toml"
    outcome = _proc.signal_when(["-m", "fe_update", "daf", str(study), "--out", str(out),
                                 "--jobs", "2", "--samples", "400"], "daf axle_spacing",
                                min_workers=2, delay_s=1.0)
    assert len(outcome.workers_before) >= 2
    _assert_interrupted(outcome, signal.SIGTERM)
    assert outcome.workers_left == set() and outcome.shm_left == []
    _assert_nothing_else(tmp_path, [])


def test_sigint_in_a_single_process_command(tmp_path):
    """SIGINT (Ctrl-C) during a long ``simulate`` batch: exit 130, nothing written.

    The signal is sent one second into the batched passage (the hook marks its start), so
    the case does not depend on how fast the machine reaches it."""
    out = tmp_path / "sim"
    scenario = ROOT / "scenarios" / "model1_example_bridge.toml"
    code = _hooked("fe_update.vbi.solver", "VBIStepper.simulate", "fe_update.cli", 0)
    outcome = _proc.signal_when([*code, "simulate", str(scenario), "--out", str(out),
                                 "--samples", "2000"], "HOOK reached\n", signal.SIGINT,
                                delay_s=1.0)
    assert "HOOK reached" in outcome.stderr  # the batch had started
    _assert_interrupted(outcome, signal.SIGINT)
    _assert_nothing_else(tmp_path, [])


def test_a_second_run_on_the_same_out_stops_at_once(tmp_path):
    """Two runs at once on one --out: the second stops with one line, the first finishes."""
    out = tmp_path / "report"
    # the first run is held at the start of the updating, after it reserved --out
    code = _hooked("fe_update.updating.calibrate", "update_bridge_model",
                   "fe_update.cli.main_job", 30)
    first = _proc.start([*code, *UPDATE[1:], "--out", str(out)])
    try:
        _proc._read_until(first, "HOOK reached\n", 60)
        second = _proc.run([*UPDATE, "--out", str(out)], timeout=120)
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=120)
    assert second.returncode == 2
    assert len(second.stderr_lines) == 1
    assert "another fe-update run" in second.stderr and str(first.pid) in second.stderr
    assert not out.exists() and not list(tmp_path.glob(f"*{LOCK_SUFFIX}"))


def test_an_error_raised_while_unwinding_a_signal_is_reported_as_the_interruption(capsys):
    """joblib may turn the interruption into another exception while it kills its workers
    (e.g. a worker reported dead); the run was still interrupted: 143 and one line."""
    import os
    import time

    from fe_update.cli import run_guarded

    def stopped_then_failing(_):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        except KeyboardInterrupt:
            raise RuntimeError("a worker died unexpectedly") from None

    assert run_guarded(stopped_then_failing, None) == 143
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("interrupted (SIGTERM)")


def test_a_bug_without_a_signal_still_shows_its_traceback():
    from fe_update.cli import run_guarded

    def bug(_):
        raise RuntimeError("a programming error")

    with pytest.raises(RuntimeError):
        run_guarded(bug, None)
