"""Allocation: from the two loops' outputs (u_t, u_r) to the two motor voltages (V_e, V_d).

Three allocations, each an options object with a ``block`` for the compiled loop:

- :class:`Mixer` — plant.md §1.6, V_e = sat₃(u_t + u_r), V_d = sat₃(−u_t + u_r), optionally followed by a
  dead-zone inverse that maps |V| ∈ (0, 3] onto (V_min, 3] (V_min ≈ 2.05 V, where the translation speed
  changes sign, plant.md T7). It ignores the motors' phase relation, which it leaves where it is.
- :class:`Primitives` — switching between a few constant voltage pairs read off the motion map (stop,
  ±translation, ±yaw), the one nearest to what the loops ask for in normalised rate space, held ``dwell``
  samples. Also blind to the phase relation: it can park the relation in the dead band (plant.md §1.7).
- :class:`PhaseAllocator` (the default) — the loops ask for a forward speed and a yaw rate (u_t/u_limit and
  u_r/u_limit as fractions of the robot's reach); from the phase map of the robot (:func:`stickslip.robot.maps.
  phase_map`) it picks the spin directions, the voltage and the phase relation ψ whose steady rates are
  nearest to that demand, and steers ψ there with a short, computed speed difference between the motors.

Steering (phase allocator). With spin signs (s_e, s_d) and s = s_e s_d the relation ψ = θ_d − s θ_e moves at
ψ̇ = ω_d − s ω_e (:mod:`stickslip.robot.maps`). Motor magnitudes |ω_e| = Ω* − s_d u/2, |ω_d| = Ω* + s_d u/2 give
ψ̇ = u for the map's speed Ω*. Motors with a first-order lag τ, commanded a rate difference u for one period
T_c and none after, end with the relation ψ + u T_c + ψ̇₀ τ (ψ̇₀ the rate now): so the allocator commands
u = wrap(ψ* − ψ − ψ̇₀ τ̂) / T_c, clipped to ±``max_speed_difference``, which reaches ψ* in one period when it can
(τ̂ is the allocator's model of the lag, the robot's ``tau_m`` by default). The relation and rates come from the
encoder (:mod:`stickslip.control.measurement`), so a mismatch ε of the motors, which drifts the relation at ε Ω*,
is corrected at every sample. A demand below ``stop_fraction`` of the reach on both loops switches the motors off
(the relation then stays as it is).
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from numba import njit
from numpy.typing import NDArray

from stickslip.common.validation import ParameterError, check_int, check_real
from stickslip.control.exploration import explore, probe_room_ok
from stickslip.control.map_learning import (
    MEM_SLOTS,
    N_PACKED,
    MapLearning,
    init_memory,
    learn_map,
    model_arrays,
    speed_scale,
)
from stickslip.control.motor_id import motor_lag, motor_memory, motor_observe
from stickslip.control.primitives import Primitive, primitives
from stickslip.robot.actuator import OMEGA_MAX, motor_speed_scalar, voltage_for_speed_scalar
from stickslip.robot.maps import PHASE_MAP_VOLTAGES, SPINS, cached_phase_map
from stickslip.robot.params import RobotParams

__all__ = [
    "ALLOCATIONS",
    "AllocationBlock",
    "Mixer",
    "PhaseAllocator",
    "Primitives",
    "allocate",
    "deadzone_inverse",
    "make_allocation",
    "mix",
    "saturate",
]

MIXER, PRIMITIVES, PHASE = 0, 1, 2
_TWO_PI = 2.0 * math.pi

AllocationBlock = namedtuple(
    "AllocationBlock",
    "kind v_limit v_min prims dwell table cfg mem table0 stats fam basis coef cov work mirror motor",
)
"""One record for every allocation (the compiled loop takes one type): ``kind`` (0 mixer, 1 primitives, 2 phase),
``v_limit`` [V], ``v_min`` dead-zone inverse [V], ``prims`` (n, 4) primitive table, ``dwell``, ``table`` (m, 8)
phase entries [s_e, s_d, Ω*, |V|, ψ, forward/F, yaw/R, lateral/F], ``cfg`` (:data:`N_CFG`) phase settings [max
speed difference, τ̂, stop, floor, move weight, switch weight, lateral weight, top speed, spin dwell, dwell
weight, hold margin, lateral demand weight, F over the largest lateral speed, then map learning's 12
(:meth:`~stickslip.control.map_learning.MapLearning.packed`), F, R] and ``mem`` [chosen entry or primitive,
samples held, spin e, spin d, target ψ, commanded ψ̇, time in this spin, samples the entry in use had been held
before this one, then map learning's segment: on, its entry, its periods, pose X, Y, φ at its start, and its speed
scale ρ]; map learning (:mod:`stickslip.control.map_learning`): ``table0`` the map's own rates (the table as
built), ``stats`` (m, 3) per entry [samples learned, forward, yaw] and ``fam`` (4, 4) per spin family the
forgotten sums [Σ f f₀, Σ f₀², Σ r r₀, Σ r₀²]; the map model's ``basis`` (m, N_BASIS − 1) regressors per entry,
``coef`` (4, 2, N_BASIS) and ``cov`` (4, 2, N_BASIS, N_BASIS) its coefficients and their covariance per spin
family and rate (forward, yaw), ``work`` (2, N_BASIS) scratch, ``mirror`` (m, 3) each entry's mirror and the signs
of its rates (:func:`~stickslip.control.map_learning.mirror_table`); ``motor`` the motors' identification
(:mod:`stickslip.control.motor_id`)."""
_ENTRY, _HELD, _SE, _SD, _PSI_T, _RATE, _SPIN_T, _RUN = range(8)
N_MEM = MEM_SLOTS
N_CFG = 13 + N_PACKED + 4
_C_OFF, _C_MOTORS = 13 + N_PACKED + 2, 13 + N_PACKED + 3
"""Length of the phase cfg: 13 choice/steering settings, those of map learning, the reach F [m/s] and R [rad/s],
then whether motors off is a candidate of the choice (1) or only below the stop fraction (0)."""


@njit(cache=True)
def saturate(v, lim):  # type: ignore[no-untyped-def]
    """``v`` clipped to [−lim, lim]."""
    return lim if v > lim else (-lim if v < -lim else v)


@njit(cache=True)
def deadzone_inverse(v, lim, v_min):  # type: ignore[no-untyped-def]
    """Map |v| ∈ (0, lim] onto (v_min, lim], skipping the motors' dead and reversing band; 0 stays 0."""
    if v_min <= 0.0 or v == 0.0:
        return v
    a = v_min + (lim - v_min) * abs(v) / lim
    return a if v > 0.0 else -a


@njit(cache=True)
def mix(u_t, u_r, lim, v_min):  # type: ignore[no-untyped-def]
    """The mixer: (V_e, V_d) = (sat(u_t + u_r), sat(−u_t + u_r)), each through the dead-zone inverse."""
    return (
        deadzone_inverse(saturate(u_t + u_r, lim), lim, v_min),
        deadzone_inverse(saturate(-u_t + u_r, lim), lim, v_min),
    )


@njit(cache=True)
def choose_primitive(prims, want_f, want_r):  # type: ignore[no-untyped-def]
    """Index of the primitive nearest to the normalised demand (want_f, want_r) in rate space."""
    best = 1e300
    pick = 0
    for i in range(prims.shape[0]):
        df = prims[i, 2] - want_f
        dr = prims[i, 3] - want_r
        cost = df * df + dr * dr
        if cost < best:
            best = cost
            pick = i
    return pick


@njit(cache=True)
def wrap(a):  # type: ignore[no-untyped-def]
    """``a`` [rad] wrapped into (−π, π]."""
    a = (a + math.pi) % _TWO_PI  # in [0, 2π)
    if a == 0.0:
        a = _TWO_PI
    return a - math.pi


@njit(cache=True)
def phase_choose(a, want_f, want_r, want_l, th_e, th_d):  # type: ignore[no-untyped-def]
    """Index of the phase-map entry nearest to the normalised demand, with the costs of steering and of
    switching spin (higher within the spin dwell after a switch, falling linearly to the switch weight); −1 when
    the demand is below the stop fraction on both loops."""
    cfg = a.cfg
    if abs(want_f) < cfg[2] and abs(want_r) < cfg[2]:
        return -1
    best = 1e300
    pick = -1
    switch = cfg[5]
    if a.mem[_SE] != 0.0 and a.mem[_SPIN_T] < cfg[8]:
        switch += cfg[9] * (1.0 - a.mem[_SPIN_T] / cfg[8])
    psi_equal = (th_d - th_e) % _TWO_PI  # the relation now, for equal and for opposite spin
    psi_opposite = (th_d + th_e) % _TWO_PI
    if cfg[_C_OFF] > 0.0:  # motors off is a candidate too: no motion, and no steering or spin to pay for
        best = want_f * want_f + want_r * want_r
        if not math.isnan(want_l):
            best += cfg[11] * want_l * want_l
        if int(a.mem[_ENTRY]) == -1:
            best -= cfg[10]
    for i in range(a.table.shape[0]):  # the table holds only entries above the floor
        row = a.table[i]
        other_spin = row[0] != a.mem[_SE] or row[1] != a.mem[_SD]
        d = row[4] - (psi_equal if row[0] == row[1] else psi_opposite)  # in (−2π, 2π): wrap by hand
        if d > math.pi:
            d -= _TWO_PI
        elif d <= -math.pi:
            d += _TWO_PI
        d /= math.pi
        df = row[5] - want_f
        dr = row[6] - want_r
        if math.isnan(want_l):
            cost = df * df + dr * dr + cfg[6] * row[7] * row[7] + cfg[4] * d * d
        else:  # a lateral demand too (guidance): the lateral speed as a fraction of the map's largest
            dl = row[7] * cfg[12] - want_l
            cost = df * df + dr * dr + cfg[11] * dl * dl + cfg[4] * d * d
        if other_spin:
            cost += switch
        if i == int(a.mem[_ENTRY]):
            cost -= cfg[10]  # hysteresis: keep the entry in use unless another is better by the margin
        if cost < best:
            best = cost
            pick = i
    return pick


@njit(cache=True)
def phase_steer(a, i, th_e, th_d, w_e, w_d, ts):  # type: ignore[no-untyped-def]
    """Voltages that hold entry ``i``'s speed and steer the relation to its ψ* (module docstring)."""
    cfg = a.cfg
    row = a.table[i]
    se = row[0]
    sd = row[1]
    s = se * sd
    rate_now = w_d - s * w_e
    tau = motor_lag(a.motor) if cfg[_C_MOTORS] > 0.0 else cfg[1]  # identified, or the model's τ̂
    delta = wrap(row[4] - (th_d - s * th_e) - rate_now * tau)
    u = saturate(delta / ts, cfg[0])
    m_e = row[2] - sd * 0.5 * u
    m_d = row[2] + sd * 0.5 * u
    hi = max(m_e, m_d)
    if hi > cfg[7]:
        m_e -= hi - cfg[7]
        m_d -= hi - cfg[7]
    lo = min(m_e, m_d)
    if lo < 0.0:
        m_e -= lo
        m_d -= lo
    if se != a.mem[_SE] or sd != a.mem[_SD]:
        a.mem[_SPIN_T] = 0.0
    a.mem[_SE] = se
    a.mem[_SD] = sd
    a.mem[_PSI_T] = row[4]
    a.mem[_RATE] = u
    return se * voltage_for_speed_scalar(m_e), sd * voltage_for_speed_scalar(m_d)


@njit(cache=True)
def allocate(a, u_t, u_r, lim_t, lim_r, enc, ts, want_l=math.nan, distance=0.0):  # type: ignore[no-untyped-def]
    """(V_e, V_d) [V] for loop outputs ``u_t``, ``u_r`` (limits ``lim_*``), encoder ``enc``, period ``ts`` [s];
    ``want_l``: a lateral-speed demand as a fraction of the map's reach (phase allocation; NaN: none);
    ``distance``: |translation error| [m], which map learning's probes need room in (0: none)."""
    if a.kind == MIXER:
        return mix(u_t, u_r, a.v_limit, a.v_min)
    want_f = u_t / lim_t
    want_r = u_r / lim_r
    if a.kind == PRIMITIVES:
        if a.mem[_HELD] <= 0.0:
            a.mem[_ENTRY] = choose_primitive(a.prims, want_f, want_r)
            a.mem[_HELD] = a.dwell
        a.mem[_HELD] -= 1.0
        k = int(a.mem[_ENTRY])
        return a.prims[k, 0], a.prims[k, 1]
    want_f *= speed_scale(a)
    th_e = enc.mem[0]
    th_d = enc.mem[1]
    a.mem[_SPIN_T] += ts
    room = abs(u_t) >= 0.999 * lim_t and probe_room_ok(a, distance)
    i = explore(a, want_f, room, ts)  # a probe of the map (map learning), or the choice
    if i < 0:
        i = phase_choose(a, want_f, want_r, want_l, th_e, th_d)
    if a.cfg[13] > 0.0:
        learn_map(a, enc, ts, i)
    a.mem[_RUN] = a.mem[_RUN] + 1.0 if i == int(a.mem[_ENTRY]) else 0.0
    a.mem[_ENTRY] = i
    if i < 0:
        a.mem[_RATE] = 0.0
        v_e, v_d = 0.0, 0.0
    else:
        v_e, v_d = phase_steer(a, i, th_e, th_d, enc.mem[2], enc.mem[3], ts)
    if a.cfg[_C_MOTORS] > 0.0:
        motor_observe(a.motor, enc.mem[2], enc.mem[3], motor_speed_scalar(v_e), motor_speed_scalar(v_d), ts)
    return v_e, v_d


@njit(cache=True)
def allocation_entry(a):  # type: ignore[no-untyped-def]
    """The primitive or phase-map entry in use (−1: motors off, or the mixer)."""
    return a.mem[_ENTRY] if a.kind != MIXER else -1.0


def _block(kind: int, v_limit: float, *, v_min: float = 0.0, prims: NDArray[np.float64] | None = None,
           dwell: int = 1, table: NDArray[np.float64] | None = None, cfg: NDArray[np.float64] | None = None,
           prior_sd: NDArray[np.float64] | None = None) -> AllocationBlock:  # fmt: skip
    mem = np.zeros(N_MEM)
    mem[_ENTRY] = -1.0
    init_memory(mem)  # map learning's slots: its speed scale ρ = 1, no probe (stickslip.control.map_learning)
    table = np.zeros((1, 8)) if table is None else table
    return AllocationBlock(
        kind, float(v_limit), float(v_min), np.zeros((1, 4)) if prims is None else prims, int(dwell),
        table, np.zeros(N_CFG) if cfg is None else cfg, mem, table.copy(), np.zeros((table.shape[0], 3)),
        np.zeros((4, 4)), *model_arrays(table, prior_sd), motor_memory(),
    )  # fmt: skip


@dataclass(frozen=True)
class Mixer:
    """The mixer of plant.md §1.6 (module docstring).

    Attributes:
        deadzone_inverse: V_min [V] of the dead-zone inverse (|V| ∈ (0, 3] → (V_min, 3]); 0 = off.
    """

    deadzone_inverse: float = 0.0
    name = "mixer"

    def __post_init__(self) -> None:
        check_real("Mixer.deadzone_inverse", self.deadzone_inverse, low=0.0, high=3.0, high_open=True)

    def block(self, params: RobotParams, v_limit: float) -> AllocationBlock:
        """The compiled-loop record."""
        if self.deadzone_inverse >= v_limit:
            raise ParameterError(
                f"Mixer.deadzone_inverse = {self.deadzone_inverse!r}; allowed: >= 0 and < v_limit = {v_limit!r}"
            )
        return _block(MIXER, v_limit, v_min=self.deadzone_inverse)


@dataclass(frozen=True)
class Primitives:
    """Switching between motion primitives (module docstring).

    Attributes:
        table: the primitives; empty = computed from the motion map of the robot the loop runs on.
        dwell: a chosen primitive is held at least this many controller samples.
    """

    table: tuple[Primitive, ...] = ()
    dwell: int = 5
    name = "primitives"

    def __post_init__(self) -> None:
        check_int("Primitives.dwell", self.dwell, low=1)

    def resolved(self, params: RobotParams) -> tuple[Primitive, ...]:
        """The table in use for ``params``."""
        return self.table or primitives(params)

    def block(self, params: RobotParams, v_limit: float) -> AllocationBlock:
        """The compiled-loop record: [V_e, V_d, forward / max |forward|, yaw / max |yaw|] per primitive."""
        table = np.array([[p.V_e, p.V_d, p.forward, p.yaw] for p in self.resolved(params)], dtype=np.float64)
        for col in (2, 3):
            top = np.max(np.abs(table[:, col]))
            if top > 0:
                table[:, col] /= top
        return _block(PRIMITIVES, v_limit, prims=table, dwell=self.dwell)


@dataclass(frozen=True)
class PhaseAllocator:
    """Phase-aware allocation (module docstring).

    Attributes:
        phase_map: a :func:`~stickslip.robot.maps.phase_map` Dataset to allocate from; None = the map of the
        robot the
            loop runs on (cached per robot).
        voltages, n_relation: the grid of that computed map (|V| [V], relations on [0, 2π)).
        max_forward, max_yaw: the reach [m/s], [rad/s] that a full loop output (u = u_limit) asks for; None =
            the map's largest |forward| and |yaw|. Larger than the map can give is refused.
        max_speed_difference: largest |ψ̇| used to steer the relation [rad/s].
        tau_model: the motor lag τ̂ [s] the steering assumes; None = the robot's ``tau_m``.
        stop_fraction: below this fraction of the reach on both loops the motors are switched off.
        floor: map entries slower than this fraction of the reach on both rates are never chosen.
        move_weight, switch_weight, lateral_weight: costs of the choice (normalised units): steering the
            relation by π, reversing a motor, and the lateral speed the entry gives.
        spin_dwell, dwell_weight: for ``spin_dwell`` [s] after a reversal, reversing again costs up to
            ``dwell_weight`` more (falling linearly to 0 over the dwell). Ideal motors reverse at once, and quick
            reversals every few tens of ms would exploit that idealisation (real motors with inertia cannot):
            chosen by the closed loop, they drove the robot at 15 mm/s, twice the steady 6.9 mm/s.
        hold_margin: the entry in use is kept unless another is better by this much (hysteresis).
        lateral_demand_weight: weight of a lateral-speed demand (from the guidance loop, as a fraction of the map's
            largest lateral speed) in the choice; without guidance there is none and ``lateral_weight`` applies.
        learning: online learning of the map's forward and yaw rates from the measured motion
            (:class:`~stickslip.control.map_learning.MapLearning`); None = off (the map as given).
        off_choice: motors off (cost: the demand's own size) is a candidate of every choice, not only below
            ``stop_fraction``: at hold the robot stops rather than drive the wrong way while the spin dwell holds
            a reversal off (measured: docs, "The min-time controller").
        identify_motors: identify the motors' lag τ_m online from the encoder (:mod:`stickslip.control.
            motor_id`) and steer the relation with it in place of ``tau_model``.
    """

    phase_map: xr.Dataset | None = field(default=None, compare=False)
    voltages: tuple[float, ...] = PHASE_MAP_VOLTAGES
    n_relation: int = 48
    max_forward: float | None = None
    max_yaw: float | None = None
    max_speed_difference: float = 60.0
    tau_model: float | None = None
    stop_fraction: float = 0.002
    floor: float = 0.02
    move_weight: float = 0.001
    switch_weight: float = 0.001
    lateral_weight: float = 1.0
    spin_dwell: float = 0.5
    dwell_weight: float = 2.0
    hold_margin: float = 0.0
    lateral_demand_weight: float = 1.0
    learning: MapLearning | None = None
    off_choice: bool = False
    identify_motors: bool = False
    name = "phase"

    def __post_init__(self) -> None:
        check_int("PhaseAllocator.n_relation", self.n_relation, low=4, high=720)
        for name in ("max_forward", "max_yaw", "tau_model"):
            value = getattr(self, name)
            if value is not None:
                check_real(f"PhaseAllocator.{name}", value, low=0.0, low_open=name != "tau_model")
        check_real("PhaseAllocator.max_speed_difference", self.max_speed_difference, low=0.0, low_open=True)
        check_real("PhaseAllocator.stop_fraction", self.stop_fraction, low=0.0, high=1.0)
        check_real("PhaseAllocator.floor", self.floor, low=0.0, high=1.0)
        weights = ("move_weight", "switch_weight", "lateral_weight", "spin_dwell", "dwell_weight", "hold_margin",
                   "lateral_demand_weight")  # fmt: skip
        for name in weights:
            check_real(f"PhaseAllocator.{name}", getattr(self, name), low=0.0)
        for name in ("off_choice", "identify_motors"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"PhaseAllocator.{name} = {getattr(self, name)!r}; allowed: True or False")
        if self.learning is not None and not isinstance(self.learning, MapLearning):
            raise ParameterError(f"PhaseAllocator.learning must be a MapLearning or None, got {self.learning!r}")
        if self.phase_map is not None:
            ok = isinstance(self.phase_map, xr.Dataset)
            need = {"forward_speed", "yaw_rate", "lateral_speed", "omega"}
            missing = need - set(self.phase_map.data_vars) if ok else ()
            if not ok or missing or set(self.phase_map.forward_speed.dims) != {"spin", "voltage", "relation"}:
                raise ParameterError(
                    "PhaseAllocator.phase_map must be a stickslip.robot.maps.phase_map Dataset "
                    "(spin, voltage, relation)"
                )
            for v in ("forward_speed", "yaw_rate", "lateral_speed", "omega"):
                if not np.all(np.isfinite(self.phase_map[v].values)):
                    raise ParameterError(f"PhaseAllocator.phase_map {v} has NaN or inf; allowed: finite rates")
        try:
            volts = [float(v) for v in self.voltages]
        except (TypeError, ValueError):
            raise ParameterError(
                f"PhaseAllocator.voltages = {self.voltages!r}; allowed: numbers in (0.2, 3] V"
            ) from None
        if not volts or not all(0.2 < v <= 3.0 for v in volts):
            raise ParameterError(f"PhaseAllocator.voltages = {self.voltages!r}; allowed: numbers in (0.2, 3] V")

    def resolved_map(self, params: RobotParams) -> xr.Dataset:
        """The phase map in use for ``params``."""
        if self.phase_map is not None:
            return self.phase_map
        return cached_phase_map(params, tuple(self.voltages), int(self.n_relation))

    def reach(self, params: RobotParams) -> tuple[float, float]:
        """(forward [m/s], yaw [rad/s]) that a full loop output asks for; checks the demanded reach."""
        ds = self.resolved_map(params)
        f_map = float(np.max(np.abs(ds.forward_speed.values)))
        r_map = float(np.max(np.abs(ds.yaw_rate.values)))
        out = []
        for name, want, have, unit in (("max_forward", self.max_forward, f_map, "m/s"),
                                       ("max_yaw", self.max_yaw, r_map, "rad/s")):  # fmt: skip
            floor = 1e-6 if unit == "m/s" else 1e-5  # 1 µm/s, 1e-5 rad/s: below is numerical noise
            if have < floor:
                raise ParameterError(
                    f"the phase map of this robot (mu = {params.mu:g}, motor_gain = {params.motor_gain:g}) gives "
                    f"no {name[4:]} motion (largest {have:.3g} {unit}); the phase allocation cannot reach any "
                    f"demanded rate; allowed: a robot that moves (at least {floor:g} {unit})"
                )
            if want is not None and want > have * (1 + 1e-9):
                raise ParameterError(
                    f"PhaseAllocator.{name} = {want!r} {unit} cannot be reached by the phase map; allowed: "
                    f"> 0 and <= {have:.4g} {unit} (its largest |{name[4:]}|)"
                )
            out.append(have if want is None else float(want))
        return out[0], out[1]

    def block(self, params: RobotParams, v_limit: float) -> AllocationBlock:
        """The compiled-loop record for the robot ``params`` (voltages of the map clipped to ``v_limit``)."""
        ds = self.resolved_map(params)
        f_top, r_top = self.reach(params)
        fwd, yaw, lat = (ds[v].transpose("spin", "voltage", "relation").values
                         for v in ("forward_speed", "yaw_rate", "lateral_speed"))  # fmt: skip
        l_top = max(float(np.max(np.abs(lat))), 1e-12)
        spins = np.array([SPINS[str(name)] for name in ds.spin.values], dtype=np.float64)
        volts = ds.voltage.values
        keep = volts <= v_limit + 1e-12
        if not keep.any():
            raise ParameterError(f"the phase map has no voltage within v_limit = {v_limit!r} V")
        S, V, R = (g.ravel() for g in np.meshgrid(np.arange(spins.shape[0]), np.flatnonzero(keep),
                                                   np.arange(ds.relation.size), indexing="ij"))  # fmt: skip
        table = np.column_stack([
            spins[S, 0], spins[S, 1], ds.omega.values[V], volts[V], ds.relation.values[R] % (2 * math.pi),
            fwd[S, V, R] / f_top, yaw[S, V, R] / r_top, lat[S, V, R] / f_top,
        ])  # fmt: skip
        # Entries that barely move the robot are never chosen (the floor): leave them out of the table, unless the
        # map model learns them (on another robot they may move it).
        if self.learning is None or self.learning.model != "fourier":
            table = table[(np.abs(table[:, 5]) >= self.floor) | (np.abs(table[:, 6]) >= self.floor)]
        tau = params.tau_m if self.tau_model is None else self.tau_model
        cfg = np.array([
            self.max_speed_difference, tau, self.stop_fraction, self.floor, self.move_weight,
            self.switch_weight, self.lateral_weight, OMEGA_MAX, max(self.spin_dwell, 1e-9), self.dwell_weight,
            self.hold_margin, self.lateral_demand_weight, f_top / l_top,
            *(MapLearning.packed_off() if self.learning is None else self.learning.packed()), f_top, r_top,
            float(self.off_choice), float(self.identify_motors),
        ], dtype=np.float64)  # fmt: skip
        prior = None if self.learning is None or self.learning.model != "fourier" else self.learning.prior_sd()
        return _block(PHASE, v_limit, table=np.ascontiguousarray(table, dtype=np.float64), cfg=cfg, prior_sd=prior)


_Allocation = Mixer | Primitives | PhaseAllocator
ALLOCATIONS: dict[str, type[_Allocation]] = {"mixer": Mixer, "primitives": Primitives, "phase": PhaseAllocator}
"""The allocations by name (``--opt allocation=...``)."""


def make_allocation(name: str, **options: object) -> Mixer | Primitives | PhaseAllocator:
    """The allocation called ``name`` with ``options``; an unknown name lists the valid ones."""
    if name not in ALLOCATIONS:
        raise ParameterError(f"allocation = {name!r}; allowed: {', '.join(ALLOCATIONS)}")
    return ALLOCATIONS[name](**options)  # type: ignore[arg-type]
