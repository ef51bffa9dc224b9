"""report.html in a real browser: headless Chromium (Debian `chromium`, installed by .ci/run)
opens the file offline and must render its tables and decode every picture."""
from __future__ import annotations

import base64
import json
import os
import re
import shutil
import struct
import subprocess
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import pytest

import lagdyn
from reference.report import write
from reference.report.run import build

from test_report import BAD_INERTIA

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--host-resolver-rules=MAP * ~NOTFOUND"]            # offline: no name resolves
# Appended to a copy of the page: once it has loaded, it writes what the browser made of the
# tables and images into the DOM, which --dump-dom prints.
PROBE = """<script>
window.addEventListener("load", () => {
  const imgs = [...document.images].map(i => ({w: i.naturalWidth, h: i.naturalHeight,
      complete: i.complete, shown: i.getBoundingClientRect().width}));
  const tables = [...document.querySelectorAll("table")].map(t => ({rows: t.rows.length,
      height: t.getBoundingClientRect().height, cls: t.className,
      wider: t.getBoundingClientRect().right > document.documentElement.clientWidth + 1}));
  // the order of the headings and pictures down the page
  const order = [...document.querySelectorAll("h2[id], figure[id]")].map(e => e.id);
  const verdicts = [...document.querySelectorAll("table.verdicts tbody tr")].map(r => r.cells[2].textContent);
  const pre = document.createElement("pre");
  pre.id = "probe";
  pre.textContent = JSON.stringify({imgs, tables, order, verdicts, title: document.title,
      verdict: document.querySelector("h1 span").textContent});
  document.body.appendChild(pre);
});
</script>"""


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    d = tmp_path_factory.mktemp("html")
    urdf = d / "bad_inertia.urdf"
    urdf.write_text(BAD_INERTIA)
    out = {}
    for name, tolerance in (("course_rp", 1e-9), (str(urdf), 1e-9), ("course_rp", 1e-15)):
        robot = lagdyn.load(name)
        key = Path(name).stem + ("_strict" if tolerance < 1e-9 else "")
        folder = d / key
        write(build(robot, samples=20, seed=0, tolerance=tolerance), folder, ("html",))
        out[key] = folder / "report.html"
    return out


def screenshot(html: Path, png: Path, width: int = 1300, height: int = 4200) -> Path:
    """A PNG of the page as headless Chromium draws it."""
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--hide-scrollbars",
                        f"--window-size={width},{height}", f"--screenshot={png}", html.as_uri()],
                       capture_output=True, text=True, timeout=90)
    return png


def browse(html: Path, tmp: Path) -> dict:
    page = tmp / "page.html"
    page.write_text(html.read_text().replace("</body>", PROBE + "</body>"))
    with tempfile.TemporaryDirectory() as profile:
        p = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--virtual-time-budget=10000",
                            "--dump-dom", page.as_uri()], capture_output=True, text=True, timeout=90)
    found = re.search(r'<pre id="probe">(.*?)</pre>', p.stdout, re.S)
    assert found, f"Chromium did not render the page (exit {p.returncode}): {p.stderr[-2000:]}"
    return json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&"))


class _Resources(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs, self.tags = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        for k, v in attrs:
            if k in ("src", "href", "srcset", "poster", "data") and v:
                self.refs.append(v)


def test_html_is_one_self_contained_file(reports):
    for html in reports.values():
        text = html.read_text()
        parser = _Resources()
        parser.feed(text)
        assert "link" not in parser.tags and "script" not in parser.tags and "iframe" not in parser.tags
        assert parser.refs and all(r.startswith("data:image/png;base64,") for r in parser.refs)
        assert "url(" not in text and "@import" not in text
        for ref in parser.refs:                    # each picture is a whole PNG
            png = base64.b64decode(ref.split(",", 1)[1])
            assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[-8:-4] == b"IEND"
            width, height = struct.unpack(">II", png[16:24])
            assert width > 300 and height > 200


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                    reason="Debian's chromium is not installed (.ci/run installs it; under CI this fails)")
def test_chromium_renders_tables_and_images(reports, tmp_path):
    seen = browse(reports["course_rp"], tmp_path)
    assert seen["title"] == "lagdyn report: course-rp — PASS" and seen["verdict"] == "PASS"
    # the heatmap of M, the error distributions and the sweep, all decoded and laid out
    assert len(seen["imgs"]) == 3
    for img in seen["imgs"]:
        assert img["complete"] and img["w"] > 300 and img["h"] > 200 and img["shown"] > 100
    # summary, engines, verdicts, five comparisons, worst cases, checks, joints, inertias, versions
    assert len(seen["tables"]) >= 12
    assert all(t["rows"] >= 2 and t["height"] > 20 for t in seen["tables"])
    assert not any(t["wider"] for t in seen["tables"])            # nothing runs off the page
    # the pictures right after lagdyn's fast path vs the engines, by name, not by position
    order = seen["order"]
    at = order.index("lagdyn")
    assert order[at + 1:at + 5] == ["pictures", "heatmap_M", "errors", "sweep"]
    assert order.index("verdicts") < at < order.index("lagrange_euler")
    assert all(v.startswith("PASS: lagdyn, pinocchio and mujoco agree") for v in seen["verdicts"])


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                    reason="Debian's chromium is not installed (.ci/run installs it; under CI this fails)")
def test_chromium_renders_a_failing_report(reports, tmp_path):
    """MuJoCo refuses this URDF: the page still renders, says FAIL, and keeps lagdyn vs Pinocchio's
    pictures."""
    seen = browse(reports["bad_inertia"], tmp_path)
    assert seen["verdict"] == "FAIL"
    assert len(seen["imgs"]) == 3 and all(i["w"] > 0 and i["h"] > 0 for i in seen["imgs"])
    text = reports["bad_inertia"].read_text()
    assert "Why it fails" in text and "inertia must satisfy A + B &gt;= C" in text


@pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                    reason="Debian's chromium is not installed (.ci/run installs it; under CI this fails)")
def test_chromium_shows_the_verdict_and_the_note_once(reports, tmp_path):
    """At a tolerance below MuJoCo's inertia floor: the verdict names MuJoCo, the note saying
    why is one row of Notes, and the comparison rows point to it by number; the page drawn."""
    seen = browse(reports["course_rp_strict"], tmp_path)
    assert seen["verdict"] == "FAIL"
    assert "FAIL: engine mujoco disagrees with lagdyn and the other engines (known cause: note 1)" in seen["verdicts"]
    text = reports["course_rp_strict"].read_text()
    tables = dict(re.findall(r'<table class="(\w+)">(.*?)</table>', text, re.S))
    assert "raised by 1e-14" in tables["notes"] and "raised by 1e-14" in tables["engine_list"]
    for name in ("lagdyn", "lagrange_euler", "newton_euler", "engines", "verdicts"):
        assert "raised by" not in tables.get(name, ""), name              # said once, in Notes
    assert "FAIL: note 1" in tables["lagdyn"]
    png = screenshot(reports["course_rp_strict"], tmp_path / "report.png")
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", data[16:24]) == (1300, 4200)
