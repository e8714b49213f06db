"""The campaign report in a real browser: screenshots at 800 and 1400 px and the page checks.

    python benchmarks/report_screenshots.py --quick            # quick campaign, then shots
    python benchmarks/report_screenshots.py --report out/paper/report.html --out docs/figures

Renders ``report.html`` in headless Chromium (Debian package ``chromium``) at each width,
checks that every image decodes, that no element reaches past the page's width (a wide table
scrolls inside its own box) and that every ``#anchor`` link resolves, and writes the first
screen at each width as ``report_<width>px.png``. ``--quick`` runs the quick campaign into a
temporary folder first. Exit status 1 if a check fails, 2 if no browser can be started.

The browser is driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``:
JSON messages separated by NUL bytes on file descriptors 3 and 4), with the standard library
only: no driver, no network port, nothing downloaded. tests/test_report_browser.py uses
:func:`check_report` on the quick campaign's report.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

WIDTHS_PX = (800, 1400)
SCREEN_HEIGHT_PX = 1000
TIMEOUT_S = 60.0
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-dev-shm-usage",
    "--hide-scrollbars",
    "--mute-audio",
    "--remote-debugging-pipe",
)

#: Run in the page once it has loaded; resolves to the checks' findings.
CHECK_JS = r"""
(async () => {
  const imgs = Array.from(document.images);
  const broken = [];
  for (const img of imgs) {
    try { await img.decode(); } catch (e) { broken.push(img.alt || "?"); continue; }
    if (!(img.naturalWidth > 0 && img.naturalHeight > 0)) broken.push(img.alt || "?");
  }
  const width = document.documentElement.clientWidth;
  // An element is clipped (and so harmless) when an ancestor scrolls or hides its overflow.
  const clipped = (el) => {
    for (let p = el.parentElement; p && p !== document.body; p = p.parentElement) {
      const ox = getComputedStyle(p).overflowX;
      if (ox === "auto" || ox === "scroll" || ox === "hidden" || ox === "clip") return true;
    }
    return false;
  };
  const overflowing = [];
  for (const el of document.body.querySelectorAll("*")) {
    const r = el.getBoundingClientRect();
    if (r.width === 0 && r.height === 0) continue;
    if ((r.right > width + 1 || r.left < -1) && !clipped(el)) {
      const name = el.tagName.toLowerCase() + (el.id ? "#" + el.id : "") +
        (el.className && typeof el.className === "string" ? "." + el.className : "");
      overflowing.push(name + " right=" + Math.round(r.right));
      if (overflowing.length >= 20) break;
    }
  }
  const ids = new Set(Array.from(document.querySelectorAll("[id]"), (e) => e.id));
  const links = Array.from(
    document.querySelectorAll("a[href^='#']"), (a) => a.getAttribute("href"));
  const unresolved = links.filter((h) => !ids.has(decodeURIComponent(h.slice(1))));
  const all = Array.from(document.querySelectorAll("[id]"), (e) => e.id);
  const duplicated = all.filter((id, i) => all.indexOf(id) !== i);
  return {
    width: width,
    scroll_width: document.documentElement.scrollWidth,
    images: imgs.length,
    broken_images: broken,
    overflowing: overflowing,
    anchors: links.length,
    unresolved_anchors: unresolved,
    duplicated_ids: duplicated,
    local_links: Array.from(document.querySelectorAll("a[href]"), (a) => a.getAttribute("href"))
      .filter((h) => !h.startsWith("#")),
  };
})()
"""


class BrowserError(RuntimeError):
    """The browser could not be found, started or spoken to."""


def find_browser() -> str | None:
    """Path of a Chromium-family browser: ``$PORPOISE_BROWSER`` or the first on PATH."""
    named = os.environ.get("PORPOISE_BROWSER")
    if named:
        return shutil.which(named) or (named if Path(named).is_file() else None)
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    return None


class Chromium:
    """A headless Chromium spoken to over the DevTools protocol on a pipe.

    Use as a context manager; the browser runs with a fresh profile in a temporary folder
    and is ended (and the folder removed) on exit.
    """

    def __init__(self, executable: str | None = None, timeout_s: float = TIMEOUT_S):
        self.executable = executable or find_browser()
        if self.executable is None:
            raise BrowserError(
                "no Chromium found (apt-get install -y chromium; or set PORPOISE_BROWSER)"
            )
        self.timeout_s = timeout_s
        self._id = 0
        self._buffer = b""
        self._events: list[dict] = []

    def __enter__(self) -> Chromium:
        self._profile = tempfile.mkdtemp(prefix="porpoise-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def fds() -> None:  # in the child: the protocol's fds 3 (commands) and 4 (replies)
            a, b = os.dup(to_browser_r), os.dup(from_browser_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self._log = open(Path(self._profile) / "stderr.log", "wb")  # noqa: SIM115
        try:
            self._proc = subprocess.Popen(
                [self.executable, *FLAGS, f"--user-data-dir={self._profile}", "about:blank"],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=self._log,
                preexec_fn=fds,  # noqa: PLW1509 - no threads are started before
                close_fds=False,
            )
        except OSError as e:
            self._cleanup()
            raise BrowserError(f"cannot start {self.executable}: {e}") from e
        finally:
            os.close(to_browser_r)
            os.close(from_browser_w)
        try:
            target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
            self._session = self.call(
                "Target.attachToTarget", {"targetId": target, "flatten": True}
            )["sessionId"]
            self.call("Page.enable", session=True)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc) -> None:
        try:
            if self._proc.poll() is None:
                try:
                    self.call("Browser.close", timeout_s=5.0)
                except BrowserError:
                    pass
                try:
                    self._proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    self._proc.kill()
                    self._proc.wait(timeout=10)
        finally:
            self._cleanup()

    def _cleanup(self) -> None:
        for fd in (getattr(self, "_to_browser", None), getattr(self, "_from_browser", None)):
            if fd is not None:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._to_browser = self._from_browser = None
        if getattr(self, "_log", None):
            self._log.close()
        shutil.rmtree(self._profile, ignore_errors=True)

    def _stderr_tail(self) -> str:
        try:
            text = (Path(self._profile) / "stderr.log").read_text(errors="replace")
        except OSError:
            return ""
        return "\n".join(text.strip().splitlines()[-5:])

    def _read_message(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError("the browser did not answer in time")
            ready, _, _ = select.select([self._from_browser], [], [], left)
            if not ready:
                continue
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                raise BrowserError(f"the browser closed its pipe; it said:\n{self._stderr_tail()}")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def call(
        self,
        method: str,
        params: dict | None = None,
        *,
        session: bool = False,
        timeout_s: float | None = None,
    ) -> dict:
        """Send one protocol command and return its result (events meanwhile are kept)."""
        self._id += 1
        message = {"id": self._id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = self._session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + (timeout_s or self.timeout_s)
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise BrowserError(f"{method}: {reply['error'].get('message')}")
                return reply.get("result", {})
            self._events.append(reply)

    def wait_event(self, method: str) -> dict:
        """The next event ``method`` of the page (one already received counts)."""
        deadline = time.monotonic() + self.timeout_s
        while True:
            for i, e in enumerate(self._events):
                if e.get("method") == method:
                    return self._events.pop(i)
            self._events.append(self._read_message(deadline))

    def open(self, path: Path, width_px: int, height_px: int = SCREEN_HEIGHT_PX) -> None:
        """Load the file ``path`` in a viewport ``width_px`` wide and wait for its load."""
        self.call(
            "Emulation.setDeviceMetricsOverride",
            {"width": width_px, "height": height_px, "deviceScaleFactor": 1, "mobile": False},
            session=True,
        )
        self._events.clear()
        self.call("Page.navigate", {"url": Path(path).resolve().as_uri()}, session=True)
        self.wait_event("Page.loadEventFired")

    def evaluate(self, expression: str):
        """The value of ``expression`` in the page (a promise is awaited)."""
        result = self.call(
            "Runtime.evaluate",
            {"expression": expression, "awaitPromise": True, "returnByValue": True},
            session=True,
        )
        if "exceptionDetails" in result:
            raise BrowserError(f"the page's script failed: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self, png: Path) -> Path:
        """The viewport as PNG at ``png``."""
        data = self.call("Page.captureScreenshot", {"format": "png"}, session=True)["data"]
        Path(png).write_bytes(base64.b64decode(data))
        return Path(png)


class PageCheck:
    """What the browser found on the page at one width.

    Attributes
    ----------
    width_px : int
        Viewport width asked for.
    found : dict
        The script's findings: ``width``, ``scroll_width``, ``images``, ``broken_images``,
        ``overflowing``, ``anchors``, ``unresolved_anchors``, ``duplicated_ids``,
        ``local_links``.
    missing_files : list of str
        Local links whose file does not exist beside the report.
    """

    # A plain class, not a dataclass: the module is also loaded by path (tests), outside
    # sys.modules, where dataclasses cannot resolve their annotations.
    def __init__(self, width_px: int, found: dict, missing_files: list):
        self.width_px, self.found, self.missing_files = width_px, found, list(missing_files)

    @property
    def problems(self) -> list[str]:
        f = self.found
        out = []
        if f["scroll_width"] > f["width"]:
            out.append(f"the page scrolls sideways: {f['scroll_width']} px > {f['width']} px")
        if f["overflowing"]:
            out.append("elements reach past the page: " + ", ".join(f["overflowing"]))
        if f["broken_images"]:
            out.append("images that do not decode: " + ", ".join(f["broken_images"]))
        if f["unresolved_anchors"]:
            out.append("links to no anchor: " + ", ".join(f["unresolved_anchors"]))
        if f["duplicated_ids"]:
            out.append("ids used twice: " + ", ".join(sorted(set(f["duplicated_ids"]))))
        if self.missing_files:
            out.append("links to missing files: " + ", ".join(self.missing_files))
        return out


def check_report(
    report: Path,
    widths_px=WIDTHS_PX,
    shots_dir: Path | None = None,
    browser: Chromium | None = None,
) -> list[PageCheck]:
    """Render ``report`` at each width and check it; screenshots into ``shots_dir`` if given.

    Raises
    ------
    BrowserError
        No browser, or it failed to start or answer.
    """
    report = Path(report)
    own = browser is None
    b = Chromium() if own else browser
    if own:
        b.__enter__()
    try:
        checks = []
        for w in widths_px:
            b.open(report, w)
            found = b.evaluate(CHECK_JS)
            missing = [
                h
                for h in found["local_links"]
                if "://" not in h and not (report.parent / h.split("#")[0]).is_file()
            ]
            checks.append(PageCheck(w, found, missing))
            if shots_dir is not None:
                b.evaluate("window.scrollTo(0, 0)")
                b.screenshot(Path(shots_dir) / f"report_{w}px.png")
        return checks
    finally:
        if own:
            b.__exit__(None, None, None)


def _quick_report(out: Path) -> Path:
    from porpoise.scripts.run_campaign import main as run_campaign

    status = run_campaign(["--quick", "--out", str(out), "--no-progress"])
    if status != 0:
        raise SystemExit(f"the quick campaign failed (exit {status})")
    return out / "report.html"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--report", type=Path, help="report.html to render (default: --quick's)")
    p.add_argument("--quick", action="store_true", help="run the quick campaign and use its report")
    p.add_argument("--out", type=Path, default=Path("out/screenshots"), help="screenshot folder")
    args = p.parse_args(argv)
    if (args.report is None) == (not args.quick):
        p.error("give exactly one of --report FILE and --quick")
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="porpoise-quick-") as tmp:
        report = args.report if args.report else _quick_report(Path(tmp) / "campaign")
        if not report.is_file():
            p.error(f"--report {report}: no such file")
        try:
            checks = check_report(report, shots_dir=args.out)
        except BrowserError as e:
            print(f"report_screenshots: {e}", file=sys.stderr)
            return 2
    failed = False
    for c in checks:
        f = c.found
        print(
            f"{c.width_px} px: {f['images']} images, {f['anchors']} anchors, page "
            f"{f['scroll_width']} px wide; screenshot {args.out / f'report_{c.width_px}px.png'}"
        )
        for problem in c.problems:
            failed = True
            print(f"  FAIL {problem}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
