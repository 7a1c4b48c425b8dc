"""The fair benchmark (issue 9, item 1): controllers designed on the nominal robot, scored on unknown robots.

Protocol (README "The fair benchmark"):

- **Design knowledge: the nominal robot only.** Every controller is designed or tuned on the nominal robot (Table
  1, or the user's ``--set``): the neural designs (:data:`~stickslip.control.design.DESIGNS`) were chosen on
  nominal ``translate``; the *nominal PID* is tuned once on the nominal robot's ``translate`` +
  ``track-staircase`` (the sum of both IAE); the phase allocator of every controller allocates from the
  **nominal robot's phase map** and assumes the nominal motor lag τ̂ = nominal ``tau_m`` (a user knows only the
  nominal robot; the map is computed once and shared by every run).
- **Robust PID**: tuned on the mean of the same cost over :data:`N_TRAIN` training robots drawn from the
  population with ``train_seed`` (disjoint from the test population's seed).
- **Oracle PID**: re-tuned on each test condition itself (its own cost, change included), from the better of
  the nominal and the robust PID: the best fixed PID we can find, so ``oracle_pid`` / ``robust_pid`` is the room
  an adaptive controller has.
- **Held-out task**: x_d = 10, 20, 10, 20 mm for 5 s each (20 s; forward and backward steps, not in training),
  φ_d = 0, on each robot of a seeded test population (:class:`Population`), on the nominal robot, and on the
  nominal robot with μ stepping 0.36 → 0.25 at 10 s, μ drifting 0.36 → 0.25 from 5 s to 15 s, or a payload of
  +30 % of the mass at 10 s (:data:`CHANGES`).
- **Score**: the translation IAE [m s]; a run *diverges* if the loop produced a NaN/inf or its error ever
  exceeded :data:`DIVERGENCE_ERROR` (1.5 × the largest reference).

Conditions are integers (:func:`condition_name`): ``i ≥ 0`` is test robot i, negative codes the nominal robot
and the mid-run changes.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import xarray as xr

from stickslip.common.validation import ParameterError
from stickslip.control.allocation import PhaseAllocator
from stickslip.control.closed_loop import ClosedLoop, ClosedLoopResult, LoopSettings
from stickslip.control.controller import FixedPID, FixedPIDConfig
from stickslip.control.design import (
    HAND_R,
    HAND_T,
    TS,
    ControlDesign,
    default_design,
    design_named,
    design_settings,
    make_controllers,
    make_identifiers,
)
from stickslip.control.kernel import FAULTS
from stickslip.control.measurement import Encoder
from stickslip.control.metrics import loop_metrics
from stickslip.control.tuning import TuningResult, tune_gains
from stickslip.robot.limits import RobotLimits, limit_iae, robot_limits, widest
from stickslip.robot.maps import cached_phase_map
from stickslip.robot.params import RobotParams
from stickslip.robot.plant import PLANT_DT, pack_params
from stickslip.runs.grid import Distribution, draw_population
from stickslip.studies.scenarios import SCENARIOS, references

__all__ = [
    "CHANGES",
    "DIVERGENCE_ERROR",
    "N_TRAIN",
    "TEST_T_END",
    "TRAIN_SCENARIOS",
    "Population",
    "RunScore",
    "check_range",
    "condition_limits",
    "condition_name",
    "condition_robot",
    "limit_score",
    "run_condition",
    "settings_for",
    "training_cost",
    "tune_pid",
]

MAX_ROBOTS = 4096
"""Largest test population (``--opt robots``)."""
N_TRAIN = 5
"""Training robots of the robust PID."""
TRAIN_SCENARIOS = ("translate", "track-staircase")
"""The scenarios every controller is designed or tuned on (nominal robot; training robots for the robust PID)."""
TEST_T_END = 20.0
"""Horizon of the held-out task [s]."""
TEST_LEVELS = (0.010, 0.020, 0.010, 0.020)
"""The held-out task's x_d levels [m], each for a quarter of the horizon."""
DIVERGENCE_ERROR = 1.5 * max(TEST_LEVELS)
"""A run whose |x_d − x| ever exceeds this [m] (or that produced a NaN/inf) has diverged."""
NOMINAL = -1
CHANGES: dict[int, str] = {-1: "nominal", -2: "mu-step", -3: "mu-drift", -4: "payload"}
"""Condition codes on the nominal robot: as it is, μ 0.36 → 0.25 step at half-time, μ drifting 0.36 → 0.25 over
the middle half, mass +30 % at half-time."""
MU_AFTER = 0.25
"""μ after the step or the drift (as ``robust-friction``) [-]."""
PAYLOAD = 1.3
"""Mass multiplier of the payload (as ``robust-mass``) [-]."""
DRIFT_STEPS = 20
"""The drift is applied as this many equal steps of μ (every 0.5 s over the middle half of 20 s)."""


def condition_name(code: int) -> str:
    """``robot-<i>`` for test robot i ≥ 0, else the name of a change (:data:`CHANGES`)."""
    return f"robot-{code}" if code >= 0 else CHANGES[code]


def check_range(name: str, a: float, b: float, low: float | None = None, high: float | None = None,
                low_open: bool = False, high_open: bool = False) -> tuple[float, float]:  # fmt: skip
    """(a, b) as the range of population field ``name`` (options ``<name>_low``, ``<name>_high``): a < b, inside
    [low, high]; refused in one line naming the options and the allowed values."""
    lo = "-inf" if low is None else f"{low:g}"
    hi = "inf" if high is None else f"{high:g}"
    inside = f"{'(' if low_open else '['}{lo}, {hi}{')' if high_open else ']'}"
    allowed = f"allowed: {name}_low < {name}_high, both in {inside}"
    where = f"option {name}_low = {a:g}, {name}_high = {b:g}"
    if not (np.isfinite(a) and np.isfinite(b)) or not a < b:
        raise ParameterError(f"{where}: an empty or inverted population range; {allowed}")
    for v in (a, b):
        if (low is not None and (v < low or (low_open and v == low))) or (
            high is not None and (v > high or (high_open and v == high))
        ):
            raise ParameterError(f"{where}: outside the population's limits; {allowed}")
    return float(a), float(b)


@dataclass(frozen=True)
class Population:
    """The test robots' distribution (issue 9): every parameter drawn independently, in this order.

    Attributes:
        mu: friction coefficient μ [-], uniform.
        mass: mass as a multiple of the nominal M [-], uniform (±30 %: 0.7 … 1.3; I is kept: the legs carry it).
        k: leg stiffness [N/m], log-uniform.
        motor_gain: motor constant as a multiple of eq 20's [-], uniform (±10 %).
        mismatch: speed mismatch ε of motor d [-], uniform (±1 %).
        tau_m: motor time constant [s], uniform (0 … 50 ms).
    """

    mu: tuple[float, float] = (0.15, 0.45)
    mass: tuple[float, float] = (0.7, 1.3)
    k: tuple[float, float] = (1e4, 1e5)
    motor_gain: tuple[float, float] = (0.9, 1.1)
    mismatch: tuple[float, float] = (-0.01, 0.01)
    tau_m: tuple[float, float] = (0.0, 0.05)

    LIMITS: ClassVar[dict[str, tuple[float, float | None, bool, bool]]] = {
        "mu": (0.0, 10.0, False, False),
        "mass": (0.0, 100.0, True, False),
        "k": (0.0, 1e9, True, False),
        "motor_gain": (0.0, 10.0, True, False),
        "mismatch": (-0.5, 0.5, True, True),
        "tau_m": (0.0, 10.0, False, False),
    }
    """Per field: (low, high, low open, high open) of the range a user may give."""

    @classmethod
    def from_options(cls, options: dict[str, Any]) -> Population:
        """The population of the options ``<field>_low``, ``<field>_high`` (missing: the defaults), checked."""
        given = {}
        defaults = cls()
        for name, (low, high, lo_open, hi_open) in cls.LIMITS.items():
            a = float(options.get(f"{name}_low", getattr(defaults, name)[0]))
            b = float(options.get(f"{name}_high", getattr(defaults, name)[1]))
            given[name] = check_range(name, a, b, low, high, lo_open, hi_open)
        return cls(**given)

    def check_stable(self, nominal: RobotParams, dt: float = PLANT_DT) -> None:
        """Refuse a population whose stiffest, lightest robot (``k_high``, ``mass_low``) is unstable at the
        plant step ``dt`` [s], before any robot runs; the message gives the largest ``k_high`` that is stable."""
        stiff = dataclasses.replace(nominal, k=self.k[1], M=nominal.M * self.mass[0])
        if dt > stiff.max_stable_dt:
            k_max = self.k[1] * (stiff.max_stable_dt / dt) ** 2  # the step limit goes as 1/sqrt(k)
            raise ParameterError(
                f"option k_high = {self.k[1]:g} N/m with mass_low = {self.mass[0]:g}: that robot is unstable at "
                f"the plant step dt = {dt:g} s (its limit {stiff.max_stable_dt:.3g} s); allowed: k_high <= "
                f"{k_max:.4g} N/m"
            )

    def options(self) -> dict[str, float]:
        """This population as ``<field>_low``, ``<field>_high`` options."""
        out = {}
        for f in dataclasses.fields(self):
            out[f"{f.name}_low"], out[f"{f.name}_high"] = getattr(self, f.name)
        return out

    def distributions(self) -> dict[str, Distribution]:
        """The sweep engine's distributions (:mod:`stickslip.runs.grid`), k log-uniform, the others uniform."""
        return {f.name: Distribution("loguniform" if f.name == "k" else "uniform", *getattr(self, f.name))
                for f in dataclasses.fields(self)}  # fmt: skip

    def draw(self, n: int, seed: int, nominal: RobotParams) -> list[RobotParams]:
        """``n`` robots from PCG64 seeded ``seed`` (:func:`~stickslip.runs.grid.draw_population`), around
        ``nominal`` (its mass scaled, its other fields kept)."""
        draws = draw_population(self.distributions(), n, seed)
        return [
            dataclasses.replace(
                nominal,
                mu=draws["mu"][i],
                M=nominal.M * draws["mass"][i],
                k=draws["k"][i],
                motor_gain=draws["motor_gain"][i],
                mismatch=draws["mismatch"][i],
                tau_m=draws["tau_m"][i],
            )
            for i in range(n)
        ]


def condition_robot(code: int, nominal: RobotParams, population: Population, n: int, seed: int) -> RobotParams:
    """The robot at the start of condition ``code``: test robot ``code`` of ``n`` drawn with ``seed``, or the
    nominal robot for the change conditions."""
    if code >= 0:
        if code >= n:
            raise ParameterError(f"option condition = {code}; allowed: 0 … {n - 1} (robots) or -1 … -4")
        return _population(population, n, seed, nominal)[code]
    if code not in CHANGES:
        raise ParameterError(f"option condition = {code}; allowed: 0 … {n - 1} (robots) or -1 … -4")
    return nominal


@functools.lru_cache(maxsize=8)
def _population(population: Population, n: int, seed: int, nominal: RobotParams) -> list[RobotParams]:
    return population.draw(n, seed, nominal)


def schedule(code: int, robot: RobotParams, n_samples: int) -> list[tuple[int, RobotParams]]:
    """The robot in force from each sample on, ``[(k_from, params), …]``, for condition ``code``."""
    if code == -2:
        return [(0, robot), (n_samples // 2, dataclasses.replace(robot, mu=MU_AFTER))]
    if code == -3:
        k0, k1 = n_samples // 4, 3 * n_samples // 4
        steps = [(0, robot)]
        for j in range(DRIFT_STEPS):
            mu = robot.mu + (MU_AFTER - robot.mu) * (j + 1) / DRIFT_STEPS
            steps.append((k0 + (k1 - k0) * j // DRIFT_STEPS, dataclasses.replace(robot, mu=mu)))
        return steps
    if code == -4:
        return [(0, robot), (n_samples // 2, dataclasses.replace(robot, M=PAYLOAD * robot.M))]
    return [(0, robot)]


def change_time(code: int, t_end: float = TEST_T_END) -> float | None:
    """When condition ``code``'s change starts [s] (None: no change)."""
    return {-2: t_end / 2, -3: t_end / 4, -4: t_end / 2}.get(code)


def settings_for(nominal_map: xr.Dataset, nominal: RobotParams, ts: float = TS) -> LoopSettings:
    """Loop settings of every benchmark run: the phase allocation from the *nominal* robot's map with the nominal
    τ̂ [s], motor-angle encoder, controller period ``ts`` [s]."""
    alloc = PhaseAllocator(phase_map=nominal_map, tau_model=nominal.tau_m)
    return LoopSettings(ts=ts, allocation=alloc, encoder=Encoder("angles"))


@dataclass(frozen=True)
class RunScore:
    """One scored run: translation IAE [m s] (whole run, and from the change on), max |e_t| [m], divergence,
    max |φ| [rad] and the final x [m]."""

    iae: float
    iae_after_change: float
    max_error: float
    diverged: bool
    fault: str = ""
    max_phi: float = float("nan")
    final_x: float = float("nan")


def _reference(t_end: float, ts: float) -> np.ndarray:
    t = np.arange(round(t_end / ts)) * ts
    lv = np.asarray(TEST_LEVELS)
    return np.ascontiguousarray(lv[np.minimum((t // (t_end / lv.size)).astype(int), lv.size - 1)], dtype=float)


def run_schedule(
    steps: list[tuple[int, RobotParams]],
    x_d: np.ndarray,
    phi_d: np.ndarray,
    pair: tuple[Any, Any],
    design: ControlDesign,
    settings: LoopSettings,
) -> tuple[ClosedLoopResult, str]:
    """A closed-loop run from rest whose robot follows ``steps`` (sample, robot); returns (log, fault or '')."""
    for _, p in steps:
        if settings.dt > p.max_stable_dt:
            raise ParameterError(f"robot k = {p.k:g} N/m, M = {p.M:g} kg is unstable at dt = {settings.dt:g} s")
    settings = design_settings(design, settings, pair)
    run = ClosedLoop.start(steps[0][1], x_d, phi_d, pair, make_identifiers(design), settings)
    bounds = [k for k, _ in steps[1:]] + [x_d.size]
    for (_, p), k_to in zip(steps, bounds, strict=True):
        packed = pack_params(p)
        run.blocks["plant"] = run.blocks["plant"]._replace(p_before=packed, p_after=packed)
        fault = run.run(k_to)
        if fault:
            signal, block = FAULTS[fault]
            return run.result(), f"non-finite {signal} from the {block} at t = {run.k * settings.ts:g} s"
    return run.result(), ""


def score(res: ClosedLoopResult, fault: str, t_change: float | None) -> RunScore:
    """:class:`RunScore` of a run; a run that faulted (NaN/inf) has diverged and its IAE is +inf (its partial log
    would understate it)."""
    if res.n <= 1 or fault:
        return RunScore(float("inf"), float("inf"), float("inf"), True, fault)
    m = loop_metrics(res)["translation"]
    after = loop_metrics(res, t_from=t_change)["translation"]["iae"] if t_change is not None else float("nan")
    max_err = float(np.max(np.abs(res["e_t"])))
    diverged = bool(fault) or not np.isfinite(max_err) or max_err > DIVERGENCE_ERROR
    return RunScore(float(m["iae"]), float(after), max_err, diverged, fault, float(np.max(np.abs(res["phi"]))),
                    float(res["x"][-1]))  # fmt: skip


def run_condition(
    code: int,
    robot: RobotParams,
    pair: tuple[Any, Any],
    design: ControlDesign,
    settings: LoopSettings,
    t_end: float = TEST_T_END,
) -> RunScore:
    """Condition ``code`` (robot ``robot`` at the start) on the held-out task with the controller ``pair``."""
    x_d = _reference(t_end, settings.ts)
    steps = schedule(code, robot, x_d.size)
    res, fault = run_schedule(steps, x_d, np.zeros_like(x_d), pair, design, settings)
    t_c = change_time(code, t_end)
    return score(res, fault, None if t_c is None else round(t_c / settings.ts) * settings.ts)


def condition_limits(code: int, robot: RobotParams, n_samples: int) -> RobotLimits:
    """The limits (:mod:`stickslip.robot.limits`) of condition ``code``'s robot from its own phase map; for a
    condition whose robot changes on the way, the widest over every robot of its :func:`schedule`."""
    return widest(*(robot_limits(cached_phase_map(p)) for _, p in schedule(code, robot, n_samples)))


def limit_score(code: int, robot: RobotParams, t_end: float = TEST_T_END, ts: float = TS
                ) -> tuple[float, RobotLimits]:  # fmt: skip
    """(limit IAE [m s], limits) of condition ``code``: the IAE of the robot's limit response to the held-out
    staircase (top forward and backward speeds towards the reference as it is now, from x = 0), on the same
    controller samples and by the same rule as a run's IAE (:func:`score`)."""
    x_d = _reference(t_end, ts)
    lim = condition_limits(code, robot, x_d.size)
    return limit_iae(x_d, np.arange(x_d.size) * ts, lim.forward, lim.backward, start=0.0), lim


def fixed_pair(gains: tuple[float, float, float], ts: float = TS) -> tuple[FixedPID, FixedPID]:
    """The fixed PIDs of a baseline: translation ``gains`` (Kp [V/m], Ki [V/(m s)], Kd [V s/m]); rotation the
    hand design :data:`HAND_R`."""
    return FixedPID(FixedPIDConfig(*gains, ts=ts)), FixedPID(FixedPIDConfig(*HAND_R, ts=ts))


def training_iae(gains: tuple[float, float, float], robot: RobotParams, scenario: str, settings: LoopSettings,
                 t_end: float | None = None) -> float:  # fmt: skip
    """Translation IAE [m s] of the fixed PID ``gains`` on training ``scenario`` and ``robot`` (inf if it
    diverged)."""
    sc = SCENARIOS[scenario]
    horizon = sc.t_end if t_end is None else t_end
    x_d, phi_d = references(sc, settings.ts, horizon)
    res, fault = run_schedule([(0, robot)], x_d, phi_d, fixed_pair(gains, settings.ts), default_design(),
                              settings)  # fmt: skip
    if fault or res.n <= 1:
        return float("inf")
    return float(loop_metrics(res)["translation"]["iae"])


def training_cost(
    gains: Sequence[float],
    robots: Sequence[RobotParams],
    evaluate: Callable[[Sequence[float], RobotParams, str], float],
    mapper: Callable[..., Iterable[float]] = map,
) -> float:
    """Mean over ``robots`` of the sum over :data:`TRAIN_SCENARIOS` of ``evaluate(gains, robot, scenario)``."""
    jobs = [(r, s) for r in robots for s in TRAIN_SCENARIOS]
    values = list(mapper(evaluate, [tuple(gains)] * len(jobs), [r for r, _ in jobs], [s for _, s in jobs]))
    return float(np.sum(values) / len(robots))


def tune_pid(
    robots: Sequence[RobotParams],
    evaluate: Callable[[Sequence[float], RobotParams, str], float],
    max_evals: int = 40,
    mapper: Callable[..., Iterable[float]] = map,
) -> TuningResult:
    """The translation PID minimising :func:`training_cost` over ``robots`` (Nelder–Mead, :func:`tune_gains`,
    from the hand design :data:`HAND_T`, ``max_evals`` cost evaluations)."""
    return tune_gains(lambda g: training_cost(g, robots, evaluate, mapper), HAND_T, max_evals=max_evals)


def neural_pair(design_name: str, seed: int, ts: float = TS) -> tuple[ControlDesign, tuple[Any, Any]]:
    """The named design (seeded) and fresh neural controllers of it."""
    design = design_named(design_name, seed=seed, ts=ts)
    return design, make_controllers(design, "neural")


def nominal_map(nominal: RobotParams) -> xr.Dataset:
    """The nominal robot's phase map (:func:`~stickslip.robot.maps.cached_phase_map`), the one every controller
    uses."""
    return cached_phase_map(nominal)
