"""The robot as a Gymnasium environment: reach a goal pose (x_d, φ_d) with the two motor voltages.

The plant is the compiled one of :mod:`stickslip.robot.plant`, advanced one controller period per ``step`` by
:func:`stickslip.control.kernel.plant_advance`, the same code the closed loop runs (motors of eq 20 with their
lag and mismatch, measurement filter of :mod:`stickslip.control.measurement`); nothing of the physics is written
here.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numba import njit
from numpy.typing import NDArray

from stickslip.common.validation import MAX_T_END, ParameterError, check_real, shown
from stickslip.control.kernel import PlantBlock, plant_advance
from stickslip.control.measurement import (
    PHI,
    X_BODY,
    X_WORLD,
    Y_WORLD,
    Encoder,
    MeasurementFilter,
    filter_output,
)
from stickslip.control.sampling import TS
from stickslip.robot.actuator import motor_speed_scalar
from stickslip.robot.params import RobotParams
from stickslip.robot.plant import N_AUX, PLANT_DT, S_PHI, S_X, S_Y, initial_state, pack_params
from stickslip.robot.simulation import stability_error

__all__ = ["OBSERVATION", "OBSERVATION_UNITS", "StickSlipEnv"]

OBSERVATION: tuple[tuple[str, str, str], ...] = (
    ("x", "m", "x of eq 21 (X cos φ + Y sin φ), filtered over the last motor period"),
    ("phi", "rad", "yaw φ, filtered"),
    ("X", "m", "world X, filtered"),
    ("Y", "m", "world Y, filtered"),
    ("x_rate", "m/s", "estimate of dx/dt: change of the filtered x over the last period / T_c"),
    ("phi_rate", "rad/s", "estimate of dφ/dt, likewise"),
    ("omega_e", "rad/s", "speed of motor e (encoder)"),
    ("omega_d", "rad/s", "speed of motor d (encoder)"),
    ("cos_psi_equal", "1", "cos(θ_d − θ_e): the phase relation for equal spin (plant.md §1.7)"),
    ("sin_psi_equal", "1", "sin(θ_d − θ_e)"),
    ("cos_psi_opposite", "1", "cos(θ_d + θ_e): the phase relation for opposite spin"),
    ("sin_psi_opposite", "1", "sin(θ_d + θ_e)"),
    ("x_d", "m", "goal x"),
    ("phi_d", "rad", "goal yaw"),
)
"""The observation vector: (name, unit, meaning) by index."""
N_OBS = len(OBSERVATION)
OBSERVATION_UNITS = ("si", "task")
"""``observation=``: ``"si"``, the units of :data:`OBSERVATION`; ``"task"``, each entry over the task's scale
(positions over the goal range's largest |x_d|, angles over its largest |φ_d|, x_rate over :data:`TASK_SPEED`,
phi_rate over :data:`TASK_YAW_RATE`, motor speeds over Ω(3 V); cos/sin as they are), so that every entry of a
task's episode is of order one: what a learning algorithm's default network expects."""
TASK_SPEED = 0.01
"""Speed scale [m/s] of the ``task`` observation: about the fastest the robot drives at Table 1 (7 mm/s)."""
TASK_YAW_RATE = 0.2
"""Yaw-rate scale [rad/s] of the ``task`` observation: about the fastest it turns at Table 1 (0.15 rad/s)."""
_OMEGA_3V = motor_speed_scalar(3.0)


@njit(cache=True)
def _advance(plant, p, filt, enc, v_e, v_d, out):  # type: ignore[no-untyped-def]
    """One controller period at ``v_e``, ``v_d`` [V] (:func:`plant_advance`); the filtered x, φ, X, Y into
    ``out[0:4]``."""
    plant_advance(plant, p, filt, enc, v_e, v_d)
    out[0] = filter_output(filt, X_BODY)
    out[1] = filter_output(filt, PHI)
    out[2] = filter_output(filt, X_WORLD)
    out[3] = filter_output(filt, Y_WORLD)


def _pair(name: str, value: Any, what: str) -> tuple[object, object]:
    try:
        a, b = value
    except (TypeError, ValueError):
        raise ParameterError(f"StickSlipEnv {name} = {value!r}; allowed: a pair {what} of numbers") from None
    return a, b


def _range(name: str, value: object, low: float | None = None, high: float | None = None,
           within: str = "") -> tuple[float, float]:  # fmt: skip
    """A (low, high) pair of finite numbers with low <= high, each within [low, high] bounds if given (``within``:
    the argument those bounds come from, named in the message)."""
    a, b = _pair(name, value, "(low, high)")
    where = f" (within ±{within})" if within else ""
    lo = check_real(f"StickSlipEnv {name}[0]{where}", a, low=low, high=high)
    hi = check_real(f"StickSlipEnv {name}[1]{where}", b, low=low, high=high)
    if lo > hi:
        raise ParameterError(f"StickSlipEnv {name} = ({lo!r}, {hi!r}); allowed: low <= high")
    return lo, hi


def _action(action: Any) -> NDArray[np.float64]:
    """An action as 2 finite numbers clipped to [−1, 1]; anything else (another shape, text, booleans, NaN) is
    refused with :class:`ParameterError`."""
    allowed = "allowed: 2 finite numbers (shape (2,)), clipped to [-1, 1]"

    def text() -> str:  # written only for a refusal: the repr of an array costs more than the step's plant
        shown = " ".join(repr(action).split())  # one line, whatever the action's repr
        return shown if len(shown) <= 80 else shown[:77] + "..."

    try:
        raw = np.asarray(action)
    except (TypeError, ValueError):
        raise ParameterError(f"StickSlipEnv action = {text()}; {allowed}") from None
    if raw.dtype.kind not in "fiu" or raw.shape != (2,):
        what = f"dtype {raw.dtype}" if raw.dtype.kind not in "fiu" else f"shape {raw.shape}"
        raise ParameterError(f"StickSlipEnv action = {text()} ({what}); {allowed}")
    a = raw.astype(np.float64)
    if not (math.isfinite(a[0]) and math.isfinite(a[1])):
        raise ParameterError(f"StickSlipEnv action = {text()}; {allowed}")
    return np.minimum(np.maximum(a, -1.0), 1.0)


class StickSlipEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """Drive the stick-slip robot to a goal pose (x_d, φ_d) with its two motor voltages.

    Datasheet
    ---------
    **Plant.** The robot of plant.md §1 (:class:`~stickslip.robot.params.RobotParams`, Table 1 by default),
    integrated at ``dt`` (1e-5 s) by the compiled step of :mod:`stickslip.robot.plant`. One ``step`` is one
    controller period T_c = ``ts`` (default 10 ms = 1000 plant steps) with the voltages held (zero-order hold),
    through :func:`stickslip.control.kernel.plant_advance`: eq 20 maps each voltage to a commanded motor speed,
    the motors follow with ``tau_m``, ``mismatch`` and ``motor_gain`` of the robot, the measurement filter (a
    moving average over one motor period) sees every plant step.

    **Action** ``Box(-1, 1, (2,), float32)``: a = (a_e, a_d), the motor voltages as fractions of ``v_limit``:
    V_e = v_limit · a_e, V_d = v_limit · a_d [V] (v_limit = 3 V, the motors' limit). Actions outside [−1, 1]
    are clipped; a non-finite action raises ``ParameterError``. Translation is V_e = −V_d, rotation V_e = V_d
    (plant.md §1.6), but what the robot does depends as much on the motors' phase relation (observed, §1.7).

    **Observation** ``Box(low, high, (14,), float32)``; every entry is clipped into its bounds (a sensor
    range; ``info["clipped"]`` says when that happened):

    =====  ================  =======  ===========================================  =====================
    index  name              unit     meaning                                      bounds
    =====  ================  =======  ===========================================  =====================
    0      x                 m        x of eq 21, filtered over one motor period   ± ``pos_limit``
    1      phi               rad      yaw φ, filtered                              ± ``phi_limit``
    2      X                 m        world X, filtered                            ± ``pos_limit``
    3      Y                 m        world Y, filtered                            ± ``pos_limit``
    4      x_rate            m/s      (x̄(k) − x̄(k−1)) / T_c                        ± ``speed_limit``
    5      phi_rate          rad/s    (φ̄(k) − φ̄(k−1)) / T_c                        ± ``yaw_rate_limit``
    6      omega_e           rad/s    speed of motor e                             ± Ω(3 V) · motor_gain
    7      omega_d           rad/s    speed of motor d                             ± Ω(3 V) · gain · (1+ε⁺)
    8, 9   cos/sin ψ_equal   1        ψ = θ_d − θ_e, the relation of equal spin    [−1, 1]
    10,11  cos/sin ψ_opp.    1        ψ = θ_d + θ_e, the relation of opposite spin [−1, 1]
    12     x_d               m        goal x                                       ``goal_x``
    13     phi_d             rad      goal yaw                                     ``goal_phi``
    =====  ================  =======  ===========================================  =====================

    With ``observation="task"`` every entry is divided by the task's scale (:data:`OBSERVATION_UNITS`: x, X, Y
    and x_d over 20 mm, φ and φ_d over 0.1 rad at the default goal ranges, x_rate over 10 mm/s, phi_rate over
    0.2 rad/s, motor speeds over Ω(3 V)), and so are the bounds; :meth:`to_si` converts back.
    (Ω(3 V) = 154.76 rad/s; the motor bounds take the largest ``motor_gain`` and ``mismatch`` ε of the
    randomised range. Defaults: ``pos_limit`` 1 m, ``phi_limit`` 100 rad, ``speed_limit`` 1 m/s,
    ``yaw_rate_limit`` 100 rad/s — far beyond what the robot reaches at ±3 V: 7 mm/s, 0.15 rad/s at Table 1.)

    **Reward** per step, after the period: r = −√((e_x / x_scale)² + (e_φ / phi_scale)²) − effort_weight ·
    (a_e² + a_d²) / 2, with e_x = x_d − x̄, e_φ = φ_d − φ̄ (filtered). Defaults x_scale = 10 mm, phi_scale =
    0.1 rad, effort_weight = 0.01. Every reward is ≤ 0, so arriving sooner pays.

    **Episode end.** *Terminated* (success, ``info["is_success"]``) when |e_x| ≤ ``x_tol`` (0.5 mm), |e_φ| ≤
    ``phi_tol`` (0.02 rad), |x_rate| ≤ ``speed_tol`` (0.5 mm/s) and |phi_rate| ≤ ``yaw_rate_tol`` (0.01 rad/s):
    at the goal and at rest (the motors must stop or hold a relation that does not move it). *Truncated* after
    ``horizon`` [s] (default 30 s = 3000 steps at T_c = 10 ms). There is no other end.

    **Reset and seeding.** ``reset(seed=…)`` seeds ``self.np_random`` (Gymnasium's PCG64); from it, in this
    order: the randomised robot parameters (``randomize``, each uniform in its range, in sorted name order),
    the goal x_d ~ U(``goal_x``) and φ_d ~ U(``goal_phi``) (drawn again while the start already meets the
    tolerances, at most 100 times) and, with ``random_phases`` (default), the motor angles θ_e, θ_d ~ U[0, 2π).
    The robot starts at rest at the origin, heading 0, motors stopped. ``options``: ``{"goal": (x_d, φ_d)}``
    fixes the goal of this episode (not drawn), ``{"phases": (θ_e, θ_d)}`` the motor angles. The same seed and
    actions give the same rollout bit for bit (the plant is deterministic compiled code).

    **Domain randomisation.** ``randomize={"mu": (0.25, 0.45)}`` draws μ per episode; any
    :class:`RobotParams` field can be given (``"M"``, ``"k"``, ``"tau_m"``, …); every corner of the ranges is
    validated (and checked for the stability of ``dt``) when the environment is built.

    **Speed.** About 10 000 steps/s on one core at the defaults (1000 plant steps each): measured 10 300 –
    12 900 alone and 7 100 – 12 400 through ``gymnasium.make``, on a shared machine
    (``python benchmarks/bench_env.py``); the plant period itself (:func:`~stickslip.control.kernel.plant_advance`,
    filter included) is about 85 % of it. The first environment of a process pays the compile (or cache load).

    Bad constructor arguments raise :class:`~stickslip.common.validation.ParameterError` in one line that names the
    parameter, the value and what is allowed.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 25}  # noqa: RUF012 - Gymnasium's

    def __init__(
        self,
        params: RobotParams | None = None,
        *,
        ts: float = TS,
        dt: float = PLANT_DT,
        horizon: float = 30.0,
        v_limit: float = 3.0,
        goal_x: tuple[float, float] = (-0.02, 0.02),
        goal_phi: tuple[float, float] = (-0.1, 0.1),
        x_tol: float = 5e-4,
        phi_tol: float = 0.02,
        speed_tol: float = 5e-4,
        yaw_rate_tol: float = 0.01,
        x_scale: float = 0.01,
        phi_scale: float = 0.1,
        effort_weight: float = 0.01,
        randomize: Mapping[str, tuple[float, float]] | None = None,
        random_phases: bool = True,
        filter: MeasurementFilter | None = None,
        pos_limit: float = 1.0,
        phi_limit: float = 100.0,
        speed_limit: float = 1.0,
        yaw_rate_limit: float = 100.0,
        render_mode: str | None = None,
        observation: str = "si",
    ) -> None:
        params = RobotParams() if params is None else params
        if not isinstance(params, RobotParams):
            raise ParameterError(f"StickSlipEnv params must be a RobotParams, got {type(params).__name__}")
        if not (render_mode is None or (isinstance(render_mode, str) and render_mode == "rgb_array")):
            raise ParameterError(
                f"StickSlipEnv render_mode = {shown(render_mode)}; allowed: None or 'rgb_array' (render() frames)"
            )
        self.dt = check_real("StickSlipEnv dt", dt, low=0.0, low_open=True)
        self.ts = check_real("StickSlipEnv ts", ts, low=dt, high=MAX_T_END)
        ratio = ts / dt
        if not math.isclose(ratio, round(ratio), rel_tol=1e-9):
            raise ParameterError(f"StickSlipEnv ts = {ts!r}; allowed: a whole multiple of dt = {dt!r}")
        self.n_sub = round(ratio)
        self.horizon = check_real("StickSlipEnv horizon", horizon, low=ts, high=MAX_T_END)
        self.max_steps = round(self.horizon / self.ts)
        self.v_limit = check_real("StickSlipEnv v_limit", v_limit, low=0.0, low_open=True, high=3.0)
        tol = {}
        for name, value in (("x_tol", x_tol), ("phi_tol", phi_tol), ("speed_tol", speed_tol),
                            ("yaw_rate_tol", yaw_rate_tol), ("x_scale", x_scale), ("phi_scale", phi_scale),
                            ("pos_limit", pos_limit), ("phi_limit", phi_limit), ("speed_limit", speed_limit),
                            ("yaw_rate_limit", yaw_rate_limit)):  # fmt: skip
            # the observation space is float32: its bounds must fit (3.4e38)
            tol[name] = check_real(f"StickSlipEnv {name}", value, low=0.0, low_open=True, high=1e30)
        p_lim, f_lim = tol["pos_limit"], tol["phi_limit"]
        self.goal_x = _range("goal_x", goal_x, low=-p_lim, high=p_lim, within="pos_limit")
        self.goal_phi = _range("goal_phi", goal_phi, low=-f_lim, high=f_lim, within="phi_limit")
        self.x_tol, self.phi_tol = tol["x_tol"], tol["phi_tol"]
        self.speed_tol, self.yaw_rate_tol = tol["speed_tol"], tol["yaw_rate_tol"]
        self.x_scale, self.phi_scale = tol["x_scale"], tol["phi_scale"]
        self.effort_weight = check_real("StickSlipEnv effort_weight", effort_weight, low=0.0)
        if not isinstance(random_phases, bool):
            raise ParameterError(f"StickSlipEnv random_phases = {random_phases!r}; allowed: True or False")
        self.random_phases = random_phases
        self.filter = MeasurementFilter() if filter is None else filter
        if not isinstance(self.filter, MeasurementFilter):
            raise ParameterError(f"StickSlipEnv filter = {filter!r}; allowed: a stickslip MeasurementFilter")
        self.params = params
        self.randomize = self._check_randomize(params, randomize)

        corners = self._corners()
        gain = max(c.motor_gain for c in corners)
        eps = max(max(c.mismatch for c in corners), 0.0)
        w_e, w_d = _OMEGA_3V * gain, _OMEGA_3V * gain * (1.0 + eps)
        high = np.array([p_lim, f_lim, p_lim, p_lim, tol["speed_limit"], tol["yaw_rate_limit"], w_e, w_d,
                         1, 1, 1, 1, self.goal_x[1], self.goal_phi[1]], dtype=np.float64)  # fmt: skip
        low = -high
        low[12], low[13] = self.goal_x[0], self.goal_phi[0]
        self._low, self._high = low, high
        if observation not in OBSERVATION_UNITS:
            raise ParameterError(f"StickSlipEnv observation = {shown(observation)}; allowed: 'si' (SI units) or "
                                 "'task' (each entry over the task's own scale)")  # fmt: skip
        self.observation = observation
        g_x = max(abs(self.goal_x[0]), abs(self.goal_x[1]), self.x_tol)
        g_p = max(abs(self.goal_phi[0]), abs(self.goal_phi[1]), self.phi_tol)
        task = np.array(
            [g_x, g_p, g_x, g_x, TASK_SPEED, TASK_YAW_RATE, _OMEGA_3V, _OMEGA_3V, 1, 1, 1, 1, g_x, g_p]
        )
        self.obs_scale = task if observation == "task" else np.ones(N_OBS)
        low, high = low / self.obs_scale, high / self.obs_scale
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.render_mode = render_mode

        self._episode_params = params
        self._goal = (0.0, 0.0)
        self._k = 0
        self._meas = np.zeros(4)
        self._prev = np.zeros(4)
        self._plant: PlantBlock | None = None

    # -- construction helpers -----------------------------------------------------------------------------------
    def _check_randomize(
        self, params: RobotParams, randomize: Mapping[str, tuple[float, float]] | None
    ) -> dict[str, tuple[float, float]]:
        if randomize is None:
            return {}
        if not isinstance(randomize, Mapping):
            raise ParameterError(
                f"StickSlipEnv randomize = {randomize!r}; allowed: a dict {{RobotParams field: (low, high)}}"
            )
        names = RobotParams.field_names()
        out: dict[str, tuple[float, float]] = {}
        for name in sorted(randomize):
            if name not in names:
                raise ParameterError(
                    f"StickSlipEnv randomize: unknown RobotParams field {name!r}; allowed: {', '.join(names)}"
                )
            out[name] = _range(f"randomize[{name!r}]", randomize[name])
        return out

    def _corners(self) -> list[RobotParams]:
        """The robots at every corner of the randomised ranges (each validated, and checked stable at dt)."""
        corners = [self.params]
        for name, (lo, hi) in self.randomize.items():
            new = []
            for c in corners:
                for v in (lo, hi):
                    try:
                        new.append(c.replace(**{name: v}))
                    except ParameterError as err:
                        msg = f"StickSlipEnv randomize[{name!r}] = ({lo!r}, {hi!r}): {err}"
                        raise ParameterError(msg) from None
            corners = new
        for c in corners:
            unstable = stability_error(c, self.dt, tuple(self.randomize))
            if unstable:
                where = "randomize corner" if self.randomize else "params"
                raise ParameterError(f"StickSlipEnv {where}: {unstable}")
        return corners

    # -- Gymnasium API ------------------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode (see the class datasheet for what is drawn, and in which order)."""
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        unknown = sorted(set(options) - {"goal", "phases"})
        if unknown:
            raise ParameterError(f"StickSlipEnv.reset options {unknown}; allowed: 'goal', 'phases'")
        rng = self.np_random
        changes = {name: float(rng.uniform(lo, hi)) for name, (lo, hi) in self.randomize.items()}
        self._episode_params = self.params.replace(**changes) if changes else self.params
        if "goal" in options:
            gx, gp = _pair("reset option goal", options["goal"], "(x_d, phi_d)")
            self._goal = (check_real("StickSlipEnv.reset goal x_d", gx, low=self.goal_x[0], high=self.goal_x[1]),
                          check_real("StickSlipEnv.reset goal phi_d", gp, low=self.goal_phi[0],
                                     high=self.goal_phi[1]))  # fmt: skip
        else:
            for _ in range(100):
                self._goal = (float(rng.uniform(*self.goal_x)), float(rng.uniform(*self.goal_phi)))
                if abs(self._goal[0]) > self.x_tol or abs(self._goal[1]) > self.phi_tol:
                    break
        if "phases" in options:
            pe, pd = _pair("reset option phases", options["phases"], "(theta_e, theta_d)")
            phases = (check_real("reset option phases[0]", pe), check_real("reset option phases[1]", pd))
        elif self.random_phases:
            phases = (float(rng.uniform(0.0, 2.0 * math.pi)), float(rng.uniform(0.0, 2.0 * math.pi)))
        else:
            phases = (0.0, 0.0)

        s = initial_state(phases)
        p = pack_params(self._episode_params)
        self._p = p
        self._plant = PlantBlock(s, p, p, 1 << 62, self.dt, self.n_sub, np.zeros(N_AUX))
        self._filt = self.filter.block(self.dt)
        self._enc = Encoder("angles").block(s)
        self._k = 0
        self._meas = np.array([0.0, s[2], s[0], s[1]])  # at rest at the origin: the filter has no sample yet
        self._prev = self._meas.copy()
        self._last_action = np.zeros(2)
        self._ended = False
        obs, clipped = self._observation()
        info = self._info(clipped)
        info["params"] = dict(changes)
        info["phases"] = phases
        return obs, info

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Hold the voltages ``v_limit · clip(action, −1, 1)`` for one controller period."""
        if self._plant is None:
            raise RuntimeError("StickSlipEnv.step before reset(); call reset() first")
        a = _action(action)
        if self._ended:
            warnings.warn("StickSlipEnv.step after the episode ended (terminated or truncated); call reset() to "
                          "start a new one", UserWarning, stacklevel=2)  # fmt: skip
        self._last_action = a
        self._prev = self._meas.copy()
        _advance(self._plant, self._p, self._filt, self._enc, float(a[0] * self.v_limit),
                 float(a[1] * self.v_limit), self._meas)  # fmt: skip
        self._k += 1
        e_x, e_phi = self._errors()
        distance = math.hypot(e_x / self.x_scale, e_phi / self.phi_scale)
        reward = -distance - self.effort_weight * 0.5 * float(a[0] * a[0] + a[1] * a[1])
        rate_x, rate_phi = self._rates()
        terminated = bool(abs(e_x) <= self.x_tol and abs(e_phi) <= self.phi_tol and abs(rate_x) <= self.speed_tol
                          and abs(rate_phi) <= self.yaw_rate_tol)  # fmt: skip
        truncated = bool(self._k >= self.max_steps and not terminated)
        self._ended = self._ended or terminated or truncated
        obs, clipped = self._observation()
        info = self._info(clipped)
        info["is_success"] = terminated
        return obs, float(reward), terminated, truncated, info

    # -- observation ------------------------------------------------------------------------------------------
    def _errors(self) -> tuple[float, float]:
        return self._goal[0] - float(self._meas[0]), self._goal[1] - float(self._meas[1])

    def _rates(self) -> tuple[float, float]:
        if self._k == 0:
            return 0.0, 0.0
        return (float(self._meas[0] - self._prev[0]) / self.ts, float(self._meas[1] - self._prev[1]) / self.ts)

    def _observation(self) -> tuple[NDArray[np.float32], bool]:
        assert self._plant is not None
        s = self._plant.s
        rate_x, rate_phi = self._rates()
        th_e, th_d = float(s[6]), float(s[7])
        raw = np.array([
            self._meas[0], self._meas[1], self._meas[2], self._meas[3], rate_x, rate_phi, s[16], s[17],
            math.cos(th_d - th_e), math.sin(th_d - th_e), math.cos(th_d + th_e), math.sin(th_d + th_e),
            self._goal[0], self._goal[1],
        ], dtype=np.float64)  # fmt: skip
        obs = np.clip(raw, self._low, self._high)
        return (obs / self.obs_scale).astype(np.float32), bool(np.any(obs != raw))

    def to_si(self, obs: Any) -> NDArray[np.float64]:
        """An observation of this environment in SI units (the :data:`OBSERVATION` table's), whichever
        ``observation`` it was built with."""
        return np.asarray(obs, dtype=np.float64) * self.obs_scale

    def _info(self, clipped: bool) -> dict[str, Any]:
        e_x, e_phi = self._errors()
        return {
            "t": self._k * self.ts,
            "e_x": e_x,
            "e_phi": e_phi,
            "distance": math.hypot(e_x / self.x_scale, e_phi / self.phi_scale),
            "V_e": float(self._last_action[0] * self.v_limit),
            "V_d": float(self._last_action[1] * self.v_limit),
            "clipped": clipped,
            "is_success": False,
        }

    def render(self) -> NDArray[np.uint8] | None:
        """With ``render_mode="rgb_array"``: the robot from above, its goal and the time, as an RGB array
        (:func:`stickslip.envs.render.frame`, 240 × 320 px); otherwise None."""
        if self.render_mode != "rgb_array":
            return None
        if self._plant is None:
            raise RuntimeError("StickSlipEnv.render before reset(); call reset() first")
        from stickslip.envs.render import frame

        s = self._plant.s
        t = self._k * self.ts
        return frame(float(s[S_X]), float(s[S_Y]), float(s[S_PHI]), *self._goal, t, self._episode_params.l)

    @property
    def episode_params(self) -> RobotParams:
        """The robot of the current episode (after randomisation)."""
        return self._episode_params

    @property
    def goal(self) -> tuple[float, float]:
        """The goal (x_d [m], φ_d [rad]) of the current episode."""
        return self._goal

    @property
    def state(self) -> NDArray[np.float64]:
        """A copy of the plant's full state vector (:mod:`stickslip.robot.plant` datasheet)."""
        if self._plant is None:
            raise RuntimeError("StickSlipEnv.state before reset(); call reset() first")
        return self._plant.s.copy()
