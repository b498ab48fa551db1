"""``arbiter report DIR --html``: a self-contained page (no external reference), its tables,
plots and run player; and the page in a real headless Chromium (Debian's package)."""
from __future__ import annotations

import base64
import html
import io
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from arbiter_core.cli import app as cli
from arbiter_core.views.html_report import build_html, chosen_runs, write_html_report
from arbiter_core.results.tables import TABLE6_COLUMNS, table5_view
from seeing_run import make_run

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver") or ("/usr/bin/chromedriver" if os.path.exists("/usr/bin/chromedriver") else None)


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    """The small real experiment with its HTML report, its summary given intervals and Holm levels
    (as the statistics branch writes them) and an extra sweep heat map under plots/."""
    out, _ = make_run(tmp_path_factory.mktemp("html"))
    summary = json.loads((out / "summary.json").read_text())
    for k, row in enumerate(summary["table5"]):
        for key in ("T", "stalls", "F"):
            row[f"{key}_ci"] = [row[key] - 10.0 - k, row[key] + 12.0 + k]
    for row in summary["table6"]:
        row["F_holm"] = 90.0
    (out / "summary.json").write_text(json.dumps(summary))
    Image.new("RGB", (60, 40), (200, 30, 30)).save(out / "plots" / "sweep_b_k1.png")
    write_html_report(out, runs_per_system=1)
    return out, summary


def page(out: Path) -> str:
    return (out / "report.html").read_text(encoding="utf-8")


def test_the_page_references_nothing_outside_itself(report_dir):
    text = page(report_dir[0])
    refs = re.findall(r'\b(?:src|href|action|poster|data)\s*=\s*"([^"]*)"', text)
    assert refs and all(r.startswith("data:image/png;base64,") for r in refs), [r[:40] for r in refs if not r.startswith("data:")]
    assert not re.search(r"https?://|file:|url\(|@import|<link\b|<iframe\b", text, re.I)
    assert "Content-Security-Policy" in text and "default-src 'none'" in text


def test_every_plot_is_embedded_and_decodes(report_dir):
    out, _ = report_dir
    uris = re.findall(r'<img alt="([^"]+)" src="data:image/png;base64,([^"]+)"', page(out))
    names = sorted(p.stem for p in (out / "plots").glob("*.png"))
    assert sorted(n for n, _ in uris) == names and "sweep_b_k1" in names
    for name, data in uris:
        raw = base64.b64decode(data)
        assert raw == (out / "plots" / f"{name}.png").read_bytes()
        assert Image.open(io.BytesIO(raw)).size[0] > 0


def test_tables_hold_the_summary_numbers_with_intervals(report_dir):
    out, summary = report_dir
    text = page(out)
    t5 = re.search(r'<table id="table5".*?</table>', text, re.S).group(0)
    rows = re.findall(r"<tr>(.*?)</tr>", t5.split("<tbody>")[1], re.S)
    assert len(rows) == len(summary["table5"]) == 2
    for row, want in zip(rows, summary["table5"]):
        cells = re.findall(r'<td[^>]*data-value="([^"]*)">(.*?)</td>', row)
        assert cells[2][0] == want["system"]
        assert float(cells[5][0]) == pytest.approx(want["F"])
        lo, hi = want["F_ci"]
        assert f'[{lo:.0f}, {hi:.0f}]' in cells[5][1]
    t6 = re.search(r'<table id="table6".*?</table>', text, re.S).group(0)
    assert "F (Holm)" in t6 and 'data-value="90.0"' in t6


def test_each_table_lists_its_columns_once(report_dir):
    text = page(report_dir[0])
    summary = report_dir[1]
    table5 = table5_view(summary["table5"], summary["figure_headings"])[1]   # the Markdown's columns
    for table_id, columns in (("table5", table5), ("table6", TABLE6_COLUMNS)):
        table = re.search(rf'<table id="{table_id}".*?</table>', text, re.S).group(0)
        assert re.findall(r"<th\b[^>]*>(.*?)</th>", table) == [html.escape(h) for _, h in columns]
        row = re.findall(r"<tr>(.*?)</tr>", table.split("<tbody>")[1], re.S)[0]
        assert len(re.findall(r"<td", row)) == len(columns)


@pytest.mark.parametrize("confidence, label", [(0.95, "95 % interval"), (0.9, "90 % interval"),
                                               (0.995, "99.5 % interval")])
def test_the_interval_level_is_the_summarys(report_dir, confidence, label):
    out, summary = report_dir
    text = build_html(out, {**summary, "intervals": {**summary.get("intervals", {}), "confidence": confidence}},
                      runs_per_system=0)
    assert f"Brackets: {label}, where the summary has one." in text


def test_the_player_gets_the_best_and_worst_run_of_each_system(report_dir):
    out, summary = report_dir
    picks = chosen_runs(summary, 1)
    by_system = {}
    for r in summary["stages"][0]["runs"]:
        by_system.setdefault(r["system"], []).append(r)
    want = []
    for system, rs in by_system.items():
        rs.sort(key=lambda r: (r["F"], r["run_id"]))
        want += [rs[0]["run_id"], rs[-1]["run_id"]]
    assert [rid for rid, _ in picks] == want
    data = json.loads(re.search(r'<script type="application/json" id="arbiter-runs">(.*?)</script>',
                                page(out), re.S).group(1))
    assert [r["id"] for r in data["runs"]] == want
    first = data["runs"][0]
    trace = np.load(out / next(json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()
                               if json.loads(line)["run_id"] == first["id"])["trace"])
    np.testing.assert_allclose(first["x"][:-1], trace["x"], atol=1e-3)
    # the player's last step is the run's end state: its final pose and every door it crossed
    assert first["end"] is True and first["x"][-1] == pytest.approx(float(trace["end_pose"][0]), abs=1e-3)
    assert first["t"][-1] == pytest.approx(float(trace["end_time"]), abs=0.01)
    n = len(first["t"])
    assert sum(at <= n - 1 for at in first["doorClosedAt"]) == int(trace["end_doors_closed"].sum())
    assert len(data["worlds"]["M1"]["doors"]) == 5


def test_no_players_when_asked_for_none(report_dir, tmp_path):
    out, summary = report_dir
    text = build_html(out, summary, runs_per_system=0)
    assert "arbiter-runs" not in text and "<canvas" not in text and 'id="table5"' in text


def test_runs_without_traces_get_no_player(report_dir, tmp_path):
    out, summary = report_dir
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    recs = [json.loads(line) for line in (copy / "runs.jsonl").read_text().splitlines()]
    (copy / "runs.jsonl").write_text("".join(json.dumps({**r, "trace": None}) + "\n" for r in recs))
    text = build_html(copy, summary, runs_per_system=1)
    assert "arbiter-runs" not in text and 'id="table6"' in text


def test_cli_report_html(report_dir, capsys):
    out, _ = report_dir
    code = cli.main(["report", str(out), "--html", "--html-runs", "0", "--no-plots"])
    assert code == 0 and f"html report in {out / 'report.html'}" in capsys.readouterr().out
    assert "<canvas" not in page(out)
    write_html_report(out, runs_per_system=1)  # back to the page the other tests read


# -- the page in a real browser -------------------------------------------------------------------

def _browser(tmp_path: Path):
    if not (CHROMIUM and CHROMEDRIVER):
        reason = "no headless Chromium here (Debian: apt-get install chromium chromium-driver)"
        if os.environ.get("CI"):
            pytest.fail(f"{reason}; .ci/run installs it on CI")
        pytest.skip(reason)
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (the test extra has it)")
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for arg in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                f"--user-data-dir={tempfile.mkdtemp(dir=tmp_path)}", "--window-size=1200,1400"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


def test_the_page_in_headless_chromium(report_dir, tmp_path):
    out, summary = report_dir
    driver = _browser(tmp_path)
    try:
        driver.get((out / "report.html").resolve().as_uri())
        js = driver.execute_script
        # every image decodes
        widths = js("return Array.from(document.images).map(function(i){return [i.complete, i.naturalWidth];})")
        assert len(widths) == len(list((out / "plots").glob("*.png"))) and all(c and w > 0 for c, w in widths)

        # the tables hold the summary's numbers
        def column(table: str, key: str) -> list[str]:
            return js("var t=document.getElementById(arguments[0]), key=arguments[1], c=-1;"
                      "Array.from(t.tHead.rows[0].cells).forEach(function(h, i){if(h.dataset.key===key)c=i;});"
                      "return Array.from(t.tBodies[0].rows).map(function(r){return r.cells[c].dataset.value;});",
                      table, key)
        assert [float(v) for v in column("table5", "F")] == pytest.approx([r["F"] for r in summary["table5"]])
        assert column("table5", "system") == [r["system"] for r in summary["table5"]]
        assert [float(v) for v in column("table5", "T")] == pytest.approx([r["T"] for r in summary["table5"]])

        # sorting by clicking a header
        header = driver.find_element("css selector", '#table5 th[data-key="F"]')
        header.click()
        assert [float(v) for v in column("table5", "F")] == sorted(r["F"] for r in summary["table5"])
        header.click()
        assert [float(v) for v in column("table5", "F")] == sorted((r["F"] for r in summary["table5"]), reverse=True)
        assert header.get_attribute("data-sort") == "desc"

        # the slider moves the robot
        start = js("return [window.arbiterPlayer.x, window.arbiterPlayer.y, window.arbiterPlayer.index]")
        data = json.loads(driver.find_element("id", "arbiter-runs").get_attribute("textContent"))
        run = data["runs"][0]
        k = next(i for i in range(len(run["x"])) if abs(run["x"][i] - run["x"][0]) + abs(run["y"][i] - run["y"][0]) > 0.3)
        js("var s=document.getElementById('time-slider');s.value=arguments[0];s.dispatchEvent(new Event('input'));", k)
        moved = js("return [window.arbiterPlayer.x, window.arbiterPlayer.y, window.arbiterPlayer.index]")
        assert start == [run["x"][0], run["y"][0], 0]
        assert moved == [run["x"][k], run["y"][k], k]
        canvas = driver.find_element("id", "maze")
        assert float(canvas.get_attribute("data-robot-x")) == run["x"][k]
        assert f"t = {run['t'][k]:.1f} s" in driver.find_element("id", "caption").text

        # play advances, pause stops
        driver.find_element("id", "play").click()
        js("window.__t0=performance.now();")
        driver.set_script_timeout(10)
        played = driver.execute_async_script(
            "var done=arguments[arguments.length-1];var i0=window.arbiterPlayer.index;"
            "(function wait(){if(window.arbiterPlayer.index>i0)done(window.arbiterPlayer.index);"
            "else setTimeout(wait,50);})();")
        assert played > k
        driver.find_element("id", "play").click()
        assert js("return window.arbiterPlayer.playing") is False

        # a screenshot that is not blank, and no console errors
        driver.find_element("id", "player").location_once_scrolled_into_view
        shot = tmp_path / "report.png"
        assert driver.save_screenshot(str(shot))
        pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=float)
        assert pixels.std() > 20 and len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50
        errors = [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
        assert errors == []
    finally:
        driver.quit()
