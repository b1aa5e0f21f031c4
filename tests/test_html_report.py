"""report.html of ``dfgym eval`` and ``dfgym sweep``, loaded in headless Chromium (Debian's
``chromium``, which ``.ci/run`` installs): tables, plots and MP4 videos render, nothing fails
to load, no console error; the cells are the evaluation's numbers; a screenshot is taken."""

import json
import os
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from dfgym.__main__ import main

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None and os.environ.get("DFGYM_REQUIRE_BROWSER"):  # .ci/run sets it: the test must run there
    raise RuntimeError("DFGYM_REQUIRE_BROWSER is set but no chromium is installed")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium (apt-get install chromium; .ci/run does)")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
# The probe records load errors and console errors from the start, and after the page and its
# videos' metadata have loaded writes what rendered into the DOM, which --dump-dom prints.
HEAD_PROBE = """<script>window.__errors = [];
window.addEventListener('error', e => __errors.push(String(e.message || ('failed to load ' + (e.target && e.target.tagName)))), true);
const __consoleError = console.error; console.error = (...a) => { __errors.push(a.join(' ')); __consoleError(...a); };</script>"""
BODY_PROBE = """<script>window.addEventListener('load', async () => {
  const videos = [...document.querySelectorAll('video')];
  await Promise.all(videos.map(v => v.readyState >= 1 ? null : new Promise(r => {
    v.addEventListener('loadedmetadata', r); v.addEventListener('error', r); })));
  const out = {tables: [...document.querySelectorAll('table')].map(t => t.rows.length),
    images: [...document.images].map(i => [i.complete, i.naturalWidth, i.naturalHeight]),
    videos: videos.map(v => [v.readyState, v.videoWidth, v.duration]), errors: __errors};
  const pre = document.createElement('pre'); pre.id = 'dfgym-check'; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});</script>"""


def chromium(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    """Chromium with a fresh profile; in a private network namespace (only loopback) where the
    user may make one, so that nothing it tries leaves the machine."""
    command = [CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}", *args]
    if subprocess.run(["unshare", "-n", "true"], capture_output=True).returncode == 0:
        command = ["unshare", "-n", *command]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


def rendered(page: Path, tmp_path: Path) -> dict:
    """What Chromium rendered of ``page`` (the probe's record)."""
    probe = tmp_path / "probe.html"
    text = page.read_text(encoding="utf-8")
    probe.write_text(text.replace("<head>", "<head>" + HEAD_PROBE, 1).replace("</body>", BODY_PROBE + "</body>", 1))
    result = chromium(tmp_path, "--virtual-time-budget=20000", "--dump-dom", probe.as_uri())
    found = re.search(r'<pre id="dfgym-check">(.*?)</pre>', result.stdout, re.S)
    assert found, f"no probe record in Chromium's DOM; stderr: {result.stderr[-1500:]}"
    return json.loads(found.group(1))


def screenshot(page: Path, tmp_path: Path) -> np.ndarray:
    from PIL import Image

    shot = tmp_path / "screenshot.png"
    chromium(tmp_path, "--window-size=1400,2000", f"--screenshot={shot}", page.as_uri())
    with Image.open(shot) as image:
        return np.asarray(image.convert("L"))


class Cells(HTMLParser):
    """The text of every table cell, table by table, row by row."""

    def __init__(self) -> None:
        super().__init__()
        self.tables, self._cell = [], None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = ""

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.tables[-1][-1].append(self._cell)
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data


def cells(page: Path) -> list:
    parser = Cells()
    parser.feed(page.read_text(encoding="utf-8"))
    return parser.tables


@pytest.fixture(scope="module")
def eval_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    assert main(["eval", "--env", "PlanarReach-v1", "--env", "FrankaReach-v1", "--policy", "passivity", "--policy", "pd",
                 "--seeds", "0", "1", "--max-steps", "150", "--jobs", "1", "--no-progress", "--video", "--out", str(out)]) == 0
    return out


def test_eval_report_renders_in_chromium(eval_out, tmp_path):
    page = eval_out / "report.html"
    seen = rendered(page, tmp_path)
    assert seen["errors"] == []
    assert seen["tables"] == [3, 3]  # a header and a row per policy, per env
    assert len(seen["images"]) == 2 and all(ok and w > 0 and h > 0 for ok, w, h in seen["images"])
    assert len(seen["videos"]) == 4  # the first seed of each (env, policy), MP4 decoded by Chromium
    assert all(state >= 1 and width > 0 and duration > 0 for state, width, duration in seen["videos"])
    assert all(p.suffix == ".mp4" for p in (eval_out / "videos").iterdir())
    # the cells are the evaluation's numbers: table.md's rows (the same summary, with intervals)
    text = (eval_out / "table.md").read_text()
    for table in cells(page):
        for row in table[1:]:
            assert "| " + " | ".join(row) + " |" in text
    pixels = screenshot(page, tmp_path)
    assert pixels.shape == (2000, 1400) and pixels.std() > 10  # something was drawn


def test_sweep_report_renders_in_chromium(tmp_path):
    out = tmp_path / "sweep"
    assert main(["sweep", "--env", "PlanarReach-v1", "--policy", "passivity", "--param", "alpha=1,5", "--episodes", "2",
                 "--max-steps", "150", "--jobs", "1", "--no-progress", "--out", str(out)]) == 0
    seen = rendered(out / "report.html", tmp_path)
    assert seen["errors"] == [] and seen["tables"] == [3] and seen["videos"] == []
    assert len(seen["images"]) == 1 and seen["images"][0][1] > 0  # pareto.png
    rows = cells(out / "report.html")[0]
    assert [r[0].split(" ", 1)[1] for r in rows[1:]] == ["alpha=1", "alpha=5"]


def test_the_probe_sees_a_broken_image(tmp_path):
    """The check itself: an image that cannot be decoded is reported (width 0, a load error)."""
    from dfgym.html_report import write_report

    page = write_report(tmp_path / "report.html", "t", "c", [])
    page.write_text(page.read_text().replace("</body>", '<img src="data:image/png;base64,AAAA"></body>'))
    seen = rendered(page, tmp_path)
    assert seen["images"] == [[True, 0, 0]] and seen["errors"]
