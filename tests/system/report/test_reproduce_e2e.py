"""``stickslip reproduce --quick`` end to end on worker processes: Ctrl-C, then ``--resume``."""

import json

import pytest

import stickslip.experiments  # noqa: F401  (registers every experiment)
from stickslip.report.reproduce import RECORD


@pytest.mark.slow
@pytest.mark.xdist_group("phase-maps")  # after the benchmark pipeline's test, on its worker: the maps it computed
def test_ctrl_c_of_a_real_quick_run_on_worker_processes_then_resume(tmp_path):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) stops a real ``reproduce --quick`` on 2
    workers with 130, the finished experiments kept; ``--resume`` then runs only the others, exit 0."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "stickslip.cli", "reproduce", "--quick", "--workers", "2", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and len(list(out.glob("*/run.json"))) < 6:
        time.sleep(0.5)
    time.sleep(2.0)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err[-2000:]
    rec = json.loads((out / RECORD).read_text())
    done = [n for n, s in rec["steps"].items() if s["status"] == "complete"]
    assert rec["status"] == "interrupted" and done and rec["missing"]
    res = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=900, check=False)
    assert res.returncode == 0, res.stderr[-2000:]
    rec = json.loads((out / RECORD).read_text())
    assert rec["status"] == "complete" and all(rec["steps"][n]["status"] == "kept" for n in done)
    assert "Nothing: every experiment completed" in (out / "report.html").read_text()
    assert_whole_quick_report(out)
    assert_quick_benchmark(out / "benchmark")


def assert_quick_benchmark(out) -> None:  # type: ignore[no-untyped-def]
    """The quick benchmark (``run benchmark --quick``, as reproduce runs it): a row for every variant, the
    robust PID's too (its limit ratios), 4 robots and the 4 changes, 1 seed, no controller below its bound."""
    import numpy as np
    import xarray as xr

    from stickslip.control.design import DESIGNS

    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {*DESIGNS, "nominal_pid", "oracle_pid", "robust_pid", "min-time"}
    assert all(np.isfinite(row["limit_ratio_median"]) and row["limit_ratio_median"] >= 1.0
               for row in summary.values())  # fmt: skip
    with xr.open_dataset(out / "benchmark.nc", engine="scipy") as ds:
        assert ds.condition.size == 4 + 4 and ds.seed.size == 1
        assert np.all(ds.iae.values >= ds.limit_iae.values[None, :, None])


def assert_whole_quick_report(out) -> None:  # type: ignore[no-untyped-def]
    """The whole quick report (tests/system/report/test_report_browser.py opens one of two experiments in a
    browser): every figure of every experiment embedded as a whole PNG, the tables, the closed-loop and
    benchmark results, every deviation, the quick banner."""
    import base64
    import re

    from stickslip.report.deviations import DEVIATIONS

    page = (out / "report.html").read_text()
    images = re.findall(r'<img src="data:image/png;base64,([^"]+)"', page)
    figures = sum(1 for d in out.iterdir() if d.is_dir() for _ in d.glob("*.png"))
    assert len(images) > 50 and len(images) == figures  # every figure of every experiment is in the page
    for data in images:
        png = base64.b64decode(data, validate=True)
        assert png.startswith(b"\x89PNG\r\n\x1a\n") and png.endswith(b"IEND\xaeB`\x82")
    assert page.count("<table>") > 30
    closed = page.split('id="closed-loop"')[1].split('id="benchmark"')[0]
    assert "<td>translate</td>" in closed and "<td>robust-friction</td>" in closed
    captions = re.findall(r"<caption>([^<]*)</caption>", page)
    assert any(c.startswith("Benchmark") and "every controller variant" in c for c in captions)
    deviations = page.split('id="deviation-table"')[1].split("</table>")[0].split("<tbody>")[1]
    assert deviations.count("<tr>") == len(DEVIATIONS)
    assert 'id="quick-banner"' in page
    record = json.loads((out / RECORD).read_text())
    assert record["status"] == "complete" and record["settings"]["quick"] is True
    # every manifest (experiments, the benchmark's sweeps) and scenario's metrics hold their schema
    import jsonschema

    from stickslip.common.schemas import load_schema

    manifests = sorted(out.rglob("run.json"))
    metrics = sorted(out.rglob("metrics.json"))
    assert len(manifests) > 25 and len(metrics) > 10
    for path in manifests:
        jsonschema.validate(json.loads(path.read_text()), load_schema("run"))
    for path in metrics:
        jsonschema.validate(json.loads(path.read_text()), load_schema("metrics"))
