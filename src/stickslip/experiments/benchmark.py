"""The fair benchmark (issue 9, item 1) as ``stickslip run benchmark --out DIR``; protocol in
:mod:`stickslip.studies.protocol`.

Steps: tune the nominal PID (nominal robot) and the robust PID (training robots) at once on a pool of local
processes; then three sweeps (:func:`stickslip.sweep`, same pool) of the one-run experiment ``benchmark-case``
over the test conditions: the neural designs × seeds, the two fixed baselines, and the oracle (re-tuned per
condition). Writes ``summary.json`` ``{variant: {iae_ratio_mean, iae_ratio_worst, divergences, nominal_ratio}}``,
``benchmark.nc`` (every run's IAE and the table), ``benchmark.json`` (training, robots, change runs, targets,
timing), ``benchmark_limit_ratio.png`` and the sweeps' folders ``sweeps/{neural,fixed,oracle,limit}``
(resumable).

``--quick``: the same protocol on 4 test robots × 1 seed, 6 tuning and 6 oracle evaluations, 10 s training runs
(the options' quick values; ``stickslip reproduce --quick`` runs this too).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import functools
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from stickslip.common.atomic import write_json, write_netcdf
from stickslip.common.validation import SEED_MAX, ParameterError
from stickslip.control.design import DESIGNS, HAND_T, default_design
from stickslip.control.min_time import min_time_pair, min_time_settings
from stickslip.control.tuning import TuningResult, tune_gains
from stickslip.plots import figures as plots
from stickslip.plots.benchmark import benchmark_figure
from stickslip.robot.maps import cached_phase_map
from stickslip.robot.params import RobotParams
from stickslip.runs import executors
from stickslip.runs.experiment import Context, Option, register
from stickslip.studies import protocol as bm
from stickslip.studies.premise import controller_period
from stickslip.studies.scenarios import SCENARIOS
from stickslip.studies.scores import FIXED, LIMIT, LIMIT_FIELDS, MIN_TIME, VARIANTS, benchmark_tables, collect

__all__ = ["VARIANTS", "benchmark_tables", "measure_case"]  # the tables live in stickslip.studies.scores

_MAP_NOTE = {
    "nominal": "the nominal robot's (every controller), tau_model = nominal tau_m",
    "own": "each test robot's own (diagnostic; tuning on the nominal map), tau_model = nominal tau_m",
}


# The option sets below go into register(**...): typed dict[str, Any] (their values are Options), as mypy
# matches the values of a ** dict against every keyword parameter of register, not only its **options.
def _population_options(quick_robots: int | None = None) -> dict[str, Any]:
    d = bm.Population()
    opts = {
        "robots": Option(64, "test robots in the population", low=1, high=bm.MAX_ROBOTS, quick=quick_robots),
        "population_seed": Option(0, "seed of the test population (PCG64)", low=0, high=SEED_MAX),
    }
    units = {"mu": "[-]", "mass": "[x nominal M]", "k": "[N/m]", "motor_gain": "[x eq 20]", "mismatch": "[-]",
             "tau_m": "[s]"}  # fmt: skip
    for name, (low, high, _, _) in bm.Population.LIMITS.items():  # the open ends: Population.from_options
        a, b = getattr(d, name)
        opts[f"{name}_low"] = Option(a, f"population: lowest {name} {units[name]}", low=low, high=high)
        opts[f"{name}_high"] = Option(b, f"population: highest {name} {units[name]}", low=low, high=high)
    return opts


def _gains(o: dict[str, Any], which: str) -> tuple[float, float, float]:
    return float(o[f"{which}_kp"]), float(o[f"{which}_ki"]), float(o[f"{which}_kd"])


def _period(o: dict[str, Any]) -> float:
    """Controller period [s] of every benchmark run: 10 ms, or ``cycles`` motor revolutions at 3 V."""
    return controller_period(int(o.get("cycles", 0)))


_CYCLES = Option(0, "every controller samples each N motor revolutions at 3 V (N x 40.6 ms), and is designed or "
                 "tuned at that period; 0: 10 ms", low=0, high=20)  # fmt: skip


def measure_case(params: RobotParams, o: dict[str, Any]) -> dict[str, float]:
    """One benchmark run: ``variant`` on ``condition`` (robot ``params`` is the nominal one), scored.

    Metrics: ``iae``, ``iae_after_change`` [m s], ``max_error`` [m], ``diverged`` (0/1), ``max_phi`` [rad],
    ``final_x`` [m], the robot's parameters
    (``mu``, ``M`` [kg], ``k`` [N/m], ``motor_gain``, ``mismatch``, ``tau_m`` [s]); the oracle adds its gains
    (``kp``, ``ki``, ``kd``) and ``evaluations``.
    """
    pop = bm.Population.from_options(o)
    code = int(o["condition"])
    robot = bm.condition_robot(code, params, pop, int(o["robots"]), int(o["population_seed"]))
    own = str(o.get("phase_map", "nominal")) == "own"
    settings = bm.settings_for(cached_phase_map(robot) if own else bm.nominal_map(params), params,
                               _period(o))  # fmt: skip
    t_end = float(o["t_end"])
    variant = str(o["variant"])
    fields = ("mu", "M", "k", "motor_gain", "mismatch", "tau_m")
    robot_fields = {f: float(getattr(robot, f)) for f in fields}
    if variant == LIMIT:  # no controller: the robot's own limit on this condition
        bound, lim = bm.limit_score(code, robot, t_end, settings.ts)
        rates = {name: float(getattr(lim, name)) for name in LIMIT_FIELDS}
        return {"iae": bound, **rates, **robot_fields}
    extra: dict[str, float] = {}
    if variant in DESIGNS:
        design, pair = bm.neural_pair(variant, int(o["seed"]), settings.ts)
        s = bm.run_condition(code, robot, pair, design, settings, t_end)
    elif variant == MIN_TIME:  # the nominal map as the prior, identified online; no tuning on any robot
        s = bm.run_condition(code, robot, min_time_pair(ts=settings.ts), default_design(),
                             min_time_settings(settings), t_end)  # fmt: skip
    else:
        design = default_design()

        def run(g: tuple[float, float, float]) -> bm.RunScore:
            return bm.run_condition(code, robot, bm.fixed_pair(g, settings.ts), design, settings, t_end)

        if variant in FIXED:
            s = run(_gains(o, variant.removesuffix("_pid")))
        else:  # the oracle: tuned on this condition itself, from the better of the two baselines
            starts = [_gains(o, "nominal"), _gains(o, "robust")]
            start = min(starts, key=lambda g: run(g).iae)
            tuned = tune_gains(lambda g: run(g).iae, start, max_evals=int(o["oracle_evals"]))
            s = run(tuned.gains)
            extra = {"kp": tuned.gains[0], "ki": tuned.gains[1], "kd": tuned.gains[2],
                     "evaluations": float(tuned.evaluations)}  # fmt: skip
    scores = {"iae": s.iae, "iae_after_change": s.iae_after_change, "max_error": s.max_error,
              "diverged": float(s.diverged), "max_phi": s.max_phi, "final_x": s.final_x}  # fmt: skip
    return {**scores, **robot_fields, **extra}


def _case_validate(params: RobotParams, o: dict[str, Any]) -> None:
    pop = bm.Population.from_options(o)
    pop.check_stable(params)
    bm.condition_robot(int(o["condition"]), params, pop, int(o["robots"]), int(o["population_seed"]))


def _gain_options() -> dict[str, Any]:
    out = {}
    for which in ("nominal", "robust"):
        for name, g, unit in zip(("kp", "ki", "kd"), HAND_T, ("V/m", "V/(m s)", "V s/m"), strict=True):
            out[f"{which}_{name}"] = Option(g, f"{which} PID's {name} [{unit}] (from the benchmark's tuning)",
                                            low=0.0, high=1e9)  # fmt: skip
    return out


@register(
    "benchmark-case",
    "one run of the fair benchmark (a controller on one test condition); the sweep case of 'benchmark'",
    figures="(benchmark)",
    in_all=False,
    measure=measure_case,
    validate=_case_validate,
    variant=Option(
        "neural",
        "controller, or 'limit': no controller, the robot's own limit on the condition (its "
        "limit IAE and top rates)",
        choices=(*VARIANTS, LIMIT),
    ),
    condition=Option(
        -1,
        "test robot index, or -1 nominal, -2 mu step, -3 mu drift, -4 payload",
        low=0,
        high=bm.MAX_ROBOTS - 1,
        special=(-1.0, -2.0, -3.0, -4.0),
    ),
    seed=Option(0, "seed of the neural design's initial weights", low=0, high=SEED_MAX),
    t_end=Option(bm.TEST_T_END, "horizon of the held-out task [s]", low=0.1, high=1e4),
    oracle_evals=Option(24, "closed-loop runs of the oracle's re-tuning per condition", low=1, high=10_000),
    phase_map=Option(
        "nominal",
        "map the allocation uses: the nominal robot's (the benchmark's, fair) or the "
        "robot's own (a diagnostic: what knowing its map is worth)",
        choices=("nominal", "own"),
    ),
    cycles=_CYCLES,
    **_population_options(),
    **_gain_options(),
)
def run_case(ctx: Context) -> list[Path]:
    """Write one case's metrics as ``benchmark-case.json`` and ``benchmark-case.nc`` (scalars)."""
    metrics = measure_case(ctx.params, dict(ctx.options))
    print("    " + ", ".join(f"{k} {v:.4g}" for k, v in metrics.items()))
    ds = xr.Dataset(
        {k: ((), v) for k, v in metrics.items()},
        attrs={"variant": str(ctx.options["variant"]), "condition": int(ctx.options["condition"])},
    )
    return [
        write_json(ctx.out / "benchmark-case.json", metrics),
        write_netcdf(ds, ctx.out / "benchmark-case.nc", params=ctx.params),
    ]


def _train_eval(nominal: RobotParams, t_end: float | None, ts: float, gains: tuple[float, float, float],
                robot: RobotParams, scenario: str) -> float:  # fmt: skip
    """One training run (module level, for the process pool): the nominal map, ``robot``, ``scenario``, at
    controller period ``ts`` [s]."""
    return bm.training_iae(gains, robot, scenario, bm.settings_for(bm.nominal_map(nominal), nominal, ts), t_end)


TUNING_FILE = "tuning.json"
"""The baselines' tuning, written once it is done, so that ``--resume`` does not tune again."""
_TUNING_KEYS = ("tune_evals", "train_t_end", "train_seed")


def _tuning_key(o: dict[str, Any], nominal: RobotParams) -> dict[str, Any]:
    """What the tuning depends on, JSON-normalised."""
    key: dict[str, Any] = {k: o[k] for k in _TUNING_KEYS}
    key["nominal"], key["ts"] = dataclasses.asdict(nominal), _period(o)
    key["population"] = bm.Population.from_options(o).options()
    return json.loads(json.dumps(key, default=float))


def _write_tuning(path: Path, o: dict[str, Any], params: RobotParams, nominal: TuningResult,
                  robust: TuningResult) -> None:  # fmt: skip
    write_json(path, {"options": _tuning_key(o, params), "nominal_pid": dataclasses.asdict(nominal),
                      "robust_pid": dataclasses.asdict(robust)})  # fmt: skip


def _read_tuning(path: Path, o: dict[str, Any], params: RobotParams) -> tuple[TuningResult, TuningResult] | None:
    """The tuning an interrupted run wrote, if it was made with these options; else None (and it is redone)."""
    try:
        record = json.loads(path.read_text())
        if record["options"] != _tuning_key(o, params):
            return None
        nom, rob = (
            TuningResult(
                tuple(r["gains"]),
                float(r["cost"]),
                tuple(r["start"]),
                float(r["start_cost"]),
                int(r["evaluations"]),
            )
            for r in (record["nominal_pid"], record["robust_pid"])
        )
        return nom, rob
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _validate(params: RobotParams, o: dict[str, Any]) -> None:
    bm.Population.from_options(o).check_stable(params)
    if int(o["train_seed"]) == int(o["population_seed"]):
        raise ParameterError(
            f"option train_seed = {o['train_seed']} equals population_seed: the robust PID's training robots "
            "would be test robots; allowed: train_seed != population_seed"
        )
    if int(o["oracle_robots"]) > int(o["robots"]):
        raise ParameterError(f"option oracle_robots = {o['oracle_robots']}; allowed: -1 (all) or 0 … "
                             f"{o['robots']} (robots)")  # fmt: skip


@register(
    "benchmark",
    "fair benchmark: controllers designed on the nominal robot, scored on a population of unknown robots",
    figures="(benchmark)",
    in_all=False,
    resumable=True,
    resolve=lambda o, quick: {  # 0 and -1 stand for: the training scenarios' own horizons, every robot
        "train_t_end": float(o["train_t_end"]) or {s: SCENARIOS[s].t_end for s in bm.TRAIN_SCENARIOS},
        "oracle_robots": int(o["robots"]) if int(o["oracle_robots"]) < 0 else int(o["oracle_robots"]),
        "ts": _period(o),
    },
    quick_in_options=True,
    validate=_validate,
    seeds=Option(3, "seeds of the neural designs' initial weights", low=1, high=100, quick=1),
    train_seed=Option(
        1, "seed of the robust PID's training robots (must differ from population_seed)", low=0, high=SEED_MAX
    ),
    tune_evals=Option(40, "cost evaluations of the nominal and robust PIDs' tuning", low=1, high=10_000, quick=6),
    oracle_evals=Option(
        24, "closed-loop runs of the oracle's re-tuning per condition", low=1, high=10_000, quick=6
    ),
    oracle_robots=Option(
        -1,
        "test robots the oracle is re-tuned on (the first N; -1: all)",
        low=0,
        high=bm.MAX_ROBOTS,
        special=(-1.0,),
    ),
    t_end=Option(bm.TEST_T_END, "horizon of the held-out task [s]", low=0.1, high=1e4),
    train_t_end=Option(
        0.0, "horizon of the training scenarios [s] (0: their own 20 s)", low=0.0, high=1e4, quick=10.0
    ),
    workers=Option(0, "local worker processes (0: every core)", low=0, high=256),
    phase_map=Option(
        "nominal",
        "map the test runs allocate from: the nominal robot's (fair), or each robot's own "
        "(a diagnostic; tuning stays nominal)",
        choices=("nominal", "own"),
    ),
    cycles=_CYCLES,
    **_population_options(quick_robots=4),
)
def run_benchmark(ctx: Context) -> list[Path]:
    """Tune the baselines on the nominal robot (and the training robots), sweep the test conditions, score."""
    from stickslip.runs.sweep import sweep

    t0 = time.perf_counter()
    o = dict(ctx.options)
    nominal = ctx.params
    pop = bm.Population.from_options(o)
    n, n_seeds = int(o["robots"]), int(o["seeds"])
    train = pop.draw(bm.N_TRAIN, int(o["train_seed"]), nominal)
    test = pop.draw(n, int(o["population_seed"]), nominal)
    train_t = float(o["train_t_end"]) or None
    workers = executors.worker_count(int(o["workers"]) or None)
    # one pool for the tuning and the four sweeps, started again if a worker dies
    pool = executors.SharedPool(workers) if workers > 1 else None
    mapper = pool.map if pool is not None else map
    evaluate = functools.partial(_train_eval, nominal, train_t, _period(o))
    written: list[Path] = []
    interrupted = True
    try:
        tuned = _read_tuning(ctx.out / TUNING_FILE, o, nominal) if ctx.resume else None
        if tuned is not None:
            tuned_nominal, tuned_robust = tuned
            print(f"    the tuning of the interrupted run, from {TUNING_FILE} (--resume)", flush=True)
        else:
            print(f"    tuning the nominal PID (nominal robot) and the robust PID ({bm.N_TRAIN} training robots) "
                  "...", flush=True)  # fmt: skip
            threads = cf.ThreadPoolExecutor(2)
            try:
                f_nom = threads.submit(bm.tune_pid, [nominal], evaluate, int(o["tune_evals"]), mapper)
                f_rob = threads.submit(bm.tune_pid, train, evaluate, int(o["tune_evals"]), mapper)
                tuned_nominal, tuned_robust = f_nom.result(), f_rob.result()
            finally:  # on Ctrl-C not waiting for the tunings: the pool's kill below ends their maps
                threads.shutdown(wait=False, cancel_futures=True)
            _write_tuning(ctx.out / TUNING_FILE, o, nominal, tuned_nominal, tuned_robust)
        t_train = time.perf_counter() - t0
        g_nom = tuple(round(g, 4) for g in tuned_nominal.gains)
        g_rob = tuple(round(g, 4) for g in tuned_robust.gains)
        print(f"    nominal PID {g_nom} (cost {tuned_nominal.cost:.4g} m s), robust PID {g_rob} (cost "
              f"{tuned_robust.cost:.4g} m s), {t_train:.0f} s", flush=True)  # fmt: skip
        common: dict[str, Any] = {**pop.options(), "robots": n, "population_seed": int(o["population_seed"]),
                                  "t_end": float(o["t_end"]), "phase_map": str(o["phase_map"]),
                                  "cycles": int(o["cycles"])}  # fmt: skip
        for which, tuning in (("nominal", tuned_nominal), ("robust", tuned_robust)):
            for name, g in zip(("kp", "ki", "kd"), tuning.gains, strict=True):
                common[f"{which}_{name}"] = g
        conditions = list(range(n)) + sorted(bm.CHANGES, reverse=True)
        k_oracle = n if int(o["oracle_robots"]) < 0 else int(o["oracle_robots"])
        oracle_conditions = list(range(k_oracle)) + sorted(bm.CHANGES, reverse=True)
        run_kw: dict[str, Any] = {"executor": pool} if pool is not None else {"workers": 1}
        resume = ctx.resume  # --resume: each sweep keeps its finished cases
        parts: dict[str, xr.Dataset] = {}
        failed: list[str] = []
        # sweep -> (its grid, its seeds, the options it sets)
        specs: dict[str, tuple[dict[str, list[str]], int | None, dict[str, Any]]] = {
            "neural": ({"condition": [str(c) for c in conditions], "variant": list(DESIGNS)}, n_seeds, {}),
            "fixed": ({"condition": [str(c) for c in conditions], "variant": [*FIXED, MIN_TIME]}, None, {}),
            "oracle": ({"condition": [str(c) for c in oracle_conditions]}, None,
                       {"variant": "oracle_pid", "oracle_evals": int(o["oracle_evals"])}),
            # the change conditions first: the drift's limit takes the phase maps of its 21 robots
            LIMIT: ({"condition": [str(c) for c in sorted(bm.CHANGES)] + [str(c) for c in range(n)]}, None,
                    {"variant": LIMIT}),
        }  # fmt: skip
        for key, (grid, seeds, extra) in specs.items():
            res = sweep(
                "benchmark-case", grid=grid, seeds=seeds, params=nominal, options={**common, **extra},
                out=ctx.out / "sweeps" / key, resume=resume, force=not resume, figures=False, **run_kw,
            )  # fmt: skip
            if res.failed:
                failed.append(f"{key}: {len(res.failed)} of {res.dataset.status.size} cases ("
                              f"{res.failed[0]['error'].splitlines()[-1]})")  # fmt: skip
                print(f"    {failed[-1]}", flush=True)
            ds = res.dataset
            ds = ds.assign_coords(condition=[str(int(float(c))) for c in ds.condition.values])
            parts[key] = ds
        interrupted = False
    finally:
        if pool is not None:
            pool.close(kill=interrupted)
    if failed:  # scores with holes would not be the benchmark's: the run fails, and --resume runs them again
        raise RuntimeError(
            "cases failed, so no scores were written: " + "; ".join(failed) + ". The finished cases are kept: "
            "run the same command with --resume to run only the failed ones again"
        )
    ds = collect(parts, n_seeds, conditions)
    for f in ("mu", "M", "k", "motor_gain", "mismatch", "tau_m"):
        vals = [getattr(r, f) for r in test] + [getattr(nominal, f)] * len(bm.CHANGES)
        ds = ds.assign_coords({f: ("condition", np.asarray(vals, dtype=float))})
    tables = benchmark_tables(ds)
    for stat in (
        "iae_ratio_mean",
        "iae_ratio_worst",
        "divergences",
        "nominal_ratio",
        "limit_ratio_median",
        "limit_ratio_mean",
        "limit_ratio_worst",
        "robots_over_2x",
        "limit_ratio_nominal",
    ):
        col = [tables["summary"].get(v, {}).get(stat, np.nan) for v in VARIANTS]
        ds[f"table_{stat}"] = ("variant", np.asarray(col, dtype=float), {"long_name": f"summary.json {stat}"})
    elapsed = time.perf_counter() - t0
    ds.attrs.update(
        protocol="the fair benchmark (docs: benchmark); per robot, ratios to the robust PID and to its limit",
        phase_map=str(o["phase_map"]),
        robots=n, seeds=n_seeds, population_seed=int(o["population_seed"]), train_seed=int(o["train_seed"]),
        ts=_period(o),
        oracle_robots=tables["oracle_robots"], elapsed_s=elapsed, workers=workers,
    )  # fmt: skip
    written.append(write_netcdf(ds, ctx.out / "benchmark.nc", params=nominal))
    written.append(write_json(ctx.out / "summary.json", tables["summary"]))
    s = tables["summary"]
    after = tables["changes"]["mu-step"]
    targets = {
        "neural mean IAE <= 0.85 x robust PID": s["neural"]["iae_ratio_mean"] <= 0.85,
        "neural worst IAE <= 1.0 x robust PID": s["neural"]["iae_ratio_worst"] <= 1.0,
        "neural 0 divergences": s["neural"]["divergences"] == 0,
        "neural on the nominal robot within 3 % of the nominal PID": s["neural"]["nominal_ratio"] <= 1.03,
        "neural IAE after a mu step <= 0.8 x nominal PID": after["neural"]["after_change_ratio_to_nominal_pid"]
        <= 0.8,
        "64 robots x 3 seeds in <= 10 min (this run's size and time)": n >= 64 and n_seeds >= 3 and elapsed <= 600,
        "neural IAE / limit: median <= 1.30": s["neural"]["limit_ratio_median"] <= 1.30,
        "neural IAE / limit: worst <= 2.0": s["neural"]["limit_ratio_worst"] <= 2.0,
        "neural mean IAE / limit >= 25 % below the robust PID's": s["neural"]["limit_ratio_mean"]
        <= 0.75 * s["robust_pid"]["limit_ratio_mean"],
    }
    record = {
        "summary": s,
        "changes": tables["changes"],
        "targets": targets,
        "training": {
            "scenarios": list(bm.TRAIN_SCENARIOS),
            "nominal_pid": dataclasses.asdict(tuned_nominal),
            "robust_pid": dataclasses.asdict(tuned_robust),
            "training_robots": [dataclasses.asdict(r) for r in train],
        },
        "test_robots": [dataclasses.asdict(r) for r in test],
        "options": o,
        "phase_map": _MAP_NOTE[str(o["phase_map"])],
        "divergence": f"a NaN/inf in the loop, or |x_d - x| > {bm.DIVERGENCE_ERROR:g} m",
        "oracle_robots": tables["oracle_robots"],
        "elapsed_s": elapsed,
        "training_s": t_train,
        "workers": workers,
    }
    written.append(write_json(ctx.out / "benchmark.json", record))
    written.append(plots.save(benchmark_figure(ds), ctx.out / "benchmark_limit_ratio.png"))
    print("    variant             IAE ratio to robust PID: mean / worst   divergences   nominal ratio"
          "   IAE / limit: median / mean / worst, robots over 2x")  # fmt: skip
    for v, row in s.items():
        if "iae_ratio_mean" not in row:
            continue
        stats = f"{row['iae_ratio_mean']:.3f} / {row['iae_ratio_worst']:.3f}"
        lim = (f"{row['limit_ratio_median']:.2f} / {row['limit_ratio_mean']:.2f} / "
               f"{row['limit_ratio_worst']:.2f}, {row['robots_over_2x']}")  # fmt: skip
        print(f"    {v:<18}  {stats:>32}   {row['divergences']:>11}   {row['nominal_ratio']:.3f}   {lim:>36}")
    ratios = ", ".join(f"{v} {after[v]['after_change_ratio_to_nominal_pid']:.3f}" for v in DESIGNS)
    print(f"    after the mu step, IAE after the change / the nominal PID's: {ratios}")
    for name, ok in targets.items():
        print(f"    {'met   ' if ok else 'MISSED'} {name}")
    print(f"    {n} robots x {n_seeds} seeds, {workers} workers: {elapsed:.0f} s (training {t_train:.0f} s)")
    return written
