"""Closed-loop experiments: each scenario of :mod:`stickslip.studies.scenarios` as a command, plus the design
and seed studies (:mod:`stickslip.control.design`, :mod:`stickslip.studies.seeds`).

A scenario runs the neural controllers (and identifiers) and a fixed-gain PID through the same allocation and
writes ``metrics.json`` shaped ``{controller: {loop: {metric: value}}}``, ``scenario.json`` (tuning, settings,
robot), the two logs as NetCDF, and figures.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

from stickslip.common import progress
from stickslip.common.atomic import write_json, write_netcdf
from stickslip.common.validation import MAX_T_END, SEED_MAX, ParameterError, short
from stickslip.control.allocation import PhaseAllocator
from stickslip.control.closed_loop import LoopSettings
from stickslip.control.design import DESIGNS, TS, design_named, with_estimator
from stickslip.control.estimators import ESTIMATORS
from stickslip.control.kernel import N_LOG
from stickslip.control.metrics import BANDS, LOOP_UNITS
from stickslip.plots import figures as plots
from stickslip.robot.plant import PLANT_DT
from stickslip.runs.experiment import Context, Estimate, Option, register
from stickslip.studies.premise import controller_period
from stickslip.studies.scenarios import (
    GUIDANCE,
    SCENARIOS,
    Scenario,
    ScenarioOutcome,
    path_guidance,
    path_note,
    run_scenario,
    scenario_settings,
)
from stickslip.studies.seeds import design_study, seed_study

__all__ = ["flat_metrics", "scenario_options"]


def _settings_record(settings: LoopSettings) -> dict[str, Any]:
    alloc = settings.allocation
    fields = {f.name: getattr(alloc, f.name) for f in dataclasses.fields(alloc) if f.name != "phase_map"}
    if "table" in fields:
        fields["table"] = [dataclasses.asdict(p) for p in fields["table"]]
    return {
        "ts": settings.ts,
        "dt": settings.dt,
        "allocation": settings.allocation_name,
        "allocation_options": fields,
        "encoder": settings.encoder.source,
        "filter": dataclasses.asdict(settings.filter),
        "v_limit": settings.v_limit,
    }


def _write(ctx: Context, out: ScenarioOutcome, options: dict[str, Any]) -> list[Path]:
    sc = out.scenario
    written = []
    written.append(write_json(ctx.out / "metrics.json", out.metrics))
    info = {
        "scenario": sc.name,
        "summary": sc.summary,
        "main_loop": sc.main_loop,
        "options": options,
        "tuning": dataclasses.asdict(out.tuning),
        "hand_iae": out.hand_iae,
        "errors": out.errors,
        "settings": _settings_record(out.settings),
        "params": dataclasses.asdict(out.params),
        "t_change": out.t_change,
        "path": None if out.path is None else out.path.vertices().tolist(),
        "bands": BANDS,
    }
    written.append(write_json(ctx.out / "scenario.json", info))
    for name, res in out.results.items():
        if res.n > 0:
            written.append(res.to_netcdf(ctx.out / f"{name}.nc"))
    results = {k: v for k, v in out.results.items() if v.n > 1}
    title = f"{sc.name}: {sc.summary}"
    figures: list[tuple[str, Any]] = [
        ("tracking", plots.closed_loop_tracking(results, title, out.t_change)),
        ("gains", plots.closed_loop_gains(results, title)),
        ("identifier", plots.closed_loop_identifier(results, title)),
        ("voltages", plots.closed_loop_voltages(results, title)),
    ]
    if out.path is not None or sc.main_loop == "rotation":
        figures.append(("plane", plots.closed_loop_plane(results, title, out.path, plan=out.plan)))
    for kind, fig in figures:
        written.append(plots.save(fig, ctx.out / f"{sc.name}_{kind}.png"))
    return written


def _summary(out: ScenarioOutcome) -> str:
    lines = [] if out.plan is None else [f"    {out.plan.describe()}"]
    for ctrl, loops in out.metrics.items():
        for loop in ("translation", "rotation") if "path" not in loops else ():  # paths: the path metrics say it
            if loop not in loops:
                continue
            m = loops[loop]
            iae_unit, iae_scale, err_unit, err_scale = LOOP_UNITS[loop]
            arrival = m["arrival_time"]
            when = f"from {arrival:.3g} s" if arrival == arrival else "never"
            lines.append(
                f"    {ctrl:>6} {loop + ':':<12} IAE {m['iae'] * iae_scale:.3g} {iae_unit}, steady-state error "
                f"{m['steady_state_error'] * err_scale:.3g} {err_unit}, in band {when}"
            )
        if "run" in loops:
            lines.append(f"    {ctrl:>6} stall time {loops['run']['stall_time']:.3g} s")
        if "path" in loops:
            pm = loops["path"]
            lines.append(
                f"    {ctrl:>6} path run {pm['progress']:.0%}, cross-track RMS "
                f"{pm['cross_track_rms'] * 1e3:.3g} mm, max {pm['cross_track_max'] * 1e3:.3g} mm, final distance "
                f"{pm['final_distance'] * 1e3:.3g} mm"
            )
    for ctrl, err in out.errors.items():
        lines.append(f"    {ctrl}: {err}")
    return "\n".join(lines)


_PATH_OPTIONS: dict[str, dict[str, Option]] = {
    "goto": {
        "x": Option(0.015, "goal x [m]", low=-1.0, high=1.0),
        "y": Option(0.010, "goal y [m]", low=-1.0, high=1.0),
        "heading": Option(0.0, "final heading [rad]", low=-10.0, high=10.0),
        "approach": Option(3e-3, "length of the final straight along the heading [m]", low=0.0, high=1.0),
    },
    "square": {"side": Option(0.01, "side of the square [m] (> 0)", low=1e-6, high=1.0)},
    "circle": {"radius": Option(0.01, "radius of the circle [m] (> 0)", low=1e-6, high=1.0)},
    "path": {
        "waypoints": Option("", "the path's points 'x,y; x,y; ...' [mm] (at least 2, 10 µm apart)", text=True),
        "file": Option(
            "", "a CSV file of x,y [mm] or t,x,y [s, mm] rows (a header line is skipped)", text=True, file=True
        ),
        "curve": Option(
            "auto",
            "a curve to follow (auto: the figure eight, unless waypoints or file)",
            choices=("auto", "figure-eight"),
        ),
        "size": Option(0.01, "width of each lobe of the figure eight [m]", low=1e-4, high=1.0),
        "closed": Option(
            -1, "1: join the last point to the first, 0: open, -1: the path's own", low=0, high=1, special=(-1,)
        ),
    },
}


def scenario_options(scenario: Scenario) -> dict[str, Option]:
    """The ``--opt`` options of ``scenario``'s command."""
    opts = {
        "t_end": Option(
            0.0,
            f"horizon [s] (0: the scenario's {scenario.t_end:g} s)",
            low=0.0,
            high=MAX_T_END,
            quick=min(3.0, scenario.t_end),
        ),
        **(
            {"tune_evals": Option(40, "closed-loop runs for tuning the fixed PID", low=1, high=10_000, quick=4)}
            if scenario.tune_loop
            else {}
        ),
        "seed": Option(
            0, "seed of the neural controllers' and identifiers' initial weights", low=0, high=SEED_MAX
        ),
        "design": Option(
            "neural",
            "named design of the neural controllers (stickslip.control.design.DESIGNS)",
            choices=tuple(DESIGNS),
        ),
        "estimator": Option(
            "design",
            "plant-gain estimator of both loops instead of the design's (design: keep)",
            choices=("design", *ESTIMATORS),
        ),
        "ts": Option(
            0.0,
            f"controller period T_c [s] (a whole multiple of {short(PLANT_DT)} s; 0: {TS:g} s, or --opt cycles)",
            low=1e-4,
            high=1.0,
            special=(0.0,),
        ),
        "cycles": Option(
            0,
            "sample every N motor revolutions at 3 V, T_c = N 2pi/Omega(3 V) = N x 40.6 ms (eq 20); 0: T_c = ts",
            low=0,
            high=20,
        ),
        "allocation": Option(
            scenario.allocation, "allocation to the motors", choices=("phase", "mixer", "primitives")
        ),
        "deadzone": Option(
            scenario.deadzone, "mixer dead-zone inverse V_min [V], 0 = off (mixer only)", low=0.0, high=2.99
        ),
        "encoder": Option(
            "angles", "how the phase allocation knows the motor angles", choices=("angles", "commanded")
        ),
    }
    if scenario.path is not None:
        opts.update(_PATH_OPTIONS.get(scenario.name, {}))
        opts["guidance"] = Option("plan", "how the path is followed: plan (the plan on the robot's map, tracked "
                                  "by the two loops), pursuit (pure pursuit), los (line of sight)",
                                  choices=GUIDANCE)  # fmt: skip
        opts["lookahead"] = Option(0.0, "carrot distance of pursuit and los [m] (0: the law's own, 5 mm and 1 mm)",
                                   low=1e-5, high=0.1, special=(0.0,))  # fmt: skip
        opts["lateral_scale"] = Option(-1.0, "cross-track offset asking for full lateral speed [m] (0: none, -1: "
                                       "the law's own, 0.2 mm for plan, 0.5 mm for los)", low=0.0, high=0.1,
                                       special=(-1.0,))  # fmt: skip
    return opts


def period(o: dict[str, Any]) -> float:
    """The controller period T_c [s] of parsed scenario options: ``ts``, or ``cycles`` motor revolutions at 3 V
    (:func:`~stickslip.studies.premise.cycle_period`; issue 9 item 2: at two revolutions the plant's one-sample
    gain has the sign of its steady gain in 98 % of checks, at 10 ms in 76 %)."""
    return controller_period(int(o.get("cycles", 0)), float(o["ts"]))


def _outcome(scenario: Scenario, params: Any, o: dict[str, Any]) -> ScenarioOutcome:
    """Run ``scenario`` on robot ``params`` with parsed options ``o`` (tuning, both controllers, metrics)."""
    t_end = float(o["t_end"]) or scenario.t_end
    evals = int(o.get("tune_evals", 0))
    design = design_named(str(o.get("design", "neural")), seed=int(o["seed"]), ts=period(o))
    if str(o.get("estimator", "design")) != "design":
        design = with_estimator(design, str(o["estimator"]))
    plant_params = scenario.plant(params)
    settings = scenario_settings(
        scenario, plant_params, design.ts, allocation=str(o["allocation"]), deadzone=float(o["deadzone"]),
        encoder=str(o["encoder"]),
    )  # fmt: skip
    return run_scenario(scenario, params, design=design, t_end=t_end, tune_evals=evals, settings=settings,
                        options=o)  # fmt: skip


def _make_runner(scenario: Scenario) -> Callable[[Context], list[Path]]:
    def run(ctx: Context) -> list[Path]:
        note = path_note(scenario, dict(ctx.options))
        if note:
            print(note)
        out = _outcome(scenario, ctx.params, ctx.options)  # --quick is in the options' quick values
        progress.clear()
        print(_summary(out))
        return _write(ctx, out, dict(ctx.options))

    run.__doc__ = f"Closed-loop scenario {scenario.name}: {scenario.summary}."
    return run


def flat_metrics(out: ScenarioOutcome) -> dict[str, float]:
    """A scenario's results as one flat mapping ``controller.loop.metric -> value`` (a sweep case's metrics).

    Also ``hand_iae`` (the hand design's IAE of the main loop), ``fixed.tuned_iae`` (the tuned fixed PID's
    IAE during tuning, NaN without tuning) and ``<controller>.diverged`` (1.0 when its loop diverged).
    """
    flat: dict[str, float] = {}
    for ctrl, loops in out.metrics.items():
        for loop, values in loops.items():
            for metric, value in values.items():
                flat[f"{ctrl}.{loop}.{metric}"] = float(value)
    for ctrl in ("neural", "fixed"):
        flat[f"{ctrl}.diverged"] = 1.0 if ctrl in out.errors else 0.0
    flat["hand_iae"] = float(out.hand_iae)
    flat["fixed.tuned_iae"] = float(out.tuning.tuned_iae)
    return flat


def measure_scenario(name: str, params: Any, options: dict[str, Any]) -> dict[str, float]:
    """Scalar metrics of scenario ``name`` on robot ``params`` with parsed ``options`` (see :func:`flat_metrics`).

    Module-level, so that ``functools.partial(measure_scenario, name)`` pickles: a sweep's worker is handed the
    measure itself and never looks a name up in the catalogue.
    """
    return flat_metrics(_outcome(SCENARIOS[name], params, options))


def _sweep_metrics(scenario: Scenario) -> tuple[str, ...]:
    """What a sweep's figures show for ``scenario``: the main loop's IAE (a path's cross-track RMS), both
    controllers."""
    loop = "path" if scenario.path is not None else scenario.main_loop
    metric = "cross_track_rms" if scenario.path is not None else "iae"
    return tuple(f"{ctrl}.{loop}.{metric}" for ctrl in ("neural", "fixed"))


_GUIDANCE_OPTIONS = {"approach": (3e-3, ("los",)), "lookahead": (0.0, ("pursuit", "los")),
                     "lateral_scale": (-1.0, ("plan", "los"))}  # fmt: skip
"""A path option, its default and the guidance laws it acts on."""


def _check_guidance_options(scenario: Scenario, options: dict[str, Any]) -> None:
    """Refuse a path option that the chosen guidance law would ignore."""
    law = str(options.get("guidance", "plan"))
    for name, (default, laws) in _GUIDANCE_OPTIONS.items():
        if name in options and float(options[name]) != default and law not in laws:
            raise ParameterError(
                f"option {name} = {options[name]!r} acts only with guidance = {' or '.join(laws)}; allowed: "
                f"--opt guidance={laws[0]}, or no --opt {name} (guidance here: {law})"
            )


def _validator(scenario: Scenario) -> Callable[[Any, dict[str, Any]], None]:
    def validate(params: Any, options: dict[str, Any]) -> None:
        """Build what the run would build (path, loop settings, controllers' period) so bad input fails now."""
        t_end = float(options["t_end"])
        if int(options["cycles"]) > 0 and float(options["ts"]) != 0.0:
            raise ParameterError(
                f"option cycles = {options['cycles']} sets the controller period itself "
                f"({period(options):g} s); allowed: --opt cycles or --opt ts, not both"
            )
        ts = period(options)
        if t_end != 0.0 and t_end < max(0.1, 10 * ts):
            raise ParameterError(
                f"option t_end = {t_end!r} s is too short; allowed: 0 (the scenario's {scenario.t_end:g} s) or "
                f">= {max(0.1, 10 * ts):g} s (0.1 s and 10 controller periods)"
            )
        alloc = str(options["allocation"])
        if float(options["deadzone"]) != scenario.deadzone and alloc != "mixer":
            raise ParameterError(
                f"option deadzone = {options['deadzone']!r} acts only with the mixer; allowed: --opt "
                f"allocation=mixer, or no --opt deadzone (allocation here: {alloc})"
            )
        if str(options["encoder"]) != "angles" and alloc != "phase":
            raise ParameterError(
                f"option encoder = {options['encoder']!r} acts only with the phase allocation; allowed: --opt "
                f"allocation=phase, or no --opt encoder (allocation here: {alloc})"
            )
        path = None if scenario.path is None else scenario.path(options)
        if path is not None:
            _check_guidance_options(scenario, options)
        pp = scenario.plant(params)
        settings = scenario_settings(
            scenario, pp, ts, allocation=str(options["allocation"]),
            deadzone=float(options["deadzone"]), encoder=str(options["encoder"]),
        )  # fmt: skip
        if settings.dt > pp.max_stable_dt:
            raise ParameterError(
                f"--set k={pp.k:g} (M = {pp.M:g} kg) makes the plant step dt = {settings.dt:g} s unstable; "
                f"allowed: a robot whose stability limit {pp.max_stable_dt:.3g} s is >= dt (plant.md §4)"
            )
        if isinstance(settings.allocation, PhaseAllocator):  # allocation_name "phase"
            settings.allocation.reach(pp)
        if path is not None:  # the plan, on the robot's map: a robot that cannot drive it is refused now
            path_guidance(scenario, path, options, pp, settings)

    return validate


_LOG_BYTES = 8 * N_LOG
"""Bytes per controller sample of one closed-loop log."""
_PRIMITIVE_STEPS = 13 * 13 * (0.5 + 8.0) / PLANT_DT
"""Plant steps of the motion map behind the motion primitives (upper bound)."""
_FIX_REASONS = {"mu": "runs on a mu = 0.1 surface"}


def _scenario_estimate(scenario: Scenario) -> Callable[[Any, dict[str, Any], bool], Estimate]:
    def estimate(params: Any, options: dict[str, Any], quick: bool) -> Estimate:
        t_end = float(options["t_end"]) or scenario.t_end
        samples = t_end / period(options)
        runs = int(options.get("tune_evals", 0)) + 3
        steps = runs * t_end / PLANT_DT
        if options.get("allocation") == "primitives":
            steps += _PRIMITIVE_STEPS
        per_second = 6 * _LOG_BYTES / period(options)  # kernel log + signal copies, for 3 runs held
        return Estimate(
            steps, samples * 6 * _LOG_BYTES, ticks=True,
            shrink=f"a shorter --opt t_end (each simulated second keeps {per_second / 1e6:.2g} MB) or a longer "
            "--opt ts",
        )  # fmt: skip

    return estimate


def _resolver(scenario: Scenario):  # type: ignore[no-untyped-def]
    def resolve(o: dict[str, Any], quick: bool) -> dict[str, Any]:
        return {"t_end": float(o["t_end"]) or scenario.t_end, "ts": period(o)}

    return resolve


for _scenario in SCENARIOS.values():
    # Options, typed Any for register(**...): mypy matches a ** dict's values against all of its keywords.
    _options: dict[str, Any] = scenario_options(_scenario)
    register(
        _scenario.name, _scenario.summary, figures=_scenario.figures, validate=_validator(_scenario),
        resolve=_resolver(_scenario),
        fixes={f: _FIX_REASONS.get(f, "fixes it") for f in _scenario.fixes}, quick_in_options=True,
        in_all=_scenario.in_all, fingerprint=_scenario.fingerprint,
        estimate=_scenario_estimate(_scenario), measure=functools.partial(measure_scenario, _scenario.name),
        sweep_metrics=_sweep_metrics(_scenario), **_options,
    )(_make_runner(_scenario))  # fmt: skip


def _design_estimate(params: Any, options: dict[str, Any], quick: bool) -> Estimate:
    t_end = 3.0 if quick else 20.0
    return Estimate(30 * int(options["seeds"]) * t_end / PLANT_DT, 4 * _LOG_BYTES * t_end / TS, ticks=True)


def _seed_estimate(params: Any, options: dict[str, Any], quick: bool) -> Estimate:
    scale = 0.1 if quick else 1.0
    t_total = sum(s.t_end for s in SCENARIOS.values()) * scale
    return Estimate(int(options["seeds"]) * t_total / PLANT_DT + 2 * _PRIMITIVE_STEPS, 4 * _LOG_BYTES * 120 / TS,
                    ticks=True)  # fmt: skip


@register(
    "neural-design",
    "design study of the neural translation PID: IAE on translate over K_max and learning rate, 5 seeds "
    "(--quick: 1)",
    figures="(design)",
    quick_fixes=("seeds",),
    estimate=_design_estimate,
    seeds=Option(5, "seeds per setting", low=1, high=100, quick=1),
)
def run_design_study(ctx: Context) -> list[Path]:
    """Write the design study (how the default K_max and η were chosen)."""
    seeds = int(ctx.options["seeds"])
    t_end = 3.0 if ctx.quick else 20.0
    ds = design_study(ctx.params, seeds=seeds, t_end=t_end)
    worst = ds.iae.max("seed")
    best = worst.where(worst == worst.min(), drop=True)
    m_best, eta_best = float(best.multiplier[0]), float(best.eta[0])
    mean = float(ds.iae.mean("seed").sel(multiplier=m_best, eta=eta_best))
    print(
        f"    lowest worst-case IAE over seeds: multiplier {m_best:g}, eta {eta_best:g}: "
        f"{float(worst.min()) * 1e3:.2f} mm s (mean {mean * 1e3:.2f})"
    )
    nc = write_netcdf(ds, ctx.out / "neural-design.nc", params=ctx.params)
    return [nc, plots.save(plots.design_study(ds), ctx.out / "neural-design.png")]


@register(
    "seed-study",
    "neural controllers in every scenario over several seeds of their initial weights (no tuning)",
    figures="(robustness)",
    quick_fixes=("seeds",),
    estimate=_seed_estimate,
    seeds=Option(5, "seeds", low=1, high=100, quick=2),
    jacobian_sign=Option(1, "known plant-gain sign given to both neural PIDs (0: none, the ablation)", -1, 1),
    allocation=Option(
        "", "allocation of every scenario ('': each scenario's own)", choices=("", "phase", "mixer", "primitives")
    ),
)
def run_seed_study(ctx: Context) -> list[Path]:
    """Write the seed study as NetCDF and JSON (mean, min, max per scenario)."""
    seeds = int(ctx.options["seeds"])
    sign = int(ctx.options["jacobian_sign"])
    alloc = str(ctx.options["allocation"]) or None
    ds = seed_study(ctx.params, seeds=seeds, t_scale=0.1 if ctx.quick else 1.0, jacobian_sign=sign,
                    allocation=alloc)  # fmt: skip
    summary = {
        str(name): {
            stat: {
                var: float(getattr(ds[var].sel(scenario=name), stat)("seed"))
                for var in ("iae", "steady_state_error", "jacobian_positive", "stall_time")
            }
            for stat in ("mean", "min", "max")
        }
        for name in ds.scenario.values
    }
    for name, row in summary.items():
        lo, hi = row["min"]["iae"], row["max"]["iae"]
        print(f"    {name:>20}: IAE mean {row['mean']['iae']:.4g} (min {lo:.4g}, max {hi:.4g})")
    nc = write_netcdf(ds, ctx.out / "seed-study.nc", params=ctx.params)
    return [nc, write_json(ctx.out / "seed-study.json", summary)]
