"""Command-line values refused before any work: one line naming the option, exit code 2."""

from pathlib import Path

import pytest

from fe_update.cli import main
from fe_update.cli.main_job import main as main_job

ROOT = Path(__file__).resolve().parents[2]
WORKBOOK = str(ROOT / "field_data" / "example_bridge.xlsx")
MODEL = str(ROOT / "models" / "example_bridge.toml")


def _exit_code(entry, argv) -> int:
    """The exit code of a command (argparse exits; the commands' own checks return it)."""
    try:
        return entry(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize("entry, argv", [
    (main_job, [WORKBOOK, "--model", MODEL]),
    (main, ["update", WORKBOOK, "--model", MODEL]),
    (main, ["identify", WORKBOOK, "--model", MODEL]),
    (main, ["simulate", MODEL]),
    (main, ["daf", MODEL]),
])
def test_negative_seed_is_one_line_naming_the_option(entry, argv, capsys, tmp_path):
    """numpy's generators refuse a negative seed with a traceback deep in the work (found by
    a new user: ``update_model.py --seed -1`` failed after 10 s of FE runs, exit 1); the
    parser refuses it first, and nothing is written (reference: the rule, seeds >= 0)."""
    out = tmp_path / "out"
    rc = _exit_code(entry, [*argv, "--out", str(out), "--seed", "-1"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err
    assert "--seed" in err and ">= 0" in err
    assert not out.exists()


def test_the_identify_command_module_loads_without_the_identification():
    """``update_model.py`` builds its parser from ``fe_update.cli.identify``; the
    identification and its report load only when a run is identified (the parser took 3.7 s
    when they loaded with it). Reference: ``sys.modules`` of a fresh interpreter."""
    import subprocess
    import sys

    code = ("import sys; import fe_update.cli.main_job as m; m.build_parser(); "
            "print(sorted(k for k in sys.modules if k.startswith(('fe_update.identify', "
            "'fe_update.report', 'matplotlib'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT).stdout.strip()
    assert out == "[]"


@pytest.mark.parametrize("flag", ["--lowpass-hz", "--highpass-hz"])
def test_a_band_edge_above_nyquist_is_one_line_before_any_work(flag, capsys, tmp_path):
    """The example's records are sampled at 100 Hz, so no band edge can reach 50 Hz (found
    by a new user: ``--lowpass-hz 80`` gave a traceback after 7 s, exit 1). Reference: the
    sampling rate on the workbook's runs sheet."""
    out = tmp_path / "out"
    rc = _exit_code(main, ["identify", WORKBOOK, "--model", MODEL, "--out", str(out), flag,
                           "80"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err
    assert f"{flag} = 80 Hz" in err and "Nyquist frequency 50 Hz" in err
    assert not out.exists()


def test_a_closed_pipe_ends_quietly_with_sigpipes_code():
    """Reference: the shell's convention (128 + SIGPIPE = 141, no message) and Python's note
    on SIGPIPE. ``fe-update modal M.toml | head`` ended in a BrokenPipeError traceback once
    the reader had gone; here the reader closes before the first line."""
    import signal
    import subprocess
    import sys

    p = subprocess.Popen([sys.executable, "-m", "fe_update", "modal",
                          str(ROOT / "models" / "example_bridge.toml")], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()
    err = p.stderr.read().decode()
    p.stderr.close()
    assert p.wait(timeout=120) == 128 + signal.SIGPIPE
    assert err == ""
