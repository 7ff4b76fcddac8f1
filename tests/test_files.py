"""Written files get the permissions the user's umask gives, like open() and mkdir()."""

import os
import stat

import pytest

from fe_update.model import load_model
from fe_update.model.io import save_model
from fe_update.outputs import staged_folder
from fe_update.workbook.writer import atomic_save

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(params=[0o022, 0o077])
def umask(request):
    previous = os.umask(request.param)
    yield request.param
    os.umask(previous)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_model_workbook_and_output_folder_follow_the_umask(umask, tmp_path):
    """Reference: the mode a plain ``open(path, "w")`` and ``os.mkdir`` give under the same
    umask (a new user found the calibrated model written 0600 beside 0644 reports:
    tempfile makes private files)."""
    plain_file, plain_dir = tmp_path / "plain.txt", tmp_path / "plain"
    plain_file.write_text("x")
    plain_dir.mkdir()
    model = tmp_path / "m.toml"
    save_model(load_model(os.path.join(ROOT, "models", "example_bridge.toml")), model)
    book = tmp_path / "w.xlsx"
    atomic_save(book, lambda b: b.create_sheet("s").append(["a"]))
    with staged_folder(tmp_path / "out") as tmp:
        (tmp / "r.txt").write_text("x")
    assert _mode(model) == _mode(book) == _mode(plain_file) == 0o666 & ~umask
    assert _mode(tmp_path / "out") == _mode(plain_dir) == 0o777 & ~umask


def test_a_refused_chmod_leaves_no_temporary_file(tmp_path, monkeypatch):
    """A file system that refuses chmod (vfat, some network mounts): the model and the
    workbook are still written, with the file system's own modes, and no temporary file is
    left beside them (reference: the folder's listing)."""
    def refuse(*_):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "fchmod", refuse)
    monkeypatch.setattr(os, "chmod", refuse)
    save_model(load_model(os.path.join(ROOT, "models", "example_bridge.toml")),
               tmp_path / "m.toml")
    atomic_save(tmp_path / "w.xlsx", lambda b: b.create_sheet("s").append(["a"]))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.toml", "w.xlsx"]
