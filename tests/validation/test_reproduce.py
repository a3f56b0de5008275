"""``foamshear reproduce`` end to end on the tiny ``test`` preset, and its report in a real browser.

One reproduction (about 10–20 s) serves every test of this module: the figures exist, the report's
table carries the numbers the analysis computed from the store (recomputed here independently),
a second call recomputes nothing, and headless Chromium opens the report with no console error
and every figure drawn.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import os
import re
import select
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from foamshear.analysis import PhaseCrossover
from foamshear.cli import app
from foamshear.model.packing import Packing
from foamshear.paper.report import format_value
from foamshear.paper.reproduce import PRESETS, reproduce
from foamshear.workflow.store import Store
from foamshear.workflow.sweep import expand

FIGURES = [
    "fig2_kv_profiles_solid_liquid",
    "fig3_kv_profiles_beta1",
    "fig4_kv_total_phase",
    "fig5_kv_crossover_frequencies",
    "fig6_flow_curve",
    "fig11_velocity_profiles",
    "fig12_total_phase",
    "fig13_crossover_ratios",
]


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory) -> tuple[Path, dict[str, Any]]:
    out = tmp_path_factory.mktemp("reproduce")
    lines: list[str] = []
    results = reproduce("test", out, executor="local", log=lines.append)
    assert any("N_t = 160" in line for line in lines)  # the sizes are printed at the start
    return out, results


def test_every_figure_and_the_report_are_written(reproduced) -> None:
    out, results = reproduced
    for stem in FIGURES:
        for ext in (".png", ".pdf"):
            p = out / "figures" / (stem + ext)
            assert p.is_file() and p.stat().st_size > 5000, p
    assert (out / "report.html").is_file() and (out / "results.json").is_file()
    assert (out / "sweep.nc").is_file() and (out / "sweep.toml").is_file()
    n_points = len(expand(PRESETS["test"].sweep_spec()))
    assert results["points"] == n_points == results["computed_now"] and not results["failed"]


def test_every_packing_of_the_series_has_its_pressure_in_the_state_point_table(reproduced):
    """The test preset has no quasistatic part: p only (read from the packings, no new run)."""
    out, results = reproduced
    rows = results["state_points"]
    preset = PRESETS["test"]
    assert [r["phi"] for r in rows] == sorted({phi for phi, _ in preset.series()})
    store = Store(out / "store", create=False)
    for r in rows:
        assert r["status"] == "ok" and "G0" not in r and "sigma_y" not in r
        key = next(p.packing_key for p in expand(preset.sweep_spec()) if p.packing.phi == r["phi"])
        packing = Packing.load(store.packing_dir(key) / "packing.gsd")
        assert r["pressure"] == pytest.approx(packing.attrs["pressure"])
    assert rows[-1]["pressure"] > rows[0]["pressure"] > 0  # further from jamming at higher φ
    assert "Every state point: p, φ − φ_J, G₀, σ_y" in (out / "report.html").read_text()


def test_the_printed_plan_counts_the_steps_the_engine_takes(reproduced) -> None:
    """The plan's step count (and so the time estimate) per protocol is the engine's, also now
    that the default step differs between the protocols."""
    _out, results = reproduced
    for protocol in ("oscillatory", "steady"):
        assert results["plan"]["steps"][protocol] == results["engine"][protocol]["steps"] > 0


def test_the_table_holds_the_values_computed_from_the_store(reproduced) -> None:
    out, results = reproduced
    preset = PRESETS["test"]
    store = Store(out / "store")
    # recompute ω_p and n of the reference series from the stored records, independently
    pts = [
        p
        for p in expand(preset.sweep_spec())
        if p.protocol == "oscillatory"
        and (p.packing.phi, p.run.damping) == (preset.phi_ref, preset.damping_ref)
    ]
    w = np.array([p.run.omega for p in pts])
    d = np.array([store.read_json(p.key, "analysis.json")["total_phase"]["Delta"] for p in pts])
    pc = PhaseCrossover(m=preset.crossover_m, min_points=preset.crossover_min_points).compute(w, d)
    rows = {r["quantity"]: r for r in results["comparison"]}
    assert rows["simulation, phi = 0.86, b* = 2: omega_p"]["value"] == pytest.approx(pc.omega_p)
    assert rows["simulation, low-omega exponent n"]["value"] == pytest.approx(pc.n)
    assert len(rows) == len(results["comparison"]) == 14  # every reference number of the paper
    measured = [r for r in results["comparison"] if r["value"] is not None]
    assert len(measured) >= 8
    for r in results["comparison"]:
        assert r["agree"] in ("agrees", "disagrees", "undetermined", "n/a")
        if r["value"] is None and r["agree"] != "n/a":  # not measured: never agrees
            assert r["agree"] == "undetermined" and "not measured" in r["note"]
    # the HTML shows exactly these numbers, and the misses as misses
    text = (out / "report.html").read_text()
    table = text[text.index('<table class="comparison">') : text.index("</table>")]
    cells = re.findall(r'<td class="num">(.*?)</td>', table)
    assert len(cells) == 14
    for r, cell in zip(results["comparison"], cells, strict=True):
        shown = html.unescape(cell)
        if r["value"] is None:
            assert "not measured" in shown
        else:
            assert shown.startswith(format_value(r["value"], r["err"]))
    n_no = sum(r["agree"] == "disagrees" for r in results["comparison"])
    assert table.count('class="no"') == n_no


def test_a_second_call_recomputes_nothing_and_gives_the_same_numbers(reproduced) -> None:
    out, results = reproduced
    runner = CliRunner()
    res = runner.invoke(
        app,
        ["reproduce", "--preset", "test", "--out", str(out), "--executor", "local", "--no-linear"],
    )
    assert res.exit_code == 0, res.output
    again = json.loads((out / "results.json").read_text())
    assert again["computed_now"] == 0 and again["skipped"] == results["points"]
    assert [r["value"] for r in again["comparison"]] == [r["value"] for r in results["comparison"]]


def test_cli_rejects_contradicting_options(tmp_path) -> None:
    res = CliRunner().invoke(
        app, ["reproduce", "--full", "--preset", "test", "--out", str(tmp_path)]
    )
    assert res.exit_code == 2 and "contradict" in res.output
    res = CliRunner().invoke(app, ["reproduce", "--preset", "huge", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "not known" in res.output


# ------------------------------------------------------------------------------ the browser
CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None
)
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


class DevTools:
    """Chromium driven over the DevTools protocol on a pipe (fd 3 in, fd 4 out): no websocket."""

    def __init__(self, exe: str, profile: Path) -> None:
        shell = 'exec "$0" "$@" 3<&0 4>&1 0</dev/null 1>/dev/null'
        cmd = [
            "/bin/sh",
            "-c",
            shell,
            exe,
            *FLAGS,
            f"--user-data-dir={profile}",
            "--remote-debugging-pipe",
            "about:blank",
        ]
        self.proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL
        )
        self.buffer = b""
        self.last_id = 0
        self.events: list[dict[str, Any]] = []

    def _read(self, timeout: float) -> dict[str, Any]:
        end = time.monotonic() + timeout
        assert self.proc.stdout is not None
        while b"\0" not in self.buffer:
            left = end - time.monotonic()
            if left <= 0:
                raise TimeoutError("no message from chromium")
            ready, _, _ = select.select([self.proc.stdout], [], [], left)
            if ready:
                chunk = os.read(self.proc.stdout.fileno(), 1 << 20)
                if not chunk:
                    raise RuntimeError("chromium closed the DevTools pipe")
                self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        data: dict[str, Any] = json.loads(message)
        return data

    def send(
        self,
        method: str,
        params: dict[str, Any] | None = None,
        session: str | None = None,
        timeout: float = 60,
    ) -> dict[str, Any]:
        self.last_id += 1
        msg: dict[str, Any] = {"id": self.last_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        assert self.proc.stdin is not None
        self.proc.stdin.write(json.dumps(msg).encode() + b"\0")
        self.proc.stdin.flush()
        while True:
            m = self._read(timeout)
            if m.get("id") == self.last_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                result: dict[str, Any] = m.get("result", {})
                return result
            self.events.append(m)

    def wait_for(self, method: str, timeout: float = 60) -> dict[str, Any]:
        for i, e in enumerate(self.events):
            if e.get("method") == method:
                return self.events.pop(i)
        end = time.monotonic() + timeout
        while True:
            m = self._read(max(end - time.monotonic(), 0.01))
            if m.get("method") == method:
                return m
            self.events.append(m)

    def close(self) -> None:
        try:
            self.send("Browser.close", timeout=10)
        except (RuntimeError, TimeoutError, OSError):
            pass
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.close()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.proc.stdout.close()


def _blank(region: np.ndarray) -> bool:
    """True if a screenshot region is (almost) one colour."""
    gray = region[..., :3].astype(float).mean(axis=-1)
    return bool(gray.std() < 2.0 or np.mean(gray < 200) < 0.005)


@pytest.mark.skipif(
    CHROMIUM is None,
    reason="chromium is not installed (apt-get install chromium; .ci/run installs it)",
)
def test_report_opens_in_headless_chromium_with_every_figure_drawn(reproduced, tmp_path) -> None:
    import imageio.v3 as iio

    out, _ = reproduced
    report = out / "report.html"
    text = report.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)  # nothing external
    assert CHROMIUM is not None
    browser = DevTools(CHROMIUM, tmp_path / "profile")
    try:
        target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"
        ]
        for method in ("Page.enable", "Runtime.enable", "Log.enable"):
            browser.send(method, session=session)
        browser.send(
            "Emulation.setDeviceMetricsOverride",
            {"width": 1280, "height": 1000, "deviceScaleFactor": 1, "mobile": False},
            session=session,
        )
        browser.send("Page.navigate", {"url": report.resolve().as_uri()}, session=session)
        browser.wait_for("Page.loadEventFired")
        probe = (
            "JSON.stringify({loaded: document.body.getAttribute('data-figures-loaded'),"
            " rows: document.querySelectorAll('table.comparison tbody tr').length,"
            " height: document.documentElement.scrollHeight,"
            " boxes: Array.from(document.querySelectorAll('figure img')).map(function (i) {"
            " var r = i.getBoundingClientRect(); return [r.left + window.scrollX,"
            " r.top + window.scrollY, r.width, r.height, i.naturalWidth]; })})"
        )
        value = browser.send(
            "Runtime.evaluate", {"expression": probe, "returnByValue": True}, session=session
        )["result"]["value"]
        info = json.loads(value)
        shot = browser.send(
            "Page.captureScreenshot",
            {
                "format": "png",
                "captureBeyondViewport": True,
                "clip": {"x": 0, "y": 0, "width": 1280, "height": info["height"], "scale": 1},
            },
            session=session,
        )
    finally:
        browser.close()
    errors = [
        e["params"]
        for e in browser.events
        if e.get("method") == "Runtime.exceptionThrown"
        or (
            e.get("method") == "Runtime.consoleAPICalled"
            and e["params"].get("type") in ("error", "assert")
        )
        or (e.get("method") == "Log.entryAdded" and e["params"]["entry"].get("level") == "error")
    ]
    assert errors == [], errors
    n_png = len(
        [f for f in json.loads((out / "results.json").read_text())["figures"] if f.endswith(".png")]
    )
    assert info["loaded"] == f"{n_png}/{n_png}" and len(info["boxes"]) == n_png >= len(FIGURES)
    assert info["rows"] == 14
    image = iio.imread(io.BytesIO(base64.b64decode(shot["data"])))
    assert not _blank(image)
    for x, y, w, h, natural in info["boxes"]:
        assert natural > 0 and w > 100 and h > 100
        region = image[int(y) : int(y + h), int(x) : int(x + w)]
        assert region.size and not _blank(region), (x, y, w, h)
    assert math.isfinite(float(info["height"]))
