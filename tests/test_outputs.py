"""The atomic output-folder mechanism every command uses, and the refusals that keep field
data safe (an --out that would replace inputs, the working folder, a file or a foreign folder)."""

import shutil
from pathlib import Path

import pytest

from fe_update.cli import main
from fe_update.errors import InputError
from fe_update.outputs import MARKER, check_output_folder, staged_folder

ROOT = Path(__file__).resolve().parents[1]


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
