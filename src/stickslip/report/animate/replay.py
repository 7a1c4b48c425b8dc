"""Re-play of a recorded closed-loop run at the plant step, for drawing what the log cannot hold.

A closed-loop log (:data:`stickslip.control.kernel.SIGNALS`) is kept at the controller period T_c (10 ms), but
the legs stick and slip within one motor period (about 40 ms at 3 V, many times per sample) and the eccentric
masses turn by radians per sample. The voltages V_e, V_d of every sample are in the log, and the plant is
deterministic, so the run is re-played open loop: the same compiled :func:`stickslip.robot.plant.step` at the same
Δt, from the same initial state (at rest, motor angles θ_e(0), θ_d(0) of the log), each sample's voltages held for
n_sub = T_c/Δt steps through eq 20 and the motors' lag as :func:`stickslip.control.kernel.plant_advance` does,
with the robot switched to ``params_after`` at the sample of a robustness run's change. The re-play then
reproduces the logged X, Y, φ (bit for bit with the same build; :attr:`Replay.max_deviation` reports it), and
gives at chosen instants (the frames of an animation) the plant state and, over the interval before each, the
fraction of steps each leg stuck, slipped or was lifted (N = 0).

A leg slips on a step when the friction law of plant.md §1.5 put its deflection on the friction cone,
k|s| = μ N (within a relative 1e-9, the rounding of the scaling), sticks when k|s| < μ N, and is lifted when
its normal force is 0 (§1.4).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from stickslip.common.validation import ParameterError
from stickslip.robot import plant
from stickslip.robot.actuator import motor_speed_scalar
from stickslip.robot.params import RobotParams

__all__ = [
    "FRAME_COLUMNS",
    "LEG_STATES",
    "RecordedRun",
    "Replay",
    "find_closed_loop_results",
    "load_run",
    "replay",
]

LEG_STATES = ("stick", "slip", "lifted")
"""The states of a leg, in the order of :attr:`Replay.leg_fractions`' last axis."""
FRAME_COLUMNS = ("X", "Y", "phi", "theta_e", "theta_d", "w_e", "w_d", "N_a", "N_b", "N_c")
"""Columns of :attr:`Replay.states`: the plant state at each instant [m, m, rad, rad, rad, rad/s, rad/s, N, N,
N]."""
_SLIP_TOL = 1e-9
_MU, _K = 7, 8  # indices of mu and k in plant.pack_params' vector
CONTROLLERS = ("neural", "fixed")


@njit(cache=True, inline="always")
def _classify(s, p, aux, states):  # type: ignore[no-untyped-def]
    """Each leg's state after a step into ``states`` (0 stick, 1 slip, 2 lifted), from the deflections in ``s``
    and the normal forces in ``aux`` that the step's friction update used."""
    k = p[_K]
    mu = p[_MU]
    for i in range(3):
        n = aux[i]
        if n <= 0.0:
            states[i] = 2
        else:
            r = math.sqrt(s[8 + 2 * i] ** 2 + s[9 + 2 * i] ** 2)
            states[i] = 1 if k * r >= mu * n * (1.0 - _SLIP_TOL) else 0


@njit(cache=True)
def _snapshot(s, aux, row):  # type: ignore[no-untyped-def]
    row[0] = s[0]
    row[1] = s[1]
    row[2] = s[2]
    row[3] = s[6]
    row[4] = s[7]
    row[5] = s[16]
    row[6] = s[17]
    row[7] = aux[0]
    row[8] = aux[1]
    row[9] = aux[2]


@njit(cache=True)
def _replay_kernel(s, p0, p1, k_change, volts, n_sub, dt, edges, samples, frames, counts):  # type: ignore[no-untyped-def]
    """Re-play ``volts`` ((n, 2) [V], zero-order hold for ``n_sub`` steps of ``dt`` each) from state ``s``.

    ``samples[k]`` gets (X, Y, φ) before sample k's advance (the logged row k). Frame f is the instant
    ``edges[f + 1]`` (plant steps from the start): ``frames[f]`` its state (:data:`FRAME_COLUMNS`) and
    ``counts[f, leg, state]`` the steps in (``edges[f]``, ``edges[f + 1]``] with the leg in each state (the
    state at the instant itself when that interval is empty).
    """
    aux = np.zeros(plant.N_AUX)
    plant.normal_forces(p0, 0.0, 0.0, 0.0, 0.0, aux)  # at rest, motors still (the closed loop's start)
    st = np.zeros(3, dtype=np.int64)
    _classify(s, p0, aux, st)
    n_frames = frames.shape[0]
    f = 0
    while f < n_frames and edges[f + 1] == 0:
        _snapshot(s, aux, frames[f])
        for i in range(3):
            counts[f, i, st[i]] += 1
        f += 1
    n = 0
    for k in range(volts.shape[0]):
        p = p0 if k < k_change else p1
        samples[k, 0] = s[0]
        samples[k, 1] = s[1]
        samples[k, 2] = s[2]
        if f >= n_frames:
            break
        w_e = motor_speed_scalar(volts[k, 0])
        w_d = motor_speed_scalar(volts[k, 1])
        lag = plant.lag_factor(p, dt)
        t_e, t_d = plant.motor_targets(p, w_e, w_d)
        plant.motors_follow(s, t_e, t_d, lag)
        for j in range(n_sub):
            if j > 0 and lag < 1.0:
                plant.motors_follow(s, t_e, t_d, lag)
            plant.step(s, p, s[16], s[17], dt, aux)
            n += 1
            if f < n_frames and n > edges[f]:
                _classify(s, p, aux, st)
                for i in range(3):
                    counts[f, i, st[i]] += 1
            while f < n_frames and n == edges[f + 1]:
                _snapshot(s, aux, frames[f])
                f += 1
    return f


@dataclass(frozen=True)
class RecordedRun:
    """What a closed-loop results folder says about one controller's run.

    Attributes:
        folder: the results folder; scenario: its scenario name; controller: ``neural`` or ``fixed``.
        signals: the logged signals (:data:`stickslip.control.kernel.SIGNALS`), one entry per controller sample.
        params: the robot at the start; params_after: after the change (robustness runs), else None.
        k_change: first sample run on ``params_after`` (len(t) + 1 without a change).
        ts: controller period T_c [s]; dt: plant step [s].
        path: vertices (n, 2) [m] of the path followed (guidance runs), else None.
        summary: the scenario's one-line description.
    """

    folder: Path
    scenario: str
    controller: str
    signals: dict[str, NDArray[np.float64]]
    params: RobotParams
    params_after: RobotParams | None
    k_change: int
    ts: float
    dt: float
    path: NDArray[np.float64] | None
    summary: str

    @property
    def n(self) -> int:
        """Controller samples logged."""
        return int(self.signals["t"].size)

    @property
    def n_sub(self) -> int:
        """Plant steps per controller sample."""
        return round(self.ts / self.dt)

    @property
    def t_end(self) -> float:
        """End of the last logged sample's hold [s]: the re-play can show instants up to here."""
        return self.n * self.ts


def _closed_loop_state(folder: Path) -> tuple[str, dict[str, Any] | None]:
    """("ok", manifest) when ``folder`` holds a complete closed-loop scenario, else (why not, manifest)."""
    from stickslip.runs.store import folder_state
    from stickslip.studies.scenarios import SCENARIOS

    st = folder_state(folder)
    if st.state == "empty":
        return "it has no run.json", None
    m = st.manifest
    if m is None:
        return st.reason, None
    if m.get("experiment") not in SCENARIOS:
        return f"it holds a {m.get('experiment')} run, which is not a closed-loop scenario", m
    if st.state != "complete":
        return f"its {m.get('experiment')} run is incomplete ({st.reason})", m
    return "ok", m


def find_closed_loop_results(folder: str | Path) -> list[Path]:
    """The complete closed-loop scenario folders directly inside ``folder`` (a ``run all`` folder), sorted."""
    folder = Path(folder)
    return [p.parent for p in sorted(folder.glob("*/run.json")) if _closed_loop_state(p.parent)[0] == "ok"]


REPLAY_SIGNALS = ("t", "x", "x_d", "phi", "phi_d", "X", "Y", "phi_raw", "theta_e", "theta_d", "V_e", "V_d")
"""The logged signals the re-play and the drawing read (a log without one of them is refused)."""


def load_run(folder: str | Path, controller: str = "neural") -> RecordedRun:
    """Read one controller's run from a complete closed-loop results folder (``stickslip run translate``,
    ``rotate``, ``goto``, ``robust-mass``, ...).

    Raises :class:`ParameterError` (one line: what the folder lacks and what it needs) for anything else.
    """
    import xarray as xr

    from stickslip.studies.scenarios import SCENARIOS

    folder = Path(folder)
    if controller not in CONTROLLERS:
        raise ParameterError(f"--controller {controller!r}; allowed: {', '.join(CONTROLLERS)}")
    needs = (
        "needs the folder of one closed-loop scenario (stickslip run translate --out DIR, or rotate, track-*, "
        "goto, square, circle, robust-*): run.json complete, scenario.json, neural.nc, fixed.nc"
    )
    if not folder.is_dir():
        raise ParameterError(f"animate: {folder} is not a folder; {needs}")
    why, manifest = _closed_loop_state(folder)
    if why != "ok":
        inside = find_closed_loop_results(folder)
        hint = ""
        if inside:
            listed = ", ".join(str(p) for p in inside[:3]) + (", ..." if len(inside) > 3 else "")
            hint = f" (closed-loop results inside it: {listed})"
        raise ParameterError(f"animate: {folder} holds no closed-loop result: {why}{hint}; {needs}")
    nc = folder / f"{controller}.nc"
    if not nc.is_file():
        other = " or ".join(c for c in CONTROLLERS if c != controller)
        raise ParameterError(
            f"animate: {folder} has no {controller}.nc (that controller's run logged nothing); allowed: "
            f"--controller {other}"
        )
    info = json.loads((folder / "scenario.json").read_text(encoding="utf-8"))
    try:
        with xr.open_dataset(nc, engine="scipy") as ds:
            signals = {"t": np.asarray(ds["t"].values, dtype=float)}
            signals.update({str(k): np.asarray(v.values, dtype=float) for k, v in ds.data_vars.items()})
            attrs = dict(ds.attrs)
    except (OSError, ValueError, KeyError, TypeError) as err:
        what = f"not a closed-loop log ({type(err).__name__})"
        raise ParameterError(f"animate: incomplete: {nc}: {what}; {needs}") from None
    names = RobotParams.field_names()
    missing = [s for s in REPLAY_SIGNALS if s not in signals] + [
        a for a in ("ts", "dt", *(f"param_{f}" for f in names)) if a not in attrs]  # fmt: skip
    if missing:
        raise ParameterError(f"animate: incomplete: {nc}: no {', '.join(missing)}; {needs}")
    params = RobotParams(**{f: float(attrs[f"param_{f}"]) for f in names})
    ts, dt = float(attrs["ts"]), float(attrs["dt"])
    n = signals["t"].size
    if n < 1:
        raise ParameterError(f"animate: {nc} holds no samples; {needs}")
    scenario = SCENARIOS[str(manifest["experiment"])]  # type: ignore[index]
    t_change = float(attrs.get("t_change", -1.0))
    params_after, k_change = None, n + 1
    if t_change >= 0.0 and scenario.change is not None:
        params_after = scenario.change(params)
        k_change = round(t_change / ts)
    path = None if info.get("path") is None else np.asarray(info["path"], dtype=float).reshape(-1, 2)
    return RecordedRun(folder, scenario.name, controller, signals, params, params_after, k_change, ts, dt, path,
                       scenario.summary)  # fmt: skip


@dataclass(frozen=True)
class Replay:
    """The re-played run at chosen instants.

    Attributes:
        times: the instants [s] (whole plant steps).
        states: (n, len(:data:`FRAME_COLUMNS`)) plant state at each instant.
        leg_fractions: (n, 3, 3) fraction of the steps in the interval before each instant (since the previous
            one; ``window`` before the first; the instant itself at t = 0) that legs a, b, c spent in each
            :data:`LEG_STATES`.
        window: length of the first interval [s] (the others: the spacing of ``times``).
        max_deviation: largest |re-played − logged| of X, Y [m] over the logged samples up to the last instant.
        max_deviation_phi: the same for φ [rad].
    """

    times: NDArray[np.float64]
    states: NDArray[np.float64]
    leg_fractions: NDArray[np.float64]
    window: float
    max_deviation: float
    max_deviation_phi: float

    def column(self, name: str) -> NDArray[np.float64]:
        """One column of :attr:`states` by name (:data:`FRAME_COLUMNS`)."""
        return self.states[:, FRAME_COLUMNS.index(name)]


def replay(run: RecordedRun, times: NDArray[np.float64] | list[float], window: float | None = None) -> Replay:
    """Re-play ``run`` and return its state at ``times`` [s] (ascending, within 0 … :attr:`RecordedRun.t_end`;
    rounded to whole plant steps) and the legs' states over the interval before each: since the previous
    instant, and ``window`` [s] (default: the smallest spacing of ``times``) before the first, clipped at 0."""
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size == 0 or np.any(np.diff(t) <= 0):
        raise ParameterError("replay times must be a non-empty ascending sequence")
    steps = np.rint(t / run.dt).astype(np.int64)
    n_total = run.n * run.n_sub
    if steps[0] < 0 or steps[-1] > n_total:
        raise ParameterError(f"replay times {t[0]:g} … {t[-1]:g} s; allowed: 0 … {run.t_end:g} s")
    if window is None:
        window = float(np.min(np.diff(t))) if t.size > 1 else run.ts
    w = max(1, round(window / run.dt))
    edges = np.empty(steps.size + 1, dtype=np.int64)
    edges[0] = max(0, int(steps[0]) - w)
    edges[1:] = steps
    if np.any(np.diff(steps) < 1):
        raise ParameterError(f"replay times closer than one plant step ({run.dt:g} s)")
    s = plant.initial_state((float(run.signals["theta_e"][0]), float(run.signals["theta_d"][0])))
    p0 = plant.pack_params(run.params)
    p1 = p0 if run.params_after is None else plant.pack_params(run.params_after)
    volts = np.ascontiguousarray(np.column_stack([run.signals["V_e"], run.signals["V_d"]]), dtype=float)
    samples = np.full((run.n, 3), np.nan)
    frames = np.full((steps.size, len(FRAME_COLUMNS)), np.nan)
    counts = np.zeros((steps.size, 3, 3), dtype=np.int64)
    done = _replay_kernel(s, p0, p1, int(run.k_change), volts, run.n_sub, run.dt, edges, samples, frames, counts)
    if done != steps.size:  # pragma: no cover - guarded by the range check above
        raise RuntimeError(f"re-play reached {done} of {steps.size} instants")
    upto = min(run.n, int(steps[-1]) // run.n_sub + 1)
    logged = np.column_stack([run.signals["X"], run.signals["Y"], run.signals["phi_raw"]])[:upto]
    dev = np.abs(samples[:upto] - logged)
    fractions = counts / counts.sum(axis=2, keepdims=True)
    return Replay(steps.astype(np.float64) * run.dt, frames, fractions, w * run.dt, float(np.max(dev[:, :2])),
                  float(np.max(dev[:, 2])))  # fmt: skip
