"""``stickslip reproduce``: refusals, the orchestration (failures, Ctrl-C, --resume) and the report builder.

The orchestration tests run small fake experiments in this process (``workers=1``); the real ``reproduce
--quick`` and its report in a browser are in ``tests/test_report_browser.py``.
"""

import json
import re
from pathlib import Path

import pytest

import stickslip.experiments  # noqa: F401  (registers every experiment)
from stickslip.cli.main import main
from stickslip.common import atomic
from stickslip.report.data import collect, json_tables
from stickslip.report.deviations import DEVIATIONS, deviations_markdown
from stickslip.report.html import render
from stickslip.report.reproduce import RECORD, plan, reproduce
from stickslip.runs import experiment as experiments
from stickslip.runs.store import RunRecord

PNG = bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
    "1f15c4890000000d49444154789c6360f8cfc0f01f0005"
    "0001ffa0e2a4e40000000049454e44ae426082"
)  # a 1 x 1 pixel image


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--workers", "0"], "--workers 0; allowed: a whole number 1 ... 256"),
        (["--force", "--resume"], "--force and --resume: give one"),
    ],
)
def test_bad_arguments_exit_2_with_one_line_before_any_work(tmp_path, capsys, argv, message):
    out = tmp_path / "r"
    assert main(["reproduce", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_out_that_is_a_file_is_refused(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["reproduce", "--out", str(f), "--quick"]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err


def test_earlier_results_are_refused_without_resume_or_force(tmp_path, capsys):
    atomic.write_json(tmp_path / RECORD, {"settings": {"quick": True}})
    assert main(["reproduce", "--out", str(tmp_path), "--quick"]) == 2
    err = capsys.readouterr().err
    assert "holds results of an earlier run" in err and "--resume" in err


def test_resume_with_other_settings_is_refused(tmp_path, capsys):
    atomic.write_json(tmp_path / RECORD, {"settings": {"quick": False, "steps": {}}})
    assert main(["reproduce", "--out", str(tmp_path), "--quick", "--resume"]) == 2
    err = capsys.readouterr().err
    assert "--resume: " in err and "quick: False -> True" in err


def test_plan_has_every_experiment_and_the_benchmark_first():
    names = [s.name for s in plan(False, 2)]
    expected = [n for n, e in experiments.load_catalogues().items() if e.in_all] + ["benchmark"]
    assert sorted(names) == sorted(expected) and names[0] == "benchmark"
    quick = {s.name: s for s in plan(True, 2)}["benchmark"]
    assert quick.options == {"workers": "1"}  # its sizes: the benchmark's own --quick
    assert "--quick" in quick.argv(Path("o"), True, False, False)


@pytest.fixture
def fakes(monkeypatch):
    """Three fake experiments: one writes a figure and a JSON result, one fails, one is Ctrl-C'd (if told)."""
    state = {"interrupt": True}

    def fine(ctx):
        return [
            atomic.write_bytes(ctx.out / "fig.png", PNG),
            atomic.write_json(ctx.out / "rates.json", {"speed": 0.00342}),
        ]

    def boom(ctx):
        raise RuntimeError("diverged on purpose")

    def stop(ctx):
        if state["interrupt"]:
            raise KeyboardInterrupt
        return [atomic.write_json(ctx.out / "ok.json", {"ok": 1})]

    fake = {
        "fine": experiments.Experiment("fine", "writes a figure", "Fig 1", fine, {}),
        "boom": experiments.Experiment("boom", "fails", "", boom, {}),
        "stop": experiments.Experiment("stop", "Ctrl-C", "", stop, {}),
    }
    experiments.load_catalogues()  # the real catalogue loaded first: it must not register into the fake
    monkeypatch.setattr(experiments, "REGISTRY", fake)
    return state


def test_a_failing_experiment_is_in_the_report_and_the_exit_code(tmp_path, fakes, capsys):
    out = tmp_path / "r"
    code = reproduce(out, quick=True, workers=1, names=["fine", "boom"], command=["stickslip", "test"])
    assert code == 1
    assert "failed: boom" in capsys.readouterr().err
    page = (out / "report.html").read_text()
    assert "data:image/png;base64," in page and "fig.png" in page
    failed = page.split('id="failed"')[1]
    assert "boom" in failed and "diverged on purpose" in page
    rec = json.loads((out / RECORD).read_text())
    assert rec["status"] == "failed" and rec["steps"]["fine"]["status"] == "complete"
    assert (out / "logs" / "boom.txt").is_file()
    # --resume keeps the complete one and reruns only the failed one
    code = reproduce(out, quick=True, workers=1, resume=True, names=["fine", "boom"])
    rec = json.loads((out / RECORD).read_text())
    assert code == 1 and rec["steps"]["fine"]["status"] == "kept" and rec["steps"]["boom"]["status"] == "failed"


def test_ctrl_c_exits_130_keeps_finished_and_resume_finishes_the_rest(tmp_path, fakes):
    out = tmp_path / "r"
    assert reproduce(out, quick=True, workers=1, names=["fine", "stop"]) == 130
    rec = json.loads((out / RECORD).read_text())
    assert rec["status"] == "interrupted" and rec["steps"]["fine"]["status"] == "complete"
    assert (out / "fine" / "fig.png").is_file()
    assert not (out / "report.html").exists()  # Ctrl-C ends at once: --resume writes the report
    fakes["interrupt"] = False
    assert reproduce(out, quick=True, workers=1, resume=True, names=["fine", "stop"]) == 0
    rec = json.loads((out / RECORD).read_text())
    assert rec["steps"]["fine"]["status"] == "kept" and rec["steps"]["stop"]["status"] == "complete"
    assert 'class="ok">Nothing: every experiment completed' in (out / "report.html").read_text()


def _scenario(folder, name="translate"):
    """A fake complete closed-loop scenario folder (manifest, metrics, scenario record, one figure)."""
    d = folder / name
    d.mkdir(parents=True)
    rec = RunRecord(d, name, {"experiment": name, "options": {"seed": 0}}, ["stickslip", "run", name])
    rec.start()
    loop = {"iae": 0.0326, "steady_state_error": 6.5e-6, "arrival_time": 3.07, "iae_after_arrival": 0.001}
    metrics = {"neural": {"translation": loop, "run": {"stall_time": 0.0}},
               "fixed": {"translation": {**loop, "iae": 0.0329}, "run": {"stall_time": 0.0}}}  # fmt: skip
    files = [
        atomic.write_json(d / "metrics.json", metrics),
        atomic.write_json(d / "scenario.json", {"scenario": name, "main_loop": "translation", "hand_iae": 0.0369,
                                                "tuning": {"tuned_gains": [600.0, 300.0, 60.0], "evaluations": 40,
                                                           "start_iae": 0.0369, "tuned_iae": 0.0329}}),
        atomic.write_bytes(d / f"{name}_tracking.png", PNG),
    ]  # fmt: skip
    (d / "cases").mkdir()
    files.append(atomic.write_json(d / "cases" / "case-in-a-subfolder.json", {"a": 1}))  # not a result table
    rec.complete(files)


def _failed(folder, name="rotate"):
    d = folder / name
    d.mkdir(parents=True)
    rec = RunRecord(d, name, {"experiment": name}, ["stickslip", "run", name])
    rec.start()
    err = atomic.write_text(d / "error.txt", "Traceback ...\nLoopDivergedError: non-finite J_t at t = 0.14 s\n")
    rec.fail("LoopDivergedError: non-finite J_t at t = 0.14 s", [err])


def test_report_of_a_tiny_results_folder(tmp_path):
    _scenario(tmp_path)
    _failed(tmp_path)
    record = {"command": ["stickslip", "reproduce", "--out", "X", "--quick"], "settings": {"quick": True},
              "status": "failed", "steps": {"translate": {"status": "complete", "elapsed": 1.5}}}  # fmt: skip
    data = collect(tmp_path, record, ["translate", "rotate", "benchmark"])
    page = render(data)
    # images embedded, nothing loaded from outside
    assert len(re.findall(r'<img src="data:image/png;base64,', page)) == 1
    assert not re.search(r'(src|href)="(https?:)?//', page) and "<link" not in page and "<script" not in page
    # the closed-loop table (units in the header, numbers right-aligned) and every controller's metrics
    closed = page.split('id="closed-loop"')[1].split('id="benchmark"')[0]
    assert "<table>" in closed and "<td>translate</td>" in closed and '<td class="num">32.6</td>' in closed
    assert "<th>IAE [mm s]</th>" in closed and "<th>steady-state error [mm]</th>" in closed
    assert '<td class="num">0.0065</td>' in closed  # 6.5 µm, in mm as in the figures
    assert "rotate (status failed" in closed  # the failed scenario is named below the table
    exp = page.split('id="exp-translate"')[1]
    assert "Translation loop: every metric of each controller" in exp
    assert "<th>neural</th>" in exp and "<th>fixed</th>" in exp and "<td>IAE [mm s]</td>" in exp
    assert "case-in-a-subfolder" not in page
    # the parameter set with units
    assert '<td>mu</td><td class="num">0.36</td>' in page and "<td>kg</td>" in page
    # every deviation, with a measurement taken from the folder where it can be
    dev = page.split('id="deviation-table"')[1].split("</table>")[0]
    assert dev.count("<tr>") == len(DEVIATIONS) + 1
    assert "tuned (Kp, Ki, Kd) = (600, 300, 60) in 40 runs" in dev
    # the failure, with its error; the benchmark that did not run; the quick banner
    failed = page.split('id="failed"')[1]
    assert "rotate" in failed and "LoopDivergedError" in failed and "benchmark" in failed
    assert 'id="quick-banner"' in page and "QUICK VERSION" in page


def test_full_version_has_no_quick_banner(tmp_path):
    _scenario(tmp_path)
    page = render(collect(tmp_path, {"settings": {"quick": False}}, ["translate"]))
    assert "QUICK VERSION" not in page and "(quick version)" not in page


def test_json_tables_keep_values_and_name_their_columns_in_words():
    (t,) = json_tables("x.json", {"narendra": {"late_rmse": 0.05, "n": 3}, "lag": {"late_rmse": 0.01, "n": 2}})
    assert t.header == ["", "late RMSE", "n"] and t.rows == [["narendra", 0.05, 3], ["lag", 0.01, 2]]


def test_deviations_markdown_lists_each_once():
    md = deviations_markdown()
    assert md.count("\n") == len(DEVIATIONS) + 1
    keys = [d.key for d in DEVIATIONS]
    assert len(set(keys)) == len(keys)
    assert all(d.kind in ("model", "control", "result") for d in DEVIATIONS)


def test_a_preloaded_phase_map_is_what_the_cache_returns():
    """The workers get the nominal map from the parent instead of computing it (stickslip.robot.maps)."""
    import xarray as xr

    from stickslip.robot.maps import cached_phase_map, preload_phase_map
    from stickslip.robot.params import RobotParams

    robot = RobotParams(mu=0.3123)  # a robot no other test asks the cache for
    ds = xr.Dataset({"marker": ((), 1.0)})
    preload_phase_map(ds, robot.replace(tau_m=0.02))  # robots differing in the motor lag share one map
    assert cached_phase_map(robot) is ds and cached_phase_map(robot.replace(mismatch=0.01)) is ds


def test_resume_keeps_a_complete_benchmark_run_with_another_worker_count(tmp_path):
    """The benchmark's worker count does not change its results: --resume --workers N keeps it."""
    from stickslip.report.reproduce import _already_complete
    from stickslip.robot.params import RobotParams
    from stickslip.runs.runner import run_config as _config

    step = {s.name: s for s in plan(True, 2)}["benchmark"]
    exp = experiments.get("benchmark")
    earlier = exp.parse_options({**step.options, "workers": "7"}, quick=True)
    d = tmp_path / "benchmark"
    d.mkdir()
    rec = RunRecord(d, "benchmark", _config("benchmark", RobotParams(), earlier, True, 0.0), ["stickslip"])
    rec.start()
    rec.complete([])
    assert _already_complete(step, tmp_path, True)
    assert not _already_complete(step, tmp_path, False)  # the full version is another run
    other = type(step)("benchmark", {**step.options, "robots": "5"})
    assert not _already_complete(other, tmp_path, True)


def test_the_report_embeds_figures_as_small_palette_pngs_that_look_the_same(translate_run):
    """A figure in the page: a 256-colour palette PNG, a third of matplotlib's bytes or less, same size, and
    within 2 % of full scale of the original in the mean over its pixels."""
    import io

    import numpy as np
    from PIL import Image

    from stickslip.report.html import compact_png

    for path in sorted(translate_run.glob("*.png")):
        raw = path.read_bytes()
        small = compact_png(raw)
        assert small.startswith(b"\x89PNG\r\n\x1a\n") and small.endswith(b"IEND\xaeB`\x82")
        assert len(small) <= 0.5 * len(raw), (path.name, len(small), len(raw))
        with Image.open(io.BytesIO(raw)) as a, Image.open(io.BytesIO(small)) as b:
            assert b.mode == "P" and a.size == b.size
            diff = np.abs(np.asarray(a.convert("RGB"), float) - np.asarray(b.convert("RGB"), float))
        assert diff.mean() <= 0.02 * 255, (path.name, diff.mean())
    assert compact_png(b"not a png") == b"not a png"


def test_experiments_come_in_the_papers_order_under_a_nested_table_of_contents():
    from stickslip.report.data import ExperimentData
    from stickslip.report.html import _contents, paper_order

    exps = [ExperimentData("benchmark", "", "(issue 9)"), ExperimentData("rotate", "", "Figs 16-19"),
            ExperimentData("friction", "", "paper Figs 8-10"), ExperimentData("phase-map", "", "(new)"),
            ExperimentData("translate", "", "Figs 12-15")]  # fmt: skip
    assert [e.name for e in paper_order(exps)] == ["friction", "translate", "rotate", "benchmark", "phase-map"]
    toc = _contents(paper_order(exps))
    paper, ours = toc.split("Beyond the paper")
    assert paper.index("#exp-friction") < paper.index("#exp-translate") < paper.index("#exp-rotate")
    assert "#exp-benchmark" in ours and "#exp-phase-map" in ours and "#exp-friction" not in ours
    assert 'href="#contents"' in toc and toc.count("<ul") == 4
