"""Run a command in a real subprocess, wait for a line it prints, send it a real signal, and
report what it left behind (its descendant processes, its /dev/shm entries)."""

from __future__ import annotations

import os
import selectors
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PYTHON = sys.executable


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (from /proc; children of children included)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, ppid in parents.items() if ppid in frontier} - found
        found |= frontier
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def shm_entries(pid: int) -> list[str]:
    """/dev/shm folders and semaphores joblib/loky made for process ``pid``."""
    shm = Path("/dev/shm")
    if not shm.is_dir():
        return []
    return sorted(p.name for p in shm.iterdir()
                  if f"_{pid}_" in p.name or f"loky-{pid}-" in p.name)


@dataclass
class Outcome:
    returncode: int
    stdout: str
    stderr: str
    workers_before: set[int] = field(default_factory=set)
    workers_left: set[int] = field(default_factory=set)
    shm_left: list[str] = field(default_factory=list)
    pid: int = 0

    @property
    def stderr_lines(self) -> list[str]:
        return [line for line in self.stderr.splitlines() if line.strip()]


def _env() -> dict:
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def start(args: list[str], cwd: Path = ROOT) -> subprocess.Popen:
    """The command as a user's terminal starts it: SIGINT not ignored, even when the test
    suite itself runs as a background job (which inherits SIGINT ignored, and a Python child
    then installs no KeyboardInterrupt handler). The exec resets a handled signal to its
    default, so the suite's own disposition is lifted only around the start."""
    ignored = signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    if ignored:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return subprocess.Popen([PYTHON, *args], cwd=cwd, env=_env(), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, start_new_session=True)
    finally:
        if ignored:
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def _read_until(proc: subprocess.Popen, trigger: str, timeout: float) -> tuple[str, str]:
    """Read stdout and stderr until ``trigger`` appears in either (or the process ends)."""
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ, "out")
    sel.register(proc.stderr, selectors.EVENT_READ, "err")
    text = {"out": b"", "err": b""}
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for key, _ in sel.select(0.1):
            chunk = os.read(key.fileobj.fileno(), 65536)
            if not chunk:
                sel.unregister(key.fileobj)
            text[key.data] += chunk
        if any(trigger.encode() in t for t in text.values()) or not sel.get_map():
            break
    sel.close()
    return text["out"].decode(), text["err"].decode()


def catches(pid: int, signum: int) -> bool:
    """Whether process ``pid`` has a handler installed for ``signum`` (/proc SigCgt mask)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (signum - 1) & 1)
    except OSError:
        pass
    return False


def wait_for_handler(pid: int, timeout: float = 60.0) -> None:
    """Wait until the command's guard is in place (it catches SIGTERM, Python alone does not)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and not catches(pid, signal.SIGTERM):
        time.sleep(0.02)


def wait_for_workers(pid: int, n: int, timeout: float = 10.0) -> set[int]:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        found = descendants(pid)
        if len(found) >= n:
            return found
        time.sleep(0.05)
    return descendants(pid)


def signal_when(args: list[str], trigger: str, signum: int = signal.SIGTERM,
                min_workers: int = 0, delay_s: float = 0.0, cwd: Path = ROOT,
                timeout: float = 300.0) -> Outcome:
    """Start ``python args``; when ``trigger`` is printed (and ``min_workers`` descendants
    run), wait ``delay_s`` and send ``signum``; wait for the end and look for leftovers."""
    proc = start(args, cwd)
    try:
        out1, err1 = _read_until(proc, trigger, timeout)
        wait_for_handler(proc.pid)
        workers = wait_for_workers(proc.pid, min_workers) if min_workers else set()
        time.sleep(delay_s)
        if proc.poll() is None:
            proc.send_signal(signum)
        out2, err2 = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    left = _leftover_workers(workers)
    return Outcome(proc.returncode, out1 + out2.decode(), err1 + err2.decode(), workers,
                   left, _leftover_shm(proc.pid), proc.pid)


def _leftover_workers(workers: set[int], grace_s: float = 5.0) -> set[int]:
    end = time.monotonic() + grace_s
    while time.monotonic() < end:
        left = {p for p in workers if alive(p)}
        if not left:
            return set()
        time.sleep(0.1)
    for p in left:  # do not leave them running after the test either
        try:
            os.kill(p, signal.SIGKILL)
        except OSError:
            pass
    return left


def _leftover_shm(pid: int, grace_s: float = 5.0) -> list[str]:
    end = time.monotonic() + grace_s
    while time.monotonic() < end and shm_entries(pid):
        time.sleep(0.1)
    return shm_entries(pid)


def run(args: list[str], cwd: Path = ROOT, timeout: float = 600.0) -> Outcome:
    """Run ``python args`` to its end."""
    proc = subprocess.run([PYTHON, *args], cwd=cwd, env=_env(), capture_output=True, check=False,
                          text=True, timeout=timeout)
    return Outcome(proc.returncode, proc.stdout, proc.stderr)


def one_error_line(capsys) -> str:
    """The single stderr line of an in-process command that failed (asserts there is one,
    that it is an ``error:`` line and holds no traceback)."""
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1, err
    assert "Traceback" not in err[0] and err[0].startswith("error: ")
    return err[0]
