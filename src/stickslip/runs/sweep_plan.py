"""What a sweep runs, checked before any work: its cases (robot, options, id) over the grid axes, the population
members and the seeds, and the configuration that makes two sweeps the same sweep (:func:`plan_sweep`)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from stickslip.common.validation import ParameterError, short
from stickslip.robot.params import RobotParams
from stickslip.runs.experiment import Measure, get, load_catalogues
from stickslip.runs.grid import (
    MAX_CASES,
    MAX_SEED,
    Distribution,
    draw_population,
    parse_axis,
    parse_distribution,
    parse_seeds,
)

__all__ = ["CASES", "DATASET", "KIND", "Case", "SweepPlan", "plan_sweep"]

CASES = "cases"
"""Sub-folder of a sweep's output with one JSON record per finished case."""
DATASET = "sweep.nc"
"""The collected dataset in a sweep's output folder."""
KIND = "sweep"
"""The ``experiment`` field of a sweep folder's manifest."""


@dataclass(frozen=True)
class Case:
    """One run of a sweep: its position ``index`` in the dataset, the robot, the options, and its id.

    ``values`` maps each swept name (grid axes, sampled parameters, ``seed``) to this case's value.
    """

    index: tuple[int, ...]
    values: dict[str, Any]
    params: RobotParams
    options: dict[str, Any]
    case_id: str

    def label(self) -> str:
        """The swept values, e.g. ``mu=0.2 k=1e+04 seed=1``."""
        return _label(self.values)


def _label(values: Mapping[str, Any]) -> str:
    return " ".join(f"{k}={short(v) if isinstance(v, float) else v}" for k, v in values.items())


@dataclass(frozen=True)
class SweepPlan:
    """A checked sweep: the experiment, its dimensions and coordinates, the cases, and the config.

    ``config`` (JSON) is what makes two sweeps the same sweep (``resume`` compares it).
    """

    experiment: str
    dims: tuple[str, ...]
    coords: dict[str, Any]
    cases: tuple[Case, ...]
    config: dict[str, Any]
    population: dict[str, list[float]] = field(default_factory=dict)
    measure: Measure | None = None
    """The experiment's measure, handed to the workers (it pickles: no worker looks a name up)."""

    @property
    def shape(self) -> tuple[int, ...]:
        """Length of every dimension."""
        return tuple(len(self.coords[d]) for d in self.dims)


def _case_id(experiment: str, params: RobotParams, options: dict[str, Any]) -> str:
    blob = json.dumps({"experiment": experiment, "params": dataclasses.asdict(params), "options": options},
                      sort_keys=True, default=str)  # fmt: skip
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _json_value(v: Any) -> Any:
    return float(v) if isinstance(v, np.floating) else int(v) if isinstance(v, np.integer) else v


def plan_sweep(
    experiment: str,
    grid: Mapping[str, Any] | None = None,
    *,
    seeds: int | str | Sequence[int] | None = None,
    sample: Mapping[str, str | Distribution] | None = None,
    n: int | None = None,
    sample_seed: int = 0,
    params: RobotParams | None = None,
    options: Mapping[str, Any] | None = None,
    quick: bool = False,
) -> SweepPlan:
    """Check a sweep and list its cases (no work); every problem raises :class:`ParameterError` (one line).

    Args:
        experiment: a registered experiment that can be swept (it has a ``measure``).
        grid: name -> values (a spec string such as ``"0.1:0.5:9"``, ``"1e3:1e5:5:log"``, ``"1,2,3"``, a
            number, or a list): each name a RobotParams field or an option of the experiment.
        seeds: a count (0 … N−1) or a list of seeds of the experiment's ``seed`` option (None: the option's
            value, one seed). Refused for an experiment without a seed.
        sample: name -> distribution (``"uniform:0.15:0.45"``, ``"loguniform:a:b"``, ``"normal:mean:sd"``),
            drawn ``n`` times from PCG64 seeded ``sample_seed`` (one population, crossed with the grid).
        params: the robot every case starts from (Table 1 by default).
        options: the experiment's options shared by every case (as for ``stickslip run --opt``).
        quick: the options' ``--quick`` values for the options not given.
    """
    exp = get(experiment)
    if exp.measure is None:
        can = ", ".join(name for name, e in load_catalogues().items() if e.measure is not None)
        raise ParameterError(f"experiment {experiment} cannot be swept (it writes files, not one case's metrics); "
                             f"allowed: {can}")  # fmt: skip
    if quick and not exp.quick_in_options:
        raise ParameterError(f"--quick: experiment {experiment} has no quick options to sweep with")
    base = params if params is not None else RobotParams()
    given = {str(k): v for k, v in (options or {}).items()}
    grid = dict(grid or {})
    sample = dict(sample or {})
    fields = RobotParams.field_names()
    base_options = exp.parse_options(given, quick=quick)
    fixed = exp.fixed_params(base_options)
    seeded = "seed" in exp.options

    def kind_of(name: str, flag: str) -> str:
        if name == "seed":
            raise ParameterError(f"{flag} seed: seeds are given with --seeds (seeds= in the API), not {flag}")
        if name in fields:
            if name in fixed:
                raise ParameterError(f"{flag} {name}: experiment {experiment} {fixed[name]}; it cannot sweep it")
            return "param"
        if name in exp.options:
            if name in given:
                raise ParameterError(f"{flag} {name} and --opt {name}: give it once (the sweep sets it)")
            return "option"
        raise ParameterError(
            f"{flag} {name}: neither a RobotParams field nor an option of {experiment}; valid names: "
            f"{', '.join(fields)}; options: {', '.join(n for n in exp.options if n != 'seed') or '(none)'}"
        )

    axes: dict[str, list[Any]] = {}
    kinds: dict[str, str] = {}
    for name, spec in grid.items():
        kinds[name] = kind_of(name, "--grid")
        opt = exp.options.get(name) if kinds[name] == "option" else None
        if opt is not None and opt.text:
            raise ParameterError(f"--grid {name}: option {name} is text, not an axis; allowed: --opt {name}=... "
                                 "for every case, or one sweep per value")  # fmt: skip
        axis_values: list[Any]
        if opt is not None and opt.choices and isinstance(spec, str) and ":" not in spec:
            axis_values = [p.strip() for p in spec.split(",")]  # names, as written (not read as numbers)
        else:
            axis_values = parse_axis(name, spec)
        if opt is not None and isinstance(opt.default, int):  # 2.0 from "2" or "1:4:4" is the integer 2
            axis_values = [int(v) if isinstance(v, float) and v.is_integer() else v for v in axis_values]
        if kinds[name] == "param":
            bad = [v for v in axis_values if not isinstance(v, float)]
            if bad:
                raise ParameterError(f"--grid {name}={bad[0]!r}: not a number")
        else:
            try:
                axis_values = [exp.options[name].parse(name, v) for v in axis_values]
            except ParameterError as err:
                raise ParameterError(f"--grid {name}: {err}") from None
        if len({json.dumps(_json_value(v)) for v in axis_values}) != len(axis_values):
            raise ParameterError(f"--grid {name}: a value occurs twice; allowed: each value once")
        axes[name] = [_json_value(v) for v in axis_values]
    dists: dict[str, Distribution] = {}
    for name, spec in sample.items():
        if name in axes:
            raise ParameterError(f"--sample {name} and --grid {name}: give it once")
        kinds[name] = kind_of(name, "--sample")
        o = exp.options.get(name)
        if kinds[name] == "option" and o is not None and (o.choices or o.text or isinstance(o.default, int)):
            raise ParameterError(f"--sample {name}: option {name} is not a real number; allowed: --grid {name}")
        dists[name] = parse_distribution(name, spec)
    if dists and n is None:
        raise ParameterError("--sample needs --n, the size of the population (n= in the API)")
    if n is not None:
        if not dists:
            raise ParameterError(f"--n {n}: without --sample there is no population to draw")
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_CASES:
            raise ParameterError(f"--n {n!r}; allowed: a whole number 1 ... {MAX_CASES}")
    if isinstance(sample_seed, bool) or not isinstance(sample_seed, int) or not 0 <= sample_seed <= MAX_SEED:
        raise ParameterError(f"--sample-seed {sample_seed!r}; allowed: a whole number 0 ... {MAX_SEED}")
    if sample_seed != 0 and not dists:
        raise ParameterError(f"--sample-seed {sample_seed}: without --sample there is no population to draw")
    if seeds is not None and not seeded:
        raise ParameterError(f"--seeds: experiment {experiment} has no seed (it is deterministic); drop --seeds")
    if seeds is not None and "seed" in given:
        raise ParameterError("--seeds and --opt seed: give the seeds once")
    seed_list = parse_seeds(seeds) if seeds is not None else None

    dims: list[str] = list(axes)
    coords: dict[str, Any] = dict(axes)
    population = draw_population(dists, n, sample_seed) if dists and n is not None else {}  # n: checked above
    if dists:
        dims.append("sample")
        coords["sample"] = list(range(n or 0))
    if seeded:
        dims.append("seed")
        coords["seed"] = seed_list if seed_list is not None else [int(base_options["seed"])]
        if not all(0 <= sd <= MAX_SEED for sd in coords["seed"]):
            raise ParameterError(f"option seed = {coords['seed'][0]}; allowed: 0 ... {MAX_SEED} in a sweep")
    total = math.prod(len(coords[d]) for d in dims)
    if total > MAX_CASES:
        raise ParameterError(f"the sweep has {total} cases; allowed: at most {MAX_CASES}")

    cases: list[Case] = []
    deep_done: list[dict[str, Any]] = []
    for index in np.ndindex(*[len(coords[d]) for d in dims]):
        values: dict[str, Any] = {}
        p_changes: dict[str, float] = {}
        o_changes: dict[str, Any] = {}
        for d, i in zip(dims, index, strict=True):
            if d == "sample":
                for name in dists:
                    values[name] = population[name][i]
                    (p_changes if kinds[name] == "param" else o_changes)[name] = population[name][i]
            elif d == "seed":
                values["seed"] = coords["seed"][i]
                o_changes["seed"] = coords["seed"][i]
            else:
                values[d] = coords[d][i]
                (p_changes if kinds[d] == "param" else o_changes)[d] = coords[d][i]
        try:
            p = base.replace(**p_changes)
            opts = exp.parse_options({**given, **o_changes}, quick=quick)
            deep = opts not in deep_done  # the experiment's own checks once per distinct set of options
            exp.check(p, opts, quick=quick, overridden=tuple(p_changes), deep=deep)
            if deep:
                deep_done.append(opts)
        except ParameterError as err:
            raise ParameterError(f"sweep case {_label(values)}: {err}") from None
        cases.append(Case(tuple(int(i) for i in index), values, p, opts,
                          _case_id(experiment, p, exp.identity(opts))))  # fmt: skip
    from stickslip.common.version import __version__

    shared = {k: v for k, v in base_options.items() if k not in axes and k not in dists and k != "seed"}
    config = {
        "kind": KIND,
        "experiment": experiment,
        "version": __version__,
        "params": dataclasses.asdict(base),
        "options": exp.identity(shared),
        "grid": axes,
        "sample": {k: d.text() for k, d in dists.items()},
        "n": n,
        "sample_seed": sample_seed if dists else None,
        "seeds": coords.get("seed"),
    }
    config = json.loads(json.dumps(config, default=_json_value))
    return SweepPlan(experiment, tuple(dims), coords, tuple(cases), config, population, exp.measure)
