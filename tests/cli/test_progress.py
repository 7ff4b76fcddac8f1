"""Progress that tells time: stage names, elapsed time and ETA; log lines in a pipe."""

import io

from fe_update.cli import progress as cli_progress
from fe_update.cli.progress import TerminalProgress, clock


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def _terminal(monkeypatch, quiet=False):
    fake = FakeClock()
    monkeypatch.setattr(cli_progress.time, "perf_counter", fake)
    monkeypatch.setattr(cli_progress, "_COMMAND_START", [None])
    out = io.StringIO()  # not a TTY: plain log lines
    return TerminalProgress(stream=out, quiet=quiet, heartbeat_s=0), out, fake


def test_counted_stage_logs_eta_from_its_rate(monkeypatch):
    """Reference: arithmetic by hand - 4 of 20 runs in 10 s leave 16 runs at 2.5 s = 40 s."""
    p, out, t = _terminal(monkeypatch)
    p.stage("FE runs", total=20)
    for _ in range(4):
        t.now += 2.5
        p.advance()
    assert p.eta_s() == 40.0
    lines = out.getvalue().splitlines()
    assert lines[0] == "[0:00] FE runs: 20 to do ..."
    assert lines[-1] == "[0:10] FE runs: 4/20 (20 %) in 10.0 s, ETA 0:40"
    t.now += 40
    p.advance(16)
    p.close()
    assert out.getvalue().splitlines()[-1] == "[0:50] FE runs: 20/20 done in 50.0 s"


def test_sequence_eta_from_the_mean_item_time(monkeypatch):
    """Two runs of five took 60 s: the third starts with an ETA of 3 x 30 s = 1:30."""
    p, out, t = _terminal(monkeypatch)
    runs = p.sequence("runs", 5)
    for _ in range(3):
        runs.stage("identifying")
        t.now += 30
    assert "[1:00] runs 3/5: identifying ... (ETA 1:30 for the runs)" in out.getvalue()


def test_every_progress_of_a_command_counts_from_its_start(monkeypatch):
    """The main job's identification made a second TerminalProgress whose clock started at
    0:00 again after 20 s of updating; within one command both count from its start."""
    p, out, t = _terminal(monkeypatch)
    cli_progress.command_started()
    t.now += 20
    p.stage("FE runs")
    second = TerminalProgress(stream=out, heartbeat_s=0)
    t.now += 5
    second.stage("identifying")
    cli_progress.command_ended()
    assert out.getvalue().splitlines()[-1] == "[0:25] identifying ..."
    assert TerminalProgress(stream=out)._start == t.now  # after it, a clock of its own


def test_quiet_shows_nothing(monkeypatch):
    p, out, _ = _terminal(monkeypatch, quiet=True)
    p.stage("FE runs", total=3)
    p.advance(3)
    p.close()
    assert out.getvalue() == ""


def test_clock():
    assert (clock(83.4), clock(4000)) == ("1:23", "1:06:40")
