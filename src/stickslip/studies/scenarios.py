"""The closed-loop scenario catalogue (the paper's §4, Figs 12–19, and beyond) and how one is run and scored.

A :class:`Scenario` says what is asked (references or a path, horizon, robot variant, mid-run change) and
how the loop is built (allocation). :func:`run_scenario` tunes the fixed-PID baseline, runs the neural and the
fixed controllers from rest through the same allocation and returns a :class:`ScenarioOutcome`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypedDict

import numpy as np

from stickslip.common.validation import ParameterError, check_real
from stickslip.control.allocation import Mixer, PhaseAllocator, Primitives
from stickslip.control.closed_loop import ClosedLoop, ClosedLoopResult, LoopSettings, run_closed_loop
from stickslip.control.design import (
    ControlDesign,
    default_design,
    design_settings,
    make_controllers,
    make_identifiers,
)
from stickslip.control.guidance import Path, circle, goto, square
from stickslip.control.measurement import Encoder
from stickslip.control.metrics import loop_metrics, path_metrics
from stickslip.control.paths import figure_eight, parse_waypoints, polyline, read_path_csv
from stickslip.control.planning import Capabilities, Plan, plan_goto, plan_path
from stickslip.control.siso import LoopDivergedError
from stickslip.control.tracking import Tracker
from stickslip.control.tuning import tune_gains
from stickslip.robot.limits import RobotLimits, robot_limits, widest
from stickslip.robot.maps import cached_phase_map
from stickslip.robot.params import RobotParams

__all__ = [
    "SCENARIOS",
    "Scenario",
    "ScenarioOutcome",
    "TuningRecord",
    "allocation_for",
    "references",
    "run_once",
    "run_scenario",
    "scenario_settings",
    "start_loop",
]

Reference = Callable[[np.ndarray], np.ndarray]


def _const(value: float) -> Reference:
    return lambda t: np.full(t.shape, value)


def _staircase(levels: tuple[float, ...], period: float) -> Reference:
    lv = np.asarray(levels)
    return lambda t: lv[np.minimum((t // period).astype(int), lv.size - 1)]


class _Guidance(TypedDict):
    """The guidance settings of a :class:`Path` (keywords of its constructors)."""

    lookahead: float
    lateral_scale: float


def _own(opts: dict[str, Any], name: str, default: float) -> float:
    """Option ``name`` of a path scenario, or ``default`` where it is -1 (or missing): the law's own value."""
    value = float(opts.get(name, -1.0))
    return default if value == -1.0 else value


def _guidance_options(opts: dict[str, Any]) -> _Guidance:
    """The guidance settings among a path scenario's options (defaults: those of :class:`Path`)."""
    return {
        "lookahead": float(opts.get("lookahead", 0.0)) or Path.lookahead,  # 0: line of sight's own
        "lateral_scale": _own(opts, "lateral_scale", Path.lateral_scale),
    }


def _goto(opts: dict[str, Any]) -> Path:
    x, y = float(opts.get("x", 0.015)), float(opts.get("y", 0.010))
    if x == 0.0 and y == 0.0:
        raise ParameterError("option x = 0, y = 0: the goal is the start; allowed: a goal away from (0, 0)")
    return goto(x, y, float(opts.get("heading", 0.0)), approach=float(opts.get("approach", 3e-3)),
                **_guidance_options(opts))  # fmt: skip


def _square(opts: dict[str, Any]) -> Path:
    return square(check_real("option side", opts.get("side", 0.01), low=0.0, low_open=True),
                  **_guidance_options(opts))  # fmt: skip


def _circle(opts: dict[str, Any]) -> Path:
    return circle(check_real("option radius", opts.get("radius", 0.01), low=0.0, low_open=True),
                  **_guidance_options(opts))  # fmt: skip


def _given_path(opts: dict[str, Any]) -> tuple[Path, str]:
    """The path of the ``path`` scenario from its options, and a line that says what was made of them: exactly
    one of ``waypoints`` [mm], ``file`` (CSV [mm]) and ``curve`` (default: a figure eight of ``size`` lobes);
    ``closed`` -1 keeps the path's own (waypoints and files open, the figure eight closed)."""
    waypoints, file, curve = (
        str(opts.get("waypoints", "")),
        str(opts.get("file", "")),
        str(opts.get("curve", "auto")),
    )
    given = [name for name, on in (("waypoints", waypoints), ("file", file), ("curve", curve != "auto")) if on]
    if len(given) > 1:
        raise ParameterError(f"options {' and '.join(given)} both say which path to follow; allowed: one of "
                             "--opt waypoints=..., --opt file=..., --opt curve=...")  # fmt: skip
    closed = int(opts.get("closed", -1))
    if (waypoints or file) and float(opts.get("size", 0.01)) != 0.01:
        source = "waypoints" if waypoints else "a file"
        raise ParameterError(f"option size = {opts['size']!r} sizes the figure eight, not a path of {source}; "
                             "allowed: no --opt size with it")  # fmt: skip
    if not waypoints and not file:
        if closed == 0:
            raise ParameterError("option closed = 0 with the figure eight, which is a closed curve; allowed: "
                                 "closed = -1 or 1, or a path of --opt waypoints or --opt file")  # fmt: skip
        size = check_real("option size", opts.get("size", 0.01), low=1e-4, high=1.0)
        path = figure_eight(size, **_guidance_options(opts))
        return (
            path,
            f"path: a figure eight of two {size * 1e3:g} mm lobes, {path.length * 1e3:.4g} mm long, closed",
        )
    if waypoints:
        path = polyline(parse_waypoints(waypoints), closed=closed == 1, **_guidance_options(opts))
        what, told = f"{len(path.points)} waypoints", ""
    else:
        samples = read_path_csv(file)
        path = polyline(samples.points, closed=closed == 1, **_guidance_options(opts))
        what = f"{samples.points.shape[0]} samples of {file}"
        told = ("" if samples.times is None else
                f"; its times ({samples.times[0]:g} to {samples.times[-1]:g} s) are not followed: the guidance "
                "drives at the robot's own pace")  # fmt: skip
    shape = "closed" if path.closed else "open"
    return path, f"path: {what}, {path.length * 1e3:.4g} mm long, {shape}{told}"


def path_fingerprint(opts: dict[str, Any]) -> dict[str, str]:
    """What the ``path`` scenario's ``file`` option names beyond its text: the file's absolute path and the
    SHA-256 of its bytes (a resume after the file changed is another run); {} without a file."""
    import hashlib
    from pathlib import Path as FilePath

    file = str(opts.get("file", ""))
    if not file:
        return {}
    where = FilePath(file).expanduser().resolve()
    try:
        digest = hashlib.sha256(where.read_bytes()).hexdigest() if where.is_file() else "not a file"
    except OSError as err:
        digest = f"unreadable ({err.strerror})"
    return {"file_path": str(where), "file_sha256": digest}


def _user_path(opts: dict[str, Any]) -> Path:
    return _given_path(opts)[0]


def _user_path_note(opts: dict[str, Any]) -> str:
    return _given_path(opts)[1]


def path_note(scenario: Scenario, opts: dict[str, Any]) -> str:
    """What ``scenario``'s path is, in a line: what a scenario with a ``describe`` made of its options, or ''."""
    return scenario.describe(opts) if scenario.describe is not None else ""


@dataclass(frozen=True)
class Scenario:
    """A closed-loop scenario.

    Attributes:
        name, summary, figures: registry entries.
        t_end: horizon [s].
        x_d, phi_d: references as functions of time [m], [rad] (unused with a path).
        path: builds the path to follow from the scenario's options (guidance runs), or None.
        plant: robot used (from the user's parameters).
        change: robot after ``t_end / 2`` (robustness runs), or None.
        allocation: ``"phase"`` (default), ``"mixer"`` or ``"primitives"``.
        deadzone: V_min [V] of the mixer's dead-zone inverse (mixer only; 0 = plain plant.md §1.6 mixer).
        tune_loop: which fixed-PID loop is tuned offline on this scenario (None: no tuning, design gains).
        fixes: RobotParams fields the scenario sets itself (a ``--set`` of them is refused).
        in_all: part of ``stickslip run all`` and ``reproduce``.
        describe: what the run follows, in a line printed before it starts (:func:`path_note`), or None.
        fingerprint: what the options name beyond their text (a file's path and hash; the experiment's
            ``fingerprint``), or None.
        free_route: the path only names its end pose: a plan (:func:`path_guidance`) drives there its own way
            and the run is scored against the plan's track.
    """

    name: str
    summary: str
    figures: str
    t_end: float
    x_d: Reference = field(default=_const(0.0))
    phi_d: Reference = field(default=_const(0.0))
    path: Callable[[dict[str, Any]], Path] | None = None
    plant: Callable[[RobotParams], RobotParams] = lambda p: p
    change: Callable[[RobotParams], RobotParams] | None = None
    allocation: str = "phase"
    tune_loop: str | None = "translation"
    deadzone: float = 2.05
    fixes: tuple[str, ...] = ()
    in_all: bool = True
    describe: Callable[[dict[str, Any]], str] | None = None
    fingerprint: Callable[[dict[str, Any]], dict[str, str]] | None = None
    free_route: bool = False

    @property
    def main_loop(self) -> str:
        """The loop the scenario is judged on: ``translation`` or ``rotation``."""
        return self.tune_loop or "translation"


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("translate", "x_d = 20 mm, phi_d = 0 at Table 1", "Figs 12-15", 20.0, _const(0.02), _const(0.0)),
        Scenario(
            "rotate", "x_d = 0, phi_d = 0.2 rad at Table 1", "Figs 16-19", 20.0, _const(0.0), _const(0.2),
            tune_loop="rotation",
        ),
        Scenario(
            "rotate-primitives", "x_d = 0, phi_d = 0.2 rad at Table 1, switching between motion primitives",
            "Figs 16-19", 120.0, _const(0.0), _const(0.2), allocation="primitives", tune_loop="rotation",
        ),
        Scenario(
            "rotate-low-friction", "x_d = 0, phi_d = 0.2 rad on a mu = 0.1 surface", "Figs 16-19", 20.0,
            _const(0.0), _const(0.2), plant=lambda p: dataclasses.replace(p, mu=0.1), tune_loop="rotation",
            deadzone=0.0, fixes=("mu",),
        ),
        Scenario(
            "track-ramp", "x_d ramps to 20 mm at 2 mm/s, then holds", "several paths", 20.0,
            lambda t: np.minimum(2e-3 * t, 0.02), _const(0.0),
        ),
        Scenario(
            "track-staircase", "x_d steps 5, 10, 15, 20 mm every 5 s", "several paths", 20.0,
            _staircase((0.005, 0.010, 0.015, 0.020), 5.0), _const(0.0),
        ),
        Scenario(
            "track-sine", "x_d = 5 mm (1 - cos(2 pi t / 20 s)), 40 s", "several paths", 40.0,
            lambda t: 0.005 * (1.0 - np.cos(2.0 * np.pi * t / 20.0)), _const(0.0),
        ),
        Scenario(
            "track-phi-staircase", "phi_d steps 0.05, 0.1, 0.15, 0.2 rad every 10 s", "several paths", 40.0,
            _const(0.0), _staircase((0.05, 0.10, 0.15, 0.20), 10.0), tune_loop="rotation",
        ),
        Scenario(
            "robust-friction", "x_d staircase 10/20/10/20 mm, mu 0.36 -> 0.25 at half-time", "robustness", 40.0,
            _staircase((0.010, 0.020, 0.010, 0.020), 10.0), _const(0.0),
            change=lambda p: dataclasses.replace(p, mu=0.25),
        ),
        Scenario(
            "robust-mass", "x_d staircase 10/20/10/20 mm, mass +30 % at half-time", "robustness", 40.0,
            _staircase((0.010, 0.020, 0.010, 0.020), 10.0), _const(0.0),
            change=lambda p: dataclasses.replace(p, M=1.3 * p.M),
        ),
        Scenario("goto", "drive to a point and a final heading, default (15 mm, 10 mm, 0 rad)", "several paths",
                 30.0, path=_goto, tune_loop=None, free_route=True),
        Scenario("square", "follow a square of 10 mm sides at the robot's pace", "several paths", 120.0,
                 path=_square, tune_loop=None),
        Scenario("circle", "follow a circle of radius 10 mm at the robot's pace", "several paths", 150.0,
                 path=_circle, tune_loop=None),
        Scenario("path", "follow a path you give: --opt waypoints (mm), --opt file (CSV, mm) or a figure eight "
                 "(default, 10 mm lobes)", "beyond the paper", 150.0, path=_user_path, tune_loop=None,
                 in_all=False, describe=_user_path_note, fingerprint=path_fingerprint),
    )
}  # fmt: skip
"""Every closed-loop scenario by name."""


def allocation_for(name: str, params: RobotParams, deadzone: float = 0.0,
                   **options: Any) -> Mixer | Primitives | PhaseAllocator:  # fmt: skip
    """The allocation ``name`` for robot ``params`` (primitives are computed for that robot)."""
    if name == "mixer":
        return Mixer(deadzone)
    if name == "primitives":
        return Primitives(dwell=5)
    if name == "phase":
        return PhaseAllocator(**options)
    raise ParameterError(f"option allocation = {name!r}; allowed: phase, mixer, primitives")


GUIDANCE = ("plan", "pursuit", "los")
"""How a path scenario follows its path: plan tracking, pure pursuit (:mod:`stickslip.control.tracking`) or the
line-of-sight guidance (:mod:`stickslip.control.guidance`)."""


def path_guidance(scenario: Scenario, path: Path, opts: dict[str, Any], params: RobotParams,
                  settings: LoopSettings) -> Path | Tracker:  # fmt: skip
    """What the loop follows for ``scenario``'s ``path`` with options ``opts`` (``guidance``, default "plan"):
    the path itself (line of sight), or a :class:`~stickslip.control.tracking.Tracker` of the plan made on the
    capabilities of the map the allocation knows (for a scenario with a ``free_route``, the fastest plan to the
    path's end pose; the run is then scored against that plan's track)."""
    law = str(opts.get("guidance", "plan"))
    if law not in GUIDANCE:
        raise ParameterError(f"option guidance = {law!r}; allowed: {', '.join(GUIDANCE)}")
    if law == "los":
        return path
    if not isinstance(settings.allocation, PhaseAllocator):
        raise ParameterError(
            f"option guidance = {law!r} with allocation = {settings.allocation_name!r}: a plan is made on the "
            "phase map and fed forward through it; allowed: allocation = phase, or guidance = los"
        )
    caps = Capabilities.from_map(settings.allocation.resolved_map(params))
    if scenario.free_route:  # the path names the goal pose; the plan finds its own way there
        (x, y), heading = path.vertices()[-1], path.heading
        plan = plan_goto(float(x), float(y), 0.0 if heading is None else heading, caps)
        score = plan.geometry()
    else:
        plan = plan_path(path, caps)
        score = path
    lookahead = float(opts.get("lookahead", 0.0)) or Tracker.lookahead
    return Tracker(plan, caps, law=law, path=score, lookahead=lookahead,
                   lateral_scale=_own(opts, "lateral_scale", Tracker.lateral_scale))  # fmt: skip


def scenario_settings(scenario: Scenario, params: RobotParams, ts: float, *, allocation: str | None = None,
                      deadzone: float | None = None, encoder: str = "angles") -> LoopSettings:  # fmt: skip
    """Loop settings of ``scenario`` on ``params`` at controller period ``ts`` [s] (overrides: allocation name,
    mixer dead-zone inverse, encoder source)."""
    name = scenario.allocation if allocation is None else allocation
    dz = scenario.deadzone if deadzone is None else deadzone
    alloc = allocation_for(name, params, dz)
    if isinstance(alloc, Primitives):
        alloc = Primitives(alloc.resolved(params), dwell=alloc.dwell)
    return LoopSettings(ts=ts, allocation=alloc, encoder=Encoder(encoder))


def references(scenario: Scenario, ts: float, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """``scenario``'s x_d [m] and φ_d [rad] at the controller samples of a ``t_end`` [s] run at period ``ts``."""
    t = np.arange(round(t_end / ts)) * ts
    return np.ascontiguousarray(scenario.x_d(t), dtype=float), np.ascontiguousarray(scenario.phi_d(t), dtype=float)


def start_loop(
    scenario: Scenario,
    params: RobotParams,
    settings: LoopSettings,
    design: ControlDesign,
    pair: tuple[Any, Any],
    t_end: float,
    *,
    path: Path | Tracker | None = None,
) -> ClosedLoop:
    """The blocks of a run of ``scenario`` (no mid-run change), ready to :meth:`~ClosedLoop.run` or copy."""
    x_d, phi_d = references(scenario, settings.ts, t_end)
    settings = design_settings(design, settings, pair)
    return ClosedLoop.start(params, x_d, phi_d, pair, make_identifiers(design), settings, path=path)


def run_once(
    scenario: Scenario,
    params: RobotParams,
    settings: LoopSettings,
    design: ControlDesign,
    pair: tuple[Any, Any],
    t_end: float,
    *,
    with_change: bool = True,
    path: Path | Tracker | None = None,
) -> ClosedLoopResult:
    """One closed-loop run of ``scenario`` with the controller ``pair`` and fresh identifiers of ``design``."""
    x_d, phi_d = (None, None) if path is not None else references(scenario, settings.ts, t_end)
    change = scenario.change if with_change else None
    settings = design_settings(design, settings, pair)
    return run_closed_loop(
        params, x_d, phi_d, pair[0], pair[1], *make_identifiers(design), settings,
        t_end=round(t_end / settings.ts) * settings.ts,
        params_after=None if change is None else change(params), t_change=None if change is None else t_end / 2,
        path=path,
    )  # fmt: skip


@dataclass(frozen=True)
class TuningRecord:
    """How the fixed PID was tuned: the loop, start and tuned gains, their costs [IAE, SI], the runs used, and
    the gains of both loops that were run."""

    loop: str | None
    start_gains: tuple[float, float, float]
    start_iae: float
    tuned_gains: tuple[float, float, float]
    tuned_iae: float
    evaluations: int
    fixed_translation_gains: tuple[float, float, float]
    fixed_rotation_gains: tuple[float, float, float]


@dataclass(frozen=True)
class ScenarioOutcome:
    """What :func:`run_scenario` returns.

    Attributes:
        scenario: the scenario; params: the robot it ran on (before any change); settings: the loop.
        results: {controller: log} for ``neural`` and ``fixed``; metrics: {controller: {loop: {metric: value}}}
            (plus ``path`` metrics for guidance runs); errors: {controller: message} for runs that diverged.
        tuning: the fixed PID's tuning; t_change: time of the mid-run change [s] or None; path: the path the
        runs are scored against; plan: the plan they followed (None: line of sight, or no path).
        hand_iae: IAE of the fixed PID at the tuning's start gains on the same plant, change included [SI].
    """

    scenario: Scenario
    params: RobotParams
    settings: LoopSettings
    results: dict[str, ClosedLoopResult]
    metrics: dict[str, dict[str, dict[str, float]]]
    errors: dict[str, str]
    tuning: TuningRecord
    t_change: float | None
    path: Path | None
    hand_iae: float
    plan: Plan | None = None


def scenario_limits(scenario: Scenario, params: RobotParams) -> RobotLimits:
    """The limits (:mod:`stickslip.robot.limits`) of the robot ``scenario`` runs on ``params``, from its own
    phase map; with a mid-run change, the widest of the robot before and after."""
    robots = [params] + ([scenario.change(params)] if scenario.change is not None else [])
    return widest(*(robot_limits(cached_phase_map(p)) for p in robots))


def _metrics(res: ClosedLoopResult, t_change: float | None, path: Path | None, limits: RobotLimits | None = None,
             plan: Plan | None = None) -> dict[str, dict[str, float]]:  # fmt: skip
    if res.n <= 1:
        return {}
    m = loop_metrics(res, limits=limits)
    if t_change is not None:
        after = loop_metrics(res, t_from=t_change)
        for loop in ("translation", "rotation"):
            m[loop]["iae_after_change"] = after[loop]["iae"]
    if path is not None:
        m["path"] = path_metrics(res, path, None if plan is None else plan.duration)
    return m


def run_scenario(
    scenario: Scenario,
    params: RobotParams,
    *,
    design: ControlDesign | None = None,
    t_end: float | None = None,
    tune_evals: int = 40,
    settings: LoopSettings | None = None,
    options: dict[str, Any] | None = None,
) -> ScenarioOutcome:
    """Tune the fixed PID (if the scenario has a tuning loop), run both controllers, score them.

    ``settings`` overrides the scenario's loop settings; ``options`` are handed to the scenario's path builder.
    """
    design = default_design() if design is None else design
    t_end = scenario.t_end if t_end is None else t_end
    plant_params = scenario.plant(params)
    settings = scenario_settings(scenario, plant_params, design.ts) if settings is None else settings
    given = None if scenario.path is None else scenario.path(options or {})
    guide = None if given is None else path_guidance(scenario, given, options or {}, plant_params, settings)
    path = guide.track_path if isinstance(guide, Tracker) else guide
    plan = guide.plan if isinstance(guide, Tracker) else None
    loop_name = scenario.tune_loop

    def run_fixed(gains_t: tuple[float, float, float], gains_r: tuple[float, float, float],
                  with_change: bool) -> ClosedLoopResult:  # fmt: skip
        pair = make_controllers(design, "fixed", gains_t, gains_r)
        return run_once(scenario, plant_params, settings, design, pair, t_end, with_change=with_change, path=guide)

    fixed_t, fixed_r = design.fixed_t, design.fixed_r
    if loop_name is None:
        tuning = TuningRecord(None, fixed_t, float("nan"), fixed_t, float("nan"), 0, fixed_t, fixed_r)
    else:

        def cost(gains: tuple[float, float, float]) -> float:
            g_t, g_r = (gains, fixed_r) if loop_name == "translation" else (fixed_t, gains)
            return loop_metrics(run_fixed(g_t, g_r, False))[loop_name]["iae"]

        start = fixed_t if loop_name == "translation" else fixed_r
        tuned = tune_gains(cost, start, max_evals=tune_evals)
        if loop_name == "translation":
            fixed_t = tuned.gains
        else:
            fixed_r = tuned.gains
        tuning = TuningRecord(loop_name, tuned.start, tuned.start_cost, tuned.gains, tuned.cost, tuned.evaluations,
                              fixed_t, fixed_r)  # fmt: skip

    results: dict[str, ClosedLoopResult] = {}
    errors: dict[str, str] = {}
    for name in ("neural", "fixed"):
        try:
            if name == "neural":
                pair = make_controllers(design, "neural")
                results[name] = run_once(scenario, plant_params, settings, design, pair, t_end, path=guide)
            else:
                results[name] = run_fixed(fixed_t, fixed_r, True)
        except LoopDivergedError as err:
            results[name] = err.partial  # type: ignore[assignment]
            errors[name] = str(err)
    t_change = t_end / 2 if scenario.change is not None else None
    # a path's loops follow references the guidance makes from the robot's own pose: no limit response applies
    limits = scenario_limits(scenario, plant_params) if scenario.path is None else None
    metrics = {name: _metrics(res, t_change, path, limits, plan) for name, res in results.items()}
    # The hand design on the same plant the controllers met (change included), so the rows compare alike.
    try:
        hand = run_fixed(design.fixed_t, design.fixed_r, True)
        hand_iae = loop_metrics(hand)[scenario.main_loop]["iae"]
    except LoopDivergedError:
        hand_iae = float("inf")
    return ScenarioOutcome(scenario, plant_params, settings, results, metrics, errors, tuning, t_change, path,
                           hand_iae, plan)  # fmt: skip
