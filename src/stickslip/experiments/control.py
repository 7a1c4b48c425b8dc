"""Closed-loop scenarios of the paper's §4 (Figs 12–19) and beyond: neural self-tuning PID against a tuned PID.

Every scenario runs twice from rest, with the neural controllers (and identifiers) and with fixed-gain PIDs
whose gains were tuned offline on the scenario's own nominal cost (:mod:`stickslip.tuning`), and writes
``metrics.json`` shaped ``{controller: {loop: {metric: value}}}``, the two logs as NetCDF, and figures.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .. import plots
from ..closed_loop import ClosedLoopResult, LoopSettings, run_closed_loop
from ..controller import FixedPID, FixedPIDConfig, NeuralPID, NeuralPIDConfig
from ..identifier import NeuralIdentifier, NeuralIdentifierConfig
from ..metrics import loop_metrics
from ..params import RobotParams
from ..report import LOOP_UNITS
from ..runs.atomic import write_json, write_netcdf
from ..siso import LoopDivergedError
from ..tuning import tune_gains
from ..validation import ParameterError
from . import Context, Option, register

__all__ = [
    "SCENARIOS",
    "ControlDesign",
    "Scenario",
    "default_design",
    "design_study",
    "make_controllers",
    "run_once",
    "run_scenario",
    "scenario_settings",
    "seed_study",
]

TS = 1e-2
"""Controller period T_c [s] of the scenarios (a choice; spec control.md §3 suggests 1–10 ms)."""


@dataclass(frozen=True)
class ControlDesign:
    """The controllers and identifiers of both loops, and the start point of the fixed-PID tuning."""

    neural_t: NeuralPIDConfig
    neural_r: NeuralPIDConfig
    ident_t: NeuralIdentifierConfig
    ident_r: NeuralIdentifierConfig
    fixed_t: tuple[float, float, float]
    fixed_r: tuple[float, float, float]


def default_design(seed: int = 0, ts: float = TS) -> ControlDesign:
    """The documented default design (README "Closed loop").

    Translation: K_max is 8 × a rough hand design (3 V for a 5 mm error, integral time 2 s, derivative time
    80 ms) and η = 1, the lowest worst-case IAE over seeds in the ``neural-design`` study on ``translate``.
    Rotation: K_max is 2 × the hand design (3 V for 0.05 rad, same times), η = 0.01 (not studied).
    Inputs and cost are normalised by 1 mm (0.01 rad); plant gains by 1e-5 m/V (1e-2 rad/V) per second of
    T_c, the order the identifiers find. Both loops are told the sign of their plant gain (+1: a larger
    command moves the robot further forward, or turns it further), because online identification in closed
    loop, without excitation, often returns a one-step Jacobian of the wrong sign (see the README).
    """
    neural_t = NeuralPIDConfig(
        kp_max=4800.0, ki_max=2400.0, kd_max=400.0, ts=ts, u_limit=3.0, hidden=6, eta=1.0,
        e_scale=1e-3, i_scale=1e-3, d_scale=1e-3, y_scale=1e-3, u_scale=3.0, jacobian_scale=1e-5 * ts,
        jacobian_sign=1, seed=seed,
    )  # fmt: skip
    neural_r = NeuralPIDConfig(
        kp_max=120.0, ki_max=60.0, kd_max=10.0, ts=ts, u_limit=3.0, hidden=6, eta=0.01,
        e_scale=1e-2, i_scale=1e-2, d_scale=1e-2, y_scale=1e-2, u_scale=3.0, jacobian_scale=1e-2 * ts,
        jacobian_sign=1, seed=seed + 1,
    )  # fmt: skip
    ident_t = NeuralIdentifierConfig(
        n_u=2, n_y=2, hidden=8, eta=0.05, u_scale=3.0, y_scale=0.02, residual=True, dy_scale=3.42e-3 * ts,
        seed=seed + 2,
    )  # fmt: skip
    ident_r = NeuralIdentifierConfig(
        n_u=2, n_y=2, hidden=8, eta=0.05, u_scale=3.0, y_scale=0.2, residual=True, dy_scale=0.1 * ts,
        seed=seed + 3,
    )  # fmt: skip
    return ControlDesign(neural_t, neural_r, ident_t, ident_r, (600.0, 300.0, 50.0), (60.0, 30.0, 5.0))


def _const(value: float) -> Callable[[np.ndarray], np.ndarray]:
    return lambda t: np.full(t.shape, value)


def _staircase(levels: tuple[float, ...], period: float) -> Callable[[np.ndarray], np.ndarray]:
    lv = np.asarray(levels)
    return lambda t: lv[np.minimum((t // period).astype(int), lv.size - 1)]


@dataclass(frozen=True)
class Scenario:
    """A closed-loop scenario: references, horizon, plant variant, allocation and optional mid-run change.

    Attributes:
        name, summary, figures: registry entries.
        t_end: horizon [s].
        x_d, phi_d: references as functions of time [m], [rad].
        plant: robot used (from the user's parameters).
        change: robot after ``t_end / 2`` (robustness runs), or None.
        allocation: ``"mixer"`` or ``"primitives"``.
        deadzone: V_min [V] of the mixer's dead-zone inverse (0 = the plain plant.md §1.6 mixer).
        tune_loop: which fixed-PID loop is tuned offline (the other keeps its start gains).
    """

    name: str
    summary: str
    figures: str
    t_end: float
    x_d: Callable[[np.ndarray], np.ndarray]
    phi_d: Callable[[np.ndarray], np.ndarray]
    plant: Callable[[RobotParams], RobotParams] = lambda p: p
    change: Callable[[RobotParams], RobotParams] | None = None
    allocation: str = "mixer"
    tune_loop: str = "translation"
    deadzone: float = 2.05


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("translate", "x_d = 20 mm, phi_d = 0 at Table 1", "Figs 12-15", 20.0, _const(0.02), _const(0.0)),
        Scenario(
            "rotate", "x_d = 0, phi_d = 0.2 rad at Table 1 with the plant.md mixer", "Figs 16-19", 120.0,
            _const(0.0), _const(0.2), tune_loop="rotation", deadzone=0.0,
        ),
        Scenario(
            "rotate-primitives", "x_d = 0, phi_d = 0.2 rad at Table 1, switching between motion primitives",
            "Figs 16-19", 120.0, _const(0.0), _const(0.2), allocation="primitives", tune_loop="rotation",
        ),
        Scenario(
            "rotate-low-friction", "x_d = 0, phi_d = 0.2 rad on a mu = 0.1 surface (mixer)", "Figs 16-19", 20.0,
            _const(0.0), _const(0.2), plant=lambda p: dataclasses.replace(p, mu=0.1), tune_loop="rotation",
            deadzone=0.0,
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
            "track-phi-staircase", "phi_d steps 0.05, 0.1, 0.15, 0.2 rad every 30 s (primitives, Table 1)",
            "several paths", 120.0, _const(0.0), _staircase((0.05, 0.10, 0.15, 0.20), 30.0),
            allocation="primitives", tune_loop="rotation",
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
    )
}  # fmt: skip


def make_controllers(
    design: ControlDesign,
    kind: str,
    fixed_t: tuple[float, float, float] | None = None,
    fixed_r: tuple[float, float, float] | None = None,
) -> tuple[NeuralPID | FixedPID, NeuralPID | FixedPID]:
    """Fresh (translation, rotation) controllers of ``kind`` ``"neural"`` or ``"fixed"`` (gains default to the
    design's tuning start point)."""
    if kind == "neural":
        return NeuralPID(design.neural_t), NeuralPID(design.neural_r)
    if kind == "fixed":
        ts = design.neural_t.ts
        gt = design.fixed_t if fixed_t is None else fixed_t
        gr = design.fixed_r if fixed_r is None else fixed_r
        return FixedPID(FixedPIDConfig(*gt, ts=ts)), FixedPID(FixedPIDConfig(*gr, ts=ts))
    raise ParameterError(f"controller kind = {kind!r}; allowed: 'neural', 'fixed'")


def scenario_settings(scenario: Scenario, params: RobotParams, ts: float, deadzone: float = 0.0) -> LoopSettings:
    if scenario.allocation == "primitives":
        from ..allocation import primitives

        return LoopSettings(ts=ts, allocation="primitives", primitives=primitives(params), dwell=5)
    return LoopSettings(ts=ts, deadzone_inverse=deadzone)


def run_once(
    scenario: Scenario,
    params: RobotParams,
    settings: LoopSettings,
    design: ControlDesign,
    pair: tuple[NeuralPID | FixedPID, NeuralPID | FixedPID],
    t_end: float,
    with_change: bool = True,
) -> ClosedLoopResult:
    """One closed-loop run of ``scenario`` with the controller ``pair`` and fresh identifiers of ``design``."""
    t = np.arange(round(t_end / settings.ts)) * settings.ts
    change = scenario.change if with_change else None
    return run_closed_loop(
        params, scenario.x_d(t), scenario.phi_d(t), pair[0], pair[1],
        NeuralIdentifier(design.ident_t), NeuralIdentifier(design.ident_r), settings,
        params_after=None if change is None else change(params), t_change=None if change is None else t_end / 2,
    )  # fmt: skip


def run_scenario(
    scenario: Scenario,
    params: RobotParams,
    *,
    design: ControlDesign | None = None,
    t_end: float | None = None,
    tune_evals: int = 40,
    deadzone: float | None = None,
) -> dict[str, Any]:
    """Tune the fixed PID, run both controllers; returns logs, metrics, tuning record and errors.

    ``deadzone`` overrides the scenario's dead-zone inverse V_min [V] (0 = plain mixer).
    """
    design = default_design() if design is None else design
    t_end = scenario.t_end if t_end is None else t_end
    plant_params = scenario.plant(params)
    deadzone = scenario.deadzone if deadzone is None else deadzone
    settings = scenario_settings(scenario, plant_params, design.neural_t.ts, deadzone)
    loop_name = scenario.tune_loop

    def cost(gains: tuple[float, float, float]) -> float:
        fixed_t, fixed_r = (gains, design.fixed_r) if loop_name == "translation" else (design.fixed_t, gains)
        pair = make_controllers(design, "fixed", fixed_t, fixed_r)
        res = run_once(scenario, plant_params, settings, design, pair, t_end, with_change=False)
        return loop_metrics(res)[loop_name]["iae"]

    start = design.fixed_t if loop_name == "translation" else design.fixed_r
    tuning = tune_gains(cost, start, max_evals=tune_evals)
    fixed_t, fixed_r = (
        (tuning.gains, design.fixed_r) if loop_name == "translation" else (design.fixed_t, tuning.gains)
    )

    results: dict[str, ClosedLoopResult] = {}
    errors: dict[str, str] = {}
    for name in ("neural", "fixed"):
        try:
            pair = make_controllers(design, name, fixed_t, fixed_r)
            results[name] = run_once(scenario, plant_params, settings, design, pair, t_end)
        except LoopDivergedError as err:
            results[name] = err.partial  # type: ignore[assignment]
            errors[name] = str(err)
    metrics: dict[str, Any] = {}
    t_change = t_end / 2 if scenario.change is not None else None
    for name, res in results.items():
        m = loop_metrics(res) if res.n > 1 else {}
        if t_change is not None and res.n > 1:
            after = loop_metrics(res, t_from=t_change)
            for loop in m:
                m[loop]["iae_after_change"] = after[loop]["iae"]
        metrics[name] = m
    return {
        "results": results,
        "metrics": metrics,
        "errors": errors,
        "tuning": {
            "loop": loop_name,
            "start_gains": list(tuning.start),
            "start_iae": tuning.start_cost,
            "tuned_gains": list(tuning.gains),
            "tuned_iae": tuning.cost,
            "evaluations": tuning.evaluations,
            "fixed_translation_gains": list(fixed_t),
            "fixed_rotation_gains": list(fixed_r),
        },
        "settings": settings,
        "params": plant_params,
        "t_change": t_change,
    }


def _json_safe(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _write(ctx: Context, scenario: Scenario, out: dict[str, Any]) -> list[Path]:
    written = []
    metrics_path = ctx.out / "metrics.json"
    write_json(metrics_path, out["metrics"])
    written.append(metrics_path)
    info = {
        "scenario": scenario.name,
        "summary": scenario.summary,
        "tuning": out["tuning"],
        "errors": out["errors"],
        "allocation": out["settings"].allocation,
        "primitives": [dataclasses.asdict(p) for p in out["settings"].primitives],
        "params": dataclasses.asdict(out["params"]),
        "t_change": out["t_change"],
    }
    info_path = ctx.out / "scenario.json"
    write_json(info_path, info)
    written.append(info_path)
    for name, res in out["results"].items():
        if res.n > 0:
            written.append(res.to_netcdf(ctx.out / f"{name}.nc"))
    results = {k: v for k, v in out["results"].items() if v.n > 1}
    title = f"{scenario.name}: {scenario.summary}"
    for kind, fig in (
        ("tracking", plots.closed_loop_tracking(results, title, out["t_change"])),
        ("gains", plots.closed_loop_gains(results, title)),
        ("identifier", plots.closed_loop_identifier(results, title)),
        ("voltages", plots.closed_loop_voltages(results, title)),
    ):
        written.append(plots.save(fig, ctx.out / f"{scenario.name}_{kind}.png"))
    return written


def _summary(out: dict[str, Any]) -> str:
    lines = []
    for ctrl, loops in out["metrics"].items():
        for loop, m in loops.items():
            iae_unit, iae_scale, err_unit, err_scale = LOOP_UNITS[loop]
            lines.append(
                f"    {ctrl:>6} {loop + ':':<12} IAE {m['iae'] * iae_scale:.3g} {iae_unit}, steady-state error "
                f"{m['steady_state_error'] * err_scale:.3g} {err_unit}, settling {m['settling_time']:.3g} s"
            )
    for ctrl, err in out["errors"].items():
        lines.append(f"    {ctrl}: {err}")
    return "\n".join(lines)


def _make_runner(scenario: Scenario) -> Callable[[Context], list[Path]]:
    def run(ctx: Context) -> list[Path]:
        quick = ctx.quick
        t_end = min(scenario.t_end, 3.0) if quick else float(ctx.options["t_end"] or scenario.t_end)
        evals = 4 if quick else int(ctx.options["tune_evals"])
        design = default_design(seed=int(ctx.options["seed"]), ts=float(ctx.options["ts"]))
        deadzone = float(ctx.options["deadzone"])
        out = run_scenario(
            scenario, ctx.params, design=design, t_end=t_end, tune_evals=evals,
            deadzone=None if deadzone < 0 else deadzone,
        )  # fmt: skip
        print(_summary(out))
        return _write(ctx, scenario, out)

    run.__doc__ = f"Closed-loop scenario {scenario.name}: {scenario.summary}."
    return run


for _scenario in SCENARIOS.values():
    register(
        _scenario.name,
        _scenario.summary,
        figures=_scenario.figures,
        t_end=Option(0.0, f"horizon [s] (0: the scenario's {_scenario.t_end:g} s)", low=0.0),
        tune_evals=Option(40, "closed-loop runs for tuning the fixed PID", low=1),
        seed=Option(0, "seed of the neural controllers' and identifiers' initial weights", low=0),
        ts=Option(TS, "controller period T_c [s] (a whole multiple of 1e-5 s)", low=1e-4, high=1.0),
        deadzone=Option(
            -1.0,
            f"mixer dead-zone inverse V_min [V], 0 = off (-1: the scenario's {_scenario.deadzone:g})",
            low=-1.0,
            high=2.99,
        ),
    )(_make_runner(_scenario))


GAIN_MULTIPLIERS = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
LEARNING_RATES = (0.0, 0.01, 0.1, 1.0, 10.0)


def design_study(
    params: RobotParams,
    *,
    multipliers: tuple[float, ...] = GAIN_MULTIPLIERS,
    etas: tuple[float, ...] = LEARNING_RATES,
    seeds: int = 5,
    t_end: float = 20.0,
) -> xr.Dataset:
    """IAE and steady-state error of the neural translation PID on ``translate`` over K_max and η.

    K_max = multiplier × the hand design (600 V/m, 300 V/(m s), 50 V s/m); η = 0 is the frozen random network
    (a fixed, randomly gain-scheduled PID): the ablation that shows what learning adds. The default design was
    chosen from this study (the lowest worst-case IAE over the seeds), then used unchanged in every scenario.
    """
    import xarray as xr

    sc = SCENARIOS["translate"]
    pp = sc.plant(params)
    iae = np.empty((len(multipliers), len(etas), seeds))
    sse = np.empty_like(iae)
    for i, m in enumerate(multipliers):
        for j, eta in enumerate(etas):
            for s in range(seeds):
                d = default_design(seed=s)
                nt = dataclasses.replace(d.neural_t, kp_max=600.0 * m, ki_max=300.0 * m, kd_max=50.0 * m, eta=eta)
                d = dataclasses.replace(d, neural_t=nt)
                settings = scenario_settings(sc, pp, nt.ts, sc.deadzone)
                res = run_once(sc, pp, settings, d, make_controllers(d, "neural"), t_end)
                mt = loop_metrics(res)["translation"]
                iae[i, j, s] = mt["iae"]
                sse[i, j, s] = mt["steady_state_error"]
    dims = ("multiplier", "eta", "seed")
    return xr.Dataset(
        {
            "iae": (dims, iae, {"units": "m s", "long_name": "IAE of the translation loop"}),
            "steady_state_error": (dims, sse, {"units": "m", "long_name": "steady-state error"}),
        },
        coords={
            "multiplier": ("multiplier", np.asarray(multipliers), {"long_name": "K_max / hand design"}),
            "eta": ("eta", np.asarray(etas), {"long_name": "learning rate"}),
            "seed": ("seed", np.arange(seeds)),
        },
        attrs={"scenario": "translate", "t_end": t_end, "deadzone_inverse": sc.deadzone},
    )


@register(
    "neural-design",
    "design study of the neural translation PID: IAE on translate over K_max and learning rate, 5 seeds",
    figures="(design)",
    seeds=Option(5, "seeds per setting", low=1),
)
def run_design_study(ctx: Context) -> list[Path]:
    """Write the design study (how the default K_max and η were chosen)."""
    seeds = 1 if ctx.quick else int(ctx.options["seeds"])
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
    nc = ctx.out / "neural-design.nc"
    write_netcdf(ds, nc, params=ctx.params)
    return [nc, plots.save(plots.design_study(ds), ctx.out / "neural-design.png")]


def seed_study(
    params: RobotParams,
    *,
    seeds: int = 5,
    t_scale: float = 1.0,
    jacobian_sign: int = 1,
    deadzone: float | None = None,
) -> xr.Dataset:
    """IAE and steady-state error of the neural controllers in every scenario, over ``seeds`` initial weights.

    The fixed PID does not depend on a seed; the scenario runs report it. ``t_scale`` shortens the horizons;
    ``jacobian_sign`` (both loops) and ``deadzone`` (mixer scenarios; None: each scenario's) allow ablations.
    """
    names = list(SCENARIOS)
    iae = np.empty((len(names), seeds))
    sse = np.empty_like(iae)
    jpos = np.empty_like(iae)
    for i, name in enumerate(names):
        sc = SCENARIOS[name]
        pp = sc.plant(params)
        dz = sc.deadzone if deadzone is None or sc.deadzone == 0.0 else deadzone
        settings = scenario_settings(sc, pp, TS, dz)  # primitives computed once per scenario
        for s in range(seeds):
            d = default_design(seed=s)
            d = dataclasses.replace(
                d,
                neural_t=dataclasses.replace(d.neural_t, jacobian_sign=jacobian_sign),
                neural_r=dataclasses.replace(d.neural_r, jacobian_sign=jacobian_sign),
            )
            res = run_once(sc, pp, settings, d, make_controllers(d, "neural"), sc.t_end * t_scale)
            m = loop_metrics(res)[sc.tune_loop]
            iae[i, s] = m["iae"]
            sse[i, s] = m["steady_state_error"]
            jpos[i, s] = np.mean(res["J_t" if sc.tune_loop == "translation" else "J_r"] > 0.0)
    return xr.Dataset(
        {
            "iae": (("scenario", "seed"), iae, {"long_name": "IAE of the scenario's main loop (SI units)"}),
            "steady_state_error": (("scenario", "seed"), sse, {"long_name": "steady-state error (SI units)"}),
            "jacobian_positive": (("scenario", "seed"), jpos, {"long_name": "fraction of samples with J_m > 0"}),
        },
        coords={"scenario": names, "seed": np.arange(seeds)},
        attrs={
            "t_scale": t_scale,
            "jacobian_sign": jacobian_sign,
            "deadzone": -1.0 if deadzone is None else deadzone,
        },
    )


@register(
    "seed-study",
    "neural controllers in every scenario over several seeds of their initial weights (no tuning)",
    figures="(robustness)",
    seeds=Option(5, "seeds", low=1),
    jacobian_sign=Option(1, "known plant-gain sign given to both neural PIDs (0: none, the ablation)", -1, 1),
    deadzone=Option(-1.0, "dead-zone inverse V_min of the translation scenarios (-1: theirs, 0: off)", low=-1.0),
)
def run_seed_study(ctx: Context) -> list[Path]:
    """Write the seed study as NetCDF and JSON (mean, min, max per scenario)."""
    seeds = 2 if ctx.quick else int(ctx.options["seeds"])
    sign = int(ctx.options["jacobian_sign"])
    dz = float(ctx.options["deadzone"])
    ds = seed_study(
        ctx.params, seeds=seeds, t_scale=0.1 if ctx.quick else 1.0, jacobian_sign=sign,
        deadzone=None if dz < 0 else dz,
    )  # fmt: skip
    summary = {
        str(name): {
            stat: {
                var: float(getattr(ds[var].sel(scenario=name), stat)("seed"))
                for var in ("iae", "steady_state_error", "jacobian_positive")
            }
            for stat in ("mean", "min", "max")
        }
        for name in ds.scenario.values
    }
    for name, row in summary.items():
        lo, hi = row["min"]["iae"], row["max"]["iae"]
        print(f"    {name:>20}: IAE mean {row['mean']['iae']:.4g} (min {lo:.4g}, max {hi:.4g})")
    nc = ctx.out / "seed-study.nc"
    write_netcdf(ds, nc, params=ctx.params)
    js = ctx.out / "seed-study.json"
    write_json(js, summary)
    return [nc, js]
