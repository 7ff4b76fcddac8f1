"""The atomic output-folder mechanism every command uses, and the refusals that keep field
data safe (an --out that would replace inputs, the working folder, a file or a foreign folder)."""

import os
import shutil
from pathlib import Path

import pytest

from fe_update.cli import main
from fe_update.errors import InputError
from fe_update.outputs import MARKER, check_output_folder, staged_folder

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _no_writer_left():
    """Each test ends with no command's writer name left (a failing test would otherwise
    leak it into the markers of later in-process outputs)."""
    yield
    from fe_update.outputs import end_run

    end_run()


def _earlier_output(out: Path, name: str = "old.txt") -> None:
    with staged_folder(out) as tmp:
        (tmp / name).write_text("old")


def test_success_replaces_an_earlier_output(tmp_path):
    out = tmp_path / "report"
    _earlier_output(out)
    with staged_folder(out) as tmp:
        (tmp / "new.txt").write_text("new")
        assert not (out / "new.txt").exists()  # nothing visible before completion
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "new.txt"])
    assert [p.name for p in tmp_path.iterdir()] == ["report"]


def test_failure_keeps_the_old_folder_and_leaves_no_temp(tmp_path):
    out = tmp_path / "report"
    _earlier_output(out)
    with pytest.raises(RuntimeError), staged_folder(out) as tmp:
        (tmp / "half.txt").write_text("half")
        raise RuntimeError("solver failed")
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "old.txt"])
    assert [p.name for p in tmp_path.iterdir()] == ["report"]


def test_missing_parent_folders_are_made(tmp_path):
    out = tmp_path / "a" / "b" / "report"
    with staged_folder(out) as tmp:
        (tmp / "x.txt").write_text("x")
    assert (out / "x.txt").read_text() == "x"


def test_an_empty_existing_folder_is_used(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    with staged_folder(out) as tmp:
        (tmp / "x.txt").write_text("x")
    assert (out / "x.txt").exists()


@pytest.mark.parametrize("case", ["file", "foreign", "holds_input", "cwd", "parent_is_file"])
def test_refused_outputs_leave_everything_as_it_was(tmp_path, monkeypatch, case):
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    field = tmp_path / "field"
    field.mkdir()
    wb = field / "test.xlsx"
    wb.write_bytes(b"field data")
    target = {"file": wb, "foreign": field, "holds_input": field, "cwd": Path("."),
              "parent_is_file": wb / "out"}[case]
    if case == "foreign":
        wb_other = tmp_path / "elsewhere.xlsx"
        wb_other.write_bytes(b"x")
        inputs = [wb_other]
    else:
        inputs = [wb]
    with pytest.raises(InputError, match="--out"):
        check_output_folder(target, inputs)
    with pytest.raises(InputError), staged_folder(target, inputs) as tmp:
        (tmp / "x").write_text("x")
    assert wb.read_bytes() == b"field data"
    assert sorted(p.name for p in field.iterdir()) == ["test.xlsx"]


def test_unwritable_location_is_one_line_not_a_traceback():
    """/proc takes no new folders, not even from root (CI runs as root)."""
    with pytest.raises(InputError, match="cannot write in /proc"), \
            staged_folder("/proc/fe-update-out") as tmp:
        (tmp / "x").write_text("x")


def test_simulate_refuses_an_out_holding_its_scenario_and_deletes_nothing(tmp_path, capsys):
    """The data-loss case of the issue: --out naming the folder of the inputs."""
    folder = tmp_path / "inputs"
    shutil.copytree(ROOT / "scenarios", folder)
    before = sorted(p.name for p in folder.iterdir())
    code = main(["simulate", str(folder / "yang_yau_sprung_mass.toml"), "--out", str(folder)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--out" in err[0] and "holds the input" in err[0]
    assert sorted(p.name for p in folder.iterdir()) == before


def test_update_refuses_an_existing_file_as_out(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    target = tmp_path / "result.txt"
    target.write_text("keep me")
    code = main(["update", "--out", str(target), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "existing file" in err[0]
    assert target.read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.txt"]


# ---------------------------------------------------------------------------- output files,
# several outputs at once, locks (issue 13: output paths)

from fe_update.outputs import LOCK_SUFFIX, RunOutputs, check_output_file, end_run


@pytest.mark.parametrize("case", ["folder", "below_a_file", "device", "input", "proc"])
def test_an_output_file_that_cannot_be_one_is_refused_up_front(tmp_path, case):
    wb = tmp_path / "field.xlsx"
    wb.write_bytes(b"field data")
    target = {"folder": tmp_path, "below_a_file": wb / "x.json", "device": Path("/dev/null"),
              "input": wb, "proc": Path("/proc/fe-update.json")}[case]
    expected = {"folder": "is a folder", "below_a_file": "is a file",
                "device": "not a regular file", "input": "is the input",
                "proc": "cannot write in /proc"}[case]
    with pytest.raises(InputError, match=expected):
        RunOutputs([wb]).file(target, "--json")
    end_run()
    assert wb.read_bytes() == b"field data"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["field.xlsx"]
    assert Path("/dev/null").is_char_device()


def test_a_folder_name_with_a_trailing_slash_is_not_an_output_file(tmp_path):
    with pytest.raises(InputError, match="is a folder"):
        check_output_file(f"{tmp_path}/new/")


def test_folder_and_file_are_published_together(tmp_path):
    out, js = tmp_path / "out", tmp_path / "sub" / "id.json"
    outputs = RunOutputs()
    outputs.folder(out)
    outputs.file(js)
    assert sorted(p.name for p in tmp_path.iterdir()) == [f".out{LOCK_SUFFIX}", "sub"]  # locks
    with outputs.staged() as tmp:
        (tmp["--out"] / "a.txt").write_text("a")
        tmp["--json"].write_text("{}")
        assert not out.exists() and not js.exists()
    assert (out / "a.txt").read_text() == "a" and js.read_text() == "{}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "sub"]
    assert sorted(p.name for p in js.parent.iterdir()) == ["id.json"]  # lock file removed


def test_a_failure_publishes_nothing_and_removes_the_folders_it_made(tmp_path):
    js = tmp_path / "new" / "deeper" / "id.json"
    old = tmp_path / "out"
    _earlier_output(old)
    outputs = RunOutputs()
    outputs.folder(old)
    outputs.file(js)
    with pytest.raises(RuntimeError), outputs.staged() as tmp:
        tmp["--json"].write_text("{}")
        raise RuntimeError("the work failed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert sorted(p.name for p in old.iterdir()) == sorted([MARKER, "old.txt"])


def test_a_rename_failing_half_way_puts_the_earlier_outputs_back(tmp_path, monkeypatch):
    """All or nothing: the folder was already renamed when the file's rename fails."""
    import fe_update.outputs as outputs_module

    old, js = tmp_path / "out", tmp_path / "id.json"
    _earlier_output(old)
    js.write_text("old json")
    outputs = RunOutputs()
    outputs.folder(old)
    outputs.file(js)
    real = os.replace

    def failing(src, dst):
        if Path(dst) == js and ".tmp-" in str(src):
            raise OSError(28, "No space left on device")
        real(src, dst)

    monkeypatch.setattr(outputs_module.os, "replace", failing)
    with pytest.raises(OSError), outputs.staged() as tmp:
        (tmp["--out"] / "new.txt").write_text("new")
        tmp["--json"].write_text("new json")
    assert sorted(p.name for p in old.iterdir()) == sorted([MARKER, "old.txt"])
    assert js.read_text() == "old json"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["id.json", "out"]


def test_outputs_inside_one_another_are_refused(tmp_path):
    outputs = RunOutputs()
    outputs.folder(tmp_path / "out")
    with pytest.raises(InputError, match="lies inside"):
        outputs.file(tmp_path / "out" / "id.json")
    end_run()
    assert list(tmp_path.iterdir()) == []


def test_a_held_lock_stops_a_second_reservation(tmp_path):
    """flock excludes a second open file description even in the same process, as it does
    another process (the subprocess case is tests/hostile/test_signals.py)."""
    from fe_update.outputs import _Lock

    path = tmp_path / f".out{LOCK_SUFFIX}"
    first = _Lock(path)
    first.acquire("--out", Path("out"))
    with pytest.raises(InputError, match=rf"another fe-update run \(process {os.getpid()}\)"):
        _Lock(path).acquire("--out", Path("out"))
    first.release()
    assert not path.exists()
    again = _Lock(path)
    again.acquire("--out", Path("out"))  # free again after the release
    again.release()


def test_a_stale_lock_file_of_a_killed_run_does_not_block(tmp_path):
    """A run killed by SIGKILL leaves its lock file, but the kernel dropped the lock."""
    (tmp_path / f".out{LOCK_SUFFIX}").write_text("99999\n")
    with staged_folder(tmp_path / "out") as tmp:
        (tmp / "x").write_text("x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_the_output_folder_is_readable_by_others_as_the_umask_says(tmp_path):
    """mkdtemp makes 0700 folders; the published folder follows the umask instead."""
    old_umask = os.umask(0o022)
    try:
        with staged_folder(tmp_path / "out") as tmp:
            (tmp / "x").write_text("x")
    finally:
        os.umask(old_umask)
    assert (tmp_path / "out").stat().st_mode & 0o777 == 0o755


# ---------------------------------------------------------------------------- commands


def _one_error_line(capsys) -> str:
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1, err
    assert "Traceback" not in err[0] and err[0].startswith("error: ")
    return err[0]


@pytest.mark.parametrize("argv, expected", [
    (["modal", "models/example_bridge.toml", "--json", "{tmp}"], "--json"),
    (["modal", "models/example_bridge.toml", "--json", "/dev/null"], "not a regular file"),
    (["oma", "field_data/example_bridge.xlsx", "--plots", "{tmp}/a_file"], "--plots"),
    (["oma", "field_data/example_bridge.xlsx", "--json", "{tmp}/a_file/x.json"], "is a file"),
    (["identify", "field_data/example_bridge.xlsx", "--model", "models/example_bridge.toml",
      "--out", "{tmp}/id", "--json", "{tmp}"], "--json"),
    (["identify", "field_data/example_bridge.xlsx", "--model", "models/example_bridge.toml",
      "--out", "{tmp}/id", "--json", "{tmp}/id/id.json"], "lies inside"),
    (["simulate", "scenarios/yang_yau_sprung_mass.toml", "--out", "{tmp}/a_file"],
     "existing file"),
    (["daf", "studies/convergence_model2.toml", "--out", "/proc/x"], "cannot write in /proc"),
    (["template", "{tmp}"], "expected a file name ending in .xlsx"),
    (["template", "{tmp}/a_file/t.xlsx"], "is a file"),
])
def test_bad_output_paths_are_refused_before_any_work(argv, expected, tmp_path, capsys,
                                                      monkeypatch):
    monkeypatch.chdir(ROOT)
    (tmp_path / "a_file").write_text("keep")
    code = main([a.format(tmp=tmp_path) for a in argv])
    assert code == 2
    assert expected in _one_error_line(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]
    assert (tmp_path / "a_file").read_text() == "keep"


@pytest.mark.parametrize("argv", [
    ["simulate"], ["daf", "x.toml"], ["update", "--modes", "four"], ["nonsense"],
    ["identify", "wb.xlsx", "--model", "m.toml", "--out", "o", "--particles", "1e3"],
])
def test_command_line_errors_are_one_line_without_the_usage_block(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    line = _one_error_line(capsys)
    assert "usage:" not in line and "--help" in line


def test_update_model_command_line_errors_are_one_line(capsys):
    from fe_update.cli.main_job import main as main_job

    with pytest.raises(SystemExit) as exc:
        main_job(["--particles", "many"])
    assert exc.value.code == 2
    assert "--particles" in _one_error_line(capsys)


def _written_by(out: Path, writer: str, option: str = "--out") -> None:
    from fe_update.outputs import begin_run, name_writer

    begin_run()
    name_writer(writer)
    with staged_folder(out, option=option) as tmp:
        (tmp / "report.html").write_text(writer)


def test_only_the_command_that_wrote_a_folder_replaces_it(tmp_path):
    """Reference: the marker rule (outputs module docstring). A calibration report is not
    replaced by ``fe-update oma --plots``: one line naming both writers, the folder as it
    was. The same command, and ``fe-update update`` for the main job's folder, replace it;
    an older marker that names no writer is replaced by any command."""
    from fe_update.outputs import end_run, name_writer

    out = tmp_path / "report"
    _written_by(out, "update_model.py")
    name_writer("fe-update oma")
    with pytest.raises(InputError) as err:
        check_output_folder(out, option="--plots")
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"--plots {out}: holds the output of "
                                              "'update_model.py --out'")
    assert "'fe-update oma --plots'" in msg
    assert (out / "report.html").read_text() == "update_model.py"
    _written_by(out, "fe-update update")  # the main job's folder, rewritten by update
    assert (out / "report.html").read_text() == "fe-update update"
    _written_by(out, "update_model.py")
    assert (out / "report.html").read_text() == "update_model.py"
    (out / MARKER).write_text("written by fe-update\n")  # a marker from before the rule
    _written_by(out, "fe-update oma", "--plots")
    assert (out / "report.html").read_text() == "fe-update oma"
    end_run()


def test_identify_studies_tool_names_its_writer_and_refuses_before_work(tmp_path, capsys,
                                                                       monkeypatch):
    """Reference: the marker rule (outputs module docstring). ``tools/identify_studies.py``
    aimed at a calibration report refuses it in one line before any study runs (none is
    called), and a folder it wrote names it, so that ``fe-update oma --plots`` cannot replace
    it."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("identify_studies",
                                                  ROOT / "tools" / "identify_studies.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    ran = []
    monkeypatch.setattr(tool, "run_study", lambda name, base: ran.append(name))
    out = tmp_path / "example_bridge"
    _written_by(out, "update_model.py")
    assert tool.main(["--out", str(out), "--study", "noise"]) == 2
    assert "holds the output of 'update_model.py --out'" in _one_error_line(capsys)
    assert ran == [] and (out / "report.html").read_text() == "update_model.py"

    import pandas as pd

    monkeypatch.setattr(tool, "run_study", lambda name, base: pd.DataFrame({"x": [1.0]}))
    monkeypatch.setattr("fe_update.report.identify_studies.write_studies",
                        lambda tables, folder: (folder / "studies.html").write_text("s"))
    studies = tmp_path / "studies"
    assert tool.main(["--out", str(studies), "--study", "noise"]) == 0
    assert "writer: tools/identify_studies.py --out" in (studies / MARKER).read_text()
    code = main(["oma", str(ROOT / "field_data" / "example_bridge.xlsx"), "--plots",
                 str(studies)])
    assert code == 2 and "tools/identify_studies.py --out" in _one_error_line(capsys)
    assert (studies / "studies.html").read_text() == "s"


def test_oma_plots_refuses_a_calibration_report_folder(tmp_path, capsys):
    """Reference: the CLI contract (exit 2, one line, nothing changed) on the case a new user
    met: ``fe-update oma --plots`` aimed at the folder ``update_model.py`` wrote."""
    out = tmp_path / "example_bridge"
    _written_by(out, "update_model.py")
    before = sorted(p.name for p in out.iterdir())
    code = main(["oma", str(ROOT / "field_data" / "example_bridge.xlsx"), "--plots", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "holds the output of 'update_model.py --out'" in err[0]
    assert sorted(p.name for p in out.iterdir()) == before
    assert (out / "report.html").read_text() == "update_model.py"
    _earlier = tmp_path / "later"  # the command's name ends with it: plain use names none
    with staged_folder(_earlier) as tmp:
        (tmp / "x.txt").write_text("x")
    assert "writer" not in (_earlier / MARKER).read_text()
