"""The one-file HTML report, loaded in a real browser (Debian's headless Chromium).

The browser renders the page of a tiny suite; the test reads the rendered DOM (every table and
figure present, every image decoded by the browser itself), Chromium's network log (no request
from the page: a control page with one external image proves the log would show it) and a
screenshot (not blank). No browser or driver is downloaded. Without Chromium on ``PATH`` the
browser tests skip with one line saying how to enable them, unless ``CI`` is set (``.ci/run``,
which installs Chromium) or ``ROBENCH_BROWSER_TESTS=1`` asks for them: then a missing browser
fails."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]


INSTALL = "`apt-get install -y chromium` (as root; .ci/run does it when it is absent)"


def browser_required(environ=os.environ) -> bool:
    """Whether a missing browser fails the tests rather than skipping them: in CI (``CI`` set
    to anything but ``0``/``false``) or when ``ROBENCH_BROWSER_TESTS=1`` asks for them."""

    def on(name: str) -> bool:
        return environ.get(name, "").strip().lower() not in ("", "0", "false", "no")

    return on("CI") or on("ROBENCH_BROWSER_TESTS")


def _find_chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _chromium() -> str:
    path = _find_chromium()
    if path:
        return path
    if browser_required():
        pytest.fail(f"no Chromium to test the HTML report in: {INSTALL}", pytrace=False)
    pytest.skip(f"no Chromium on PATH: {INSTALL}, or set ROBENCH_BROWSER_TESTS=1 to require it")


@pytest.fixture(scope="module")
def browser() -> str:
    """The browser, found before the page is built (a skip costs no training)."""
    return _chromium()


def test_a_missing_browser_fails_in_ci_or_when_asked_and_skips_otherwise():
    assert browser_required({"CI": "true"}) and browser_required({"ROBENCH_BROWSER_TESTS": "1"})
    assert not browser_required({})
    assert not browser_required({"CI": "0", "ROBENCH_BROWSER_TESTS": ""})


def _browse(page: Path, tmp: Path, *extra: str) -> subprocess.CompletedProcess:
    profile = tmp / f"profile-{len(list(tmp.glob('profile-*')))}"
    return subprocess.run(
        [
            _chromium(),
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            "--virtual-time-budget=8000",  # the load event (and the page's self-check) runs
            *extra,
            page.resolve().as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def _page_requests(netlog: Path) -> list[str]:
    """URLs the page asked the network for: the requests Chromium started on behalf of a
    document (an initiator that is an origin, here ``null`` for a file), not its own
    background ones (initiator ``not an origin``)."""
    log = json.loads(netlog.read_text())
    start = log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
    urls = []
    for e in log["events"]:
        params = e.get("params", {})
        if e["type"] != start or "url" not in params:  # an end of a job: its error only
            continue
        url = params["url"]
        if params.get("initiator") != "not an origin" and not url.startswith(("file:", "data:")):
            urls.append(url)  # not the page itself nor its inline images
    return urls


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> tuple[Path, str]:
    from robench.report import build_report
    from robench.report.html import write_html
    from robench.study.executors import LocalExecutor
    from robench.study.runner import run_suite
    from robench.study.suite import build_suite

    tmp = tmp_path_factory.mktemp("html")
    suite = build_suite(
        {
            "name": "tiny-html",
            "tasks": ["inverted-pendulum", "reacher"],
            "methods": {
                "dr-g": {"episodes_per_round": 4},
                "db-uor": {"k": [0, 1, 21], "blocks": 4},
            },
            "seeds": [2, 3],
            "budget": {"env_steps": 800},
            "ppo": {"defaults": {"steps_per_iteration": 0, "num_envs": 4, "n_epochs": 1}},
            "evaluation": {
                "test_sets": ["in-range", "out-of-range"],
                "test_size": 4,
                "grid_cells": 2,
                "grid_per_cell": 1,
                "curve": {"every": 0.5, "size": 3},
            },
        }
    )
    assert run_suite(suite, tmp, LocalExecutor(workers=2)).failed == 0
    report = build_report(tmp, "tiny-html", n_resamples=200)
    path = write_html(report, tmp / "report.html", with_paper=True)
    return path, path.read_text()


def test_the_page_is_self_contained(page):
    _, html = page
    refs = re.findall(r'(?:src|href)="([^"]*)"', html) + re.findall(r"url\(([^)]*)\)", html)
    assert refs and all(r.startswith(("data:image/png;base64,", "#")) for r in refs), [
        r[:40] for r in refs if not r.startswith(("data:", "#"))
    ]
    assert "<script src" not in html and "<link" not in html
    # the text tables' labels, the paper's values beside the in-range tables, the provenance
    assert "DB-UOR (k=21)" in html and "InvertedPendulum" in html and "paper " in html
    assert "Provenance: 16 of 16 planned trials done" in html
    assert "<strong>" in html and "&lt;" not in html  # the best cells bold, nothing escaped twice


def test_a_real_browser_renders_every_table_and_figure(browser, page, tmp_path):
    path, html = page
    tables, images = html.count("<table>"), html.count("<img ")
    # 2 test sets × 4 metrics × (table + statistics), 2 × (references + 4 metrics) across
    # tasks, 1 of diagnostics; per task 6 figures, 2 across tasks, 2 × 4 × 3 aggregate ones
    assert (tables, images) == (2 * 8 + 2 * 5 + 1, 2 * 6 + 2 + 2 * 4 * 3)
    done = _browse(path, tmp_path, f"--log-net-log={tmp_path / 'net.json'}", "--dump-dom")
    dom = done.stdout
    assert done.returncode == 0 and "</html>" in dom, done.stderr[-500:]
    assert dom.count("<table>") == tables
    assert f'data-images="{images}"' in dom and 'data-broken-images="0"' in dom
    assert dom.count('data-loaded="yes"') == images and 'data-loaded="no"' not in dom
    for anchor in re.findall(r'href="#([^"]+)"', html):  # the contents list's targets exist
        assert f'id="{anchor}"' in dom, anchor
    assert _page_requests(tmp_path / "net.json") == []


def test_the_network_check_would_see_an_external_request(browser, tmp_path):
    control = tmp_path / "control.html"
    control.write_text('<html><body><img src="http://example.invalid/x.png"></body></html>')
    _browse(control, tmp_path, f"--log-net-log={tmp_path / 'net.json'}", "--dump-dom")
    assert _page_requests(tmp_path / "net.json") == ["http://example.invalid/x.png"]


def test_a_screenshot_of_the_page_is_not_blank(browser, page, tmp_path):
    import matplotlib.image

    path, _ = page
    shot = tmp_path / "report.png"
    done = _browse(path, tmp_path, "--window-size=1280,2400", f"--screenshot={shot}")
    assert shot.exists(), done.stderr[-500:]
    pixels = matplotlib.image.imread(shot)
    assert pixels.shape[:2] == (2400, 1280)
    assert float(np.asarray(pixels[..., :3]).std()) > 0.05  # text, tables, figures: not blank
    keep = Path(__file__).resolve().parent.parent / "results" / "html-report-screenshot.png"
    keep.parent.mkdir(exist_ok=True)
    shutil.copyfile(shot, keep)  # for a person to look at (results/ is not committed)


MEASURE = """<script>
  // the test's own measurements, read back from the dumped DOM
  window.addEventListener("load", function () {
    var shrunk = 0, figures = document.querySelectorAll(".figure-wrap img");
    for (var i = 0; i < figures.length; i++) {
      if (figures[i].getBoundingClientRect().width < figures[i].naturalWidth - 1) { shrunk++; }
    }
    var wraps = document.querySelectorAll(".table-wrap"), scrolling = 0, shadowed = 0;
    for (var j = 0; j < wraps.length; j++) {
      if (wraps[j].scrollWidth > wraps[j].clientWidth) { scrolling++; }
      if (getComputedStyle(wraps[j]).backgroundImage.indexOf("radial-gradient") >= 0) {
        shadowed++;
      }
    }
    document.body.setAttribute("data-figures", figures.length);
    document.body.setAttribute("data-shrunk", shrunk);
    document.body.setAttribute("data-tables", wraps.length);
    document.body.setAttribute("data-scrolling", scrolling);
    document.body.setAttribute("data-shadowed", shadowed);
  });
</script>
</body>"""


@pytest.mark.parametrize("width", [420, 1280])
def test_a_phone_keeps_figures_readable_and_shows_that_tables_scroll(
    browser, page, tmp_path, width
):
    """Issue 37: at 420 px the figures shrank to a third (text about 3 px high) and tables were
    cut at the right edge with nothing to show they scroll. On a phone a figure keeps its own
    size and scrolls sideways; every table's box draws a shadow at an edge with more beyond."""
    _, html = page
    measured = tmp_path / "measured.html"
    measured.write_text(html.replace("</body>", MEASURE, 1))
    done = _browse(measured, tmp_path, f"--window-size={width},2000", "--dump-dom")
    attrs = dict(
        re.findall(r'data-(figures|shrunk|tables|scrolling|shadowed)="(\d+)"', done.stdout)
    )
    assert len(attrs) == 5, done.stderr[-500:]
    figures, shrunk = int(attrs["figures"]), int(attrs["shrunk"])
    assert figures == html.count("<img ") and int(attrs["tables"]) == html.count("<table>")
    assert int(attrs["shadowed"]) == int(attrs["tables"])
    if width == 420:
        assert shrunk == 0  # each at its own size, in a box that scrolls
        assert int(attrs["scrolling"]) > 0
    else:
        assert shrunk > 0  # a wide figure fits the column on a screen
