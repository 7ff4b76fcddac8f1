"""Open a report page in headless Chromium and check it the way a reader would see it.

    python -m fe_update.report.browser [--height PX] REPORT.html ...  # screenshot.png beside

Chromium (Debian's ``chromium``, installed by ``tools/setup.sh``) is driven over the DevTools
protocol on a pipe (``--remote-debugging-pipe``: JSON messages separated by NUL bytes on file
descriptors 3 and 4), so no web-socket library and no network port are needed. For each page
:func:`check_page` reports whether every image decoded, the console errors and uncaught
exceptions, the page's rendered size (CSS px) and the file size, and saves a screenshot of the
first screen (what a reader sees on opening it).
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

#: the flags that work in the CI container (no sandbox, GPU, network services or first run)
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--remote-debugging-pipe")

#: viewport of the check and of the screenshot, CSS px
VIEWPORT = (1280, 900)

_PAGE_STATE = """JSON.stringify({
  images: Array.from(document.images).map(i => ({alt: i.alt, ok: i.complete &&
          i.naturalWidth > 0, width: i.naturalWidth, height: i.naturalHeight})),
  width: document.documentElement.scrollWidth,
  height: document.documentElement.scrollHeight})"""


def find_chromium() -> str | None:
    """Path of the Chromium executable, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


@dataclass
class PageCheck:
    """What the browser saw of one page (sizes in CSS px, bytes, seconds)."""

    path: Path
    images: list = field(default_factory=list)
    errors: list = field(default_factory=list)
    width_px: int = 0
    height_px: int = 0
    file_bytes: int = 0
    load_s: float = 0.0
    screenshot: Path | None = None

    @property
    def broken_images(self) -> list:
        return [i for i in self.images if not i["ok"]]


class _Pipe:
    """The DevTools protocol over Chromium's debugging pipe (fd 3 in, fd 4 out)."""

    def __init__(self, executable: str, profile: Path, timeout_s: float):
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()

        def remap():  # in the child: the pipe ends become fds 3 and 4 (via free high fds)
            os.dup2(to_chrome_r, 200)
            os.dup2(from_chrome_w, 201)
            os.dup2(200, 3)
            os.dup2(201, 4)

        self.proc = subprocess.Popen(
            [executable, *FLAGS, f"--user-data-dir={profile}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=remap, pass_fds=(3, 4))  # noqa: PLW1509 (dup2 only, no locks)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self.timeout_s = timeout_s
        self._buf = b""
        self._id = 0
        self.events: list[dict] = []

    def _read_message(self, deadline: float) -> dict:
        import select

        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._from_chrome], [], [], left)[0]:
                raise TimeoutError("Chromium did not answer in time")
            chunk = os.read(self._from_chrome, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the debugging pipe")
            self._buf += chunk
        raw, self._buf = self._buf.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method: str, session: str | None = None, **params) -> dict:
        """Send one command and return its result (events that arrive meanwhile are kept)."""
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params}
        if session:
            msg["sessionId"] = session
        os.write(self._to_chrome, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + self.timeout_s
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error'].get('message')}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_event(self, method: str) -> dict:
        deadline = time.monotonic() + self.timeout_s
        while True:
            for i, ev in enumerate(self.events):
                if ev.get("method") == method:
                    return self.events.pop(i)
            self.events.append(self._read_message(deadline))

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_chrome)
        os.close(self._from_chrome)


def _console_errors(events: list[dict]) -> list[str]:
    """Console errors, uncaught exceptions and failed loads among the protocol events."""
    out = []
    for ev in events:
        p = ev.get("params", {})
        if ev.get("method") == "Runtime.consoleAPICalled" and p.get("type") in ("error",
                                                                                 "assert"):
            out.append("console: " + " ".join(str(a.get("value", a.get("description", "")))
                                              for a in p.get("args", [])))
        elif ev.get("method") == "Runtime.exceptionThrown":
            out.append("exception: " + p["exceptionDetails"].get("text", ""))
        elif ev.get("method") == "Log.entryAdded" and p["entry"].get("level") == "error":
            out.append(f"log: {p['entry'].get('text', '')} {p['entry'].get('url', '')}".strip())
    return out


def _open_page(cdp: _Pipe, url: str) -> tuple[str, float]:
    target = cdp.call("Target.createTarget", url="about:blank")["targetId"]
    session = cdp.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
    for domain in ("Page", "Runtime", "Log"):
        cdp.call(f"{domain}.enable", session)
    cdp.call("Emulation.setDeviceMetricsOverride", session, width=VIEWPORT[0],
             height=VIEWPORT[1], deviceScaleFactor=1, mobile=False)
    t0 = time.perf_counter()
    cdp.call("Page.navigate", session, url=url)
    cdp.wait_event("Page.loadEventFired")
    return session, time.perf_counter() - t0


def check_page(path: str | os.PathLike, screenshot: str | os.PathLike | None = None,
               executable: str | None = None, timeout_s: float = 60.0,
               shot_height_px: int | None = None) -> PageCheck:
    """Load ``path`` in headless Chromium (fresh profile), collect what :class:`PageCheck`
    holds and save a PNG screenshot to ``screenshot`` (default: ``screenshot.png`` beside the
    page): the first screen, or the top ``shot_height_px`` of the page."""
    path = Path(path).resolve()
    executable = executable or find_chromium()
    if executable is None:
        raise FileNotFoundError("chromium not found: run tools/setup.sh (installs Debian's "
                                "chromium)")
    shot = Path(screenshot) if screenshot else path.with_name("screenshot.png")
    with tempfile.TemporaryDirectory(prefix="fe-update-chromium-") as profile:
        cdp = _Pipe(executable, Path(profile), timeout_s)
        try:
            session, load_s = _open_page(cdp, path.as_uri())
            state = json.loads(cdp.call("Runtime.evaluate", session, expression=_PAGE_STATE,
                                        returnByValue=True)["result"]["value"])
            clip = {} if shot_height_px is None else {
                "clip": {"x": 0, "y": 0, "width": VIEWPORT[0], "scale": 1,
                         "height": min(shot_height_px, state["height"])},
                "captureBeyondViewport": True}
            png = cdp.call("Page.captureScreenshot", session, format="png", **clip)["data"]
            shot.write_bytes(base64.b64decode(png))
            cdp.call("Runtime.evaluate", session, expression="0")  # drain late events
        finally:
            cdp.close()
    return PageCheck(path, state["images"], _console_errors(cdp.events), state["width"],
                     state["height"], path.stat().st_size, load_s, shot)


def main(argv: list[str] | None = None) -> int:
    """``[--height PX] PAGE...``: check each page; the screenshot's height (default the
    screen's)."""
    args = list(sys.argv[1:] if argv is None else argv)
    height = None
    if args[:1] == ["--height"]:
        height, args = int(args[1]), args[2:]
    bad = 0
    for page in args:
        c = check_page(page, shot_height_px=height)
        problems = [f"{len(c.broken_images)} broken image(s)"] if c.broken_images else []
        problems += c.errors
        bad += bool(problems)
        print(f"{page}: {len(c.images)} images, {c.width_px} x {c.height_px} px, "
              f"{c.file_bytes / 1e6:.2f} MB, loaded in {c.load_s:.2f} s, screenshot "
              f"{c.screenshot}" + ("".join(f"\n  {p}" for p in problems)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
