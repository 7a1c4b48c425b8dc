"""Path tracking: plan tracking and pure pursuit follow a plan in the closed loop at Table 1; the tracker's
options and the loop refuse what they cannot do; a path scenario's guidance option is honoured."""

from __future__ import annotations

import math

import pytest

from stickslip import Mixer, ParameterError, RobotParams
from stickslip.control.closed_loop import LoopSettings, run_closed_loop
from stickslip.control.design import default_design, make_controllers, make_identifiers
from stickslip.control.guidance import Path
from stickslip.control.metrics import path_metrics
from stickslip.control.planning import Capabilities, plan_goto, plan_path
from stickslip.control.tracking import Tracker
from stickslip.robot.maps import cached_phase_map
from stickslip.studies.scenarios import SCENARIOS, path_guidance, scenario_settings

P = RobotParams()


@pytest.fixture(scope="module")
def caps() -> Capabilities:
    return Capabilities.from_map(cached_phase_map(P))


def _follow(tracker: Tracker, t_end: float, kind: str = "fixed", settings: LoopSettings | None = None):  # type: ignore[no-untyped-def]
    design = default_design()
    ctl_t, ctl_r = make_controllers(design, kind)
    settings = LoopSettings(ts=design.ts) if settings is None else settings
    return run_closed_loop(P, None, None, ctl_t, ctl_r, *make_identifiers(design), settings, t_end=t_end,
                           path=tracker)  # fmt: skip


def test_table_1_capabilities_hold_no_sideslip(caps: Capabilities) -> None:
    loose = Capabilities.from_map(cached_phase_map(P), sideslip=True)
    assert caps.forward == pytest.approx(loose.forward, rel=1e-3)  # straight: mixing cancels the lateral speed
    assert 0.09 < caps.turn_rate[0] < 0.8 * loose.turn_rate[0]  # on the spot: it does not, fully


@pytest.mark.parametrize("law", ["plan", "pursuit"])
def test_a_line_and_a_turn_are_followed(caps: Capabilities, law: str) -> None:
    path = Path(((0.0, 0.0), (0.006, 0.0), (0.006, 0.003)))
    plan = plan_path(path, caps)
    res = _follow(Tracker(plan, caps, law=law, path=path), t_end=math.ceil(plan.duration * 2.0))
    m = path_metrics(res, path, plan.duration)
    assert m["progress"] == pytest.approx(1.0)
    assert m["final_distance"] < 5e-4
    assert m["cross_track_rms"] < (3.5e-4 if law == "plan" else 9e-4)  # measured 0.25 and 0.71 mm
    assert m["time_over_plan"] < 2.0  # measured 1.15 and 1.78


def test_plan_tracking_holds_a_goto_pose(caps: Capabilities) -> None:
    plan = plan_goto(0.008, 0.004, 0.5, caps)
    res = _follow(Tracker(plan, caps, path=plan.geometry(heading=0.5)), t_end=math.ceil(plan.duration * 1.6))
    m = path_metrics(res, plan.geometry(heading=0.5), plan.duration)
    assert m["final_distance"] < 5e-4 and m["final_heading_error"] < 0.05
    assert math.isfinite(m["completion_time"]) and m["time_over_plan"] < 1.6


@pytest.mark.parametrize(
    ("kw", "words"),
    [({"law": "stanley"}, "allowed: plan, pursuit"), ({"pace": 0.0}, "Tracker.pace"),
     ({"steer_gain": -1.0}, "Tracker.steer_gain"), ({"turn_angle": 4.0}, "Tracker.turn_angle"),
     ({"path": "square"}, "Tracker.path")],
)  # fmt: skip
def test_bad_tracker_options_are_refused_by_name(caps: Capabilities, kw: dict, words: str) -> None:
    plan = plan_goto(0.005, 0.0, 0.0, caps)
    with pytest.raises(ParameterError, match=words):
        Tracker(plan, caps, **kw)


def test_a_tracker_needs_the_phase_allocation(caps: Capabilities) -> None:
    plan = plan_goto(0.005, 0.0, 0.0, caps)
    with pytest.raises(ParameterError, match="phase allocation"):
        _follow(Tracker(plan, caps), 2.0, settings=LoopSettings(allocation=Mixer()))
    sc = SCENARIOS["square"]
    mixer = scenario_settings(sc, P, 0.01, allocation="mixer")
    with pytest.raises(ParameterError, match="guidance = 'plan' with allocation = 'mixer'"):
        path_guidance(sc, sc.path({}), {"guidance": "plan"}, P, mixer)


def test_the_guidance_option_picks_the_law(caps: Capabilities) -> None:
    sc = SCENARIOS["square"]
    settings = scenario_settings(sc, P, 0.01)
    path = sc.path({})
    assert path_guidance(sc, path, {"guidance": "los"}, P, settings) is path
    pursuit = path_guidance(sc, path, {"guidance": "pursuit"}, P, settings)
    assert isinstance(pursuit, Tracker) and pursuit.law == "pursuit" and pursuit.track_path is path
    goto = path_guidance(SCENARIOS["goto"], SCENARIOS["goto"].path({}), {}, P, settings)
    assert isinstance(goto, Tracker) and goto.law == "plan" and goto.track_path.heading == 0.0
    assert goto.plan.end[:2] == pytest.approx((0.015, 0.010), abs=1e-9)
    with pytest.raises(ParameterError, match="option guidance = 'x'"):
        path_guidance(sc, path, {"guidance": "x"}, P, settings)


def test_a_plan_with_the_mixer_is_refused_before_work(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    from stickslip.cli.main import main

    out = tmp_path / "sq"
    assert main(["run", "square", "--opt", "allocation=mixer", "--out", str(out)]) == 2
    assert "or guidance = los" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "words"),
    [(["goto", "--opt", "approach=0.002"], "option approach = 0.002 acts only with guidance = los"),
     (["square", "--opt", "lookahead=0.002"], "acts only with guidance = pursuit or los"),
     (["circle", "--opt", "guidance=pursuit", "--opt", "lateral_scale=0.001"], "guidance = plan or los")],
)  # fmt: skip
def test_an_option_the_guidance_would_ignore_is_refused(tmp_path, capsys, argv, words) -> None:  # type: ignore[no-untyped-def]
    from stickslip.cli.main import main

    assert main(["run", *argv, "--out", str(tmp_path / "r")]) == 2
    assert words in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
