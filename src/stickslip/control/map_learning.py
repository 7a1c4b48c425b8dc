"""Online learning of the phase allocator's map (issue 9, item 3): the map from (speed, phase relation) to
(forward speed, yaw rate) changes with μ; the allocator learns it from the motion it measures.

The allocator's table (:class:`~stickslip.control.allocation.PhaseAllocator`) holds, per entry i (spins, Ω*, ψ*),
the steady forward speed f₀ᵢ and yaw rate r₀ᵢ of the map it was built from, as fractions of the reach (F [m/s], R
[rad/s]). With learning on, every controller sample k:

1. the pose (X, Y, φ) at the sample comes from the encoder block (it reads it with the motor angles), and the
   motion over the last period T_c gives measured rates f = (ΔX cos φ̄ + ΔY sin φ̄) / (T_c F) and
   r = Δφ / (T_c R), φ̄ the mean heading (body frame, the map's);
2. if the entry used over that period had been held at least ``settle`` [s] (the relation steered and the
   stick-slip cycle settled), the motion is its: its estimate moves by a running mean that turns into an
   exponential forgetting, f̂ᵢ ← f̂ᵢ + αₙ (f − f̂ᵢ), αₙ = max(1/n, ``rate``) (n: its samples), likewise r̂ᵢ;
3. entries not visited would stay wrong, so each spin family (the four (s_e, s_d)) also learns one shared
   scale per rate, the forgetting least-squares fit of the measured on the map's rates over every visited
   entry of the family: σ_f = Σ f f₀ / Σ f₀² (sums forgotten at ``family_rate`` per learning sample), clipped to
   ±``max_scale``;
4. the rates the choice uses are then, per entry of that family, c f̂ᵢ + (1 − c) σ_f f₀ᵢ with the confidence
   c = n / (n + ``confidence``) (likewise for yaw): the entry's own measurement once it has enough samples, the
   family's scaled map before;
5. with ``follow_speed`` on, the robot's identified top forward speed, ρ = max |fᵢ| over the choice's rates of
   every entry (a fraction of the nominal reach F: 1 for the nominal map; clipped to [``1/max_speed_scale``,
   ``max_speed_scale``]), scales the forward demand: a full translation output asks for ρ F, the robot's own top
   speed as identified, not the nominal robot's. The translation loop then sees the plant it was designed on
   (a full output gives the top speed) on a robot 0.05–5× as fast; without it, a robot 3.5× as fast as the
   nominal one is held to the nominal top speed (the perfect map of such a robot with the nominal reach: 7.6×
   its limit IAE on the benchmark's task, 2.8× with its own forward reach; ``benchmarks/map_gap.py``). The yaw
   demand keeps the nominal reach R (scaling it too gave no gain there: 3.4×).
6. with ``keep_loop_gain`` too, the translation controller sees e / ρ: its gains are scaled by 1/ρ, so that
   the speed it asks for an error is the designed one (a 3.5× faster robot would otherwise see a 3.5× higher
   loop gain and limit-cycle round the reference) while a saturated output still asks for the top speed ρ F.
7. with ``explore`` > 0 (the map model only), a saturated translation demand may start a *probe*: a spin family
   whose entries have not been measured in the demanded direction, and whose best rate there under the model,
   times (1 + ``explore``), beats the best rate the model knows, has its best entry held for ``settle`` +
   ``probe_time`` [s], long enough for one learned segment, which informs the whole family. Each family and
   direction is probed at most once (or not at all once the choice has used it), so the exploration is bounded:
   at most eight probes in a run, each only while the robot would drive at full speed anyway. A robot whose
   fastest entries lie in a family the nominal map finds slow (the fast robots' ``+-`` family) finds them on
   its first move.
8. with ``mirror`` > 0 (the map model only): reversing both motors mirrors the robot's motion. Over the phase
   maps of the nominal robot and 12 test robots, the ``--`` family's rates equal the ``++`` family's entry for
   entry (forward the same, yaw reversed, within 0.2 % of the top rate) and the ``-+`` family's nearly equal the
   ``+-`` family's (forward reversed, yaw the same; within 1–9 % forward, up to 39 % yaw). So a hold of one family
   is also a measurement, noisier by the factor ``mirror``, of the mirrored entry (the signs read off the nominal
   map); a robot whose ``+-`` family is fast then drives backwards fast too, without a second probe.

Per-sample rates carry the motor-cycle ripple (a 10 ms period is about a quarter cycle at 3 V); the running
mean over tens of samples, at ever-changing motor phases, averages it out. The lateral column is not learned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from stickslip.common.validation import ParameterError, check_real

__all__ = [
    "MEM_SLOTS",
    "MapLearning",
    "block_reach",
    "error_scale",
    "init_memory",
    "learn_map",
    "mirror_table",
    "model_arrays",
    "speed_scale",
    "visited_entries",
]

# Allocation-block cfg and mem positions used here (allocation.py builds them in this order).
(_C_ON, _C_RATE, _C_SETTLE, _C_CONF, _C_FAM, _C_SMAX, _C_PRIOR, _C_SEGMENT, _C_FOLLOW, _C_MODEL, _C_NOISE,
 _C_DRIFT, _C_KEEP, _C_EXPLORE, _C_PROBE, _C_MIRROR, _C_FTOP, _C_RTOP) = range(13, 31)  # fmt: skip
N_PACKED = 16
"""Map learning's entries in the allocator cfg (13 to 28)."""
N_HARMONICS = 3
"""Harmonics in ψ of the map model's correction (``model = "fourier"``)."""
N_BASIS = 2 * (2 * N_HARMONICS + 1) + 1
"""Regressors of one rate of the map model: the nominal rate (a scale), then (1, cos nψ, sin nψ) × (1, v)."""
MODELS = ("entries", "fourier")
_M_ENTRY, _M_RUN, _M_SEG, _M_SEG_I, _M_COUNT, _M_XS, _M_YS, _M_PHIS, _M_SPEED = 0, 7, 8, 9, 10, 11, 12, 13, 14
_M_XI, _M_XT, _M_XD, _M_XDONE = 15, 16, 17, 18  # the probe: its entry, its time, its direction; 8 flags from 18
MEM_SLOTS = 26
"""Length of the allocation block's memory (the allocator's 8 slots, then map learning's)."""


@dataclass(frozen=True)
class MapLearning:
    """Settings of the online map learning (module docstring).

    Attributes:
        rate: floor of the per-entry step α (the forgetting once an entry has 1/rate samples), in (0, 1].
        settle: an entry's motion is learned from only after it has been held this long [s] (≥ 0).
        confidence: samples at which an entry's own estimate and its family's scaled map weigh equally (> 0).
        family_rate: forgetting of the family's scale sums per learning sample, in (0, 1].
        max_scale: bound on |family scale| (> 0).
        segment: longest stretch of one hold learned from at once [s] (> 0); a longer hold gives several.
        family_prior: the family fit is shrunk to a scale of 1 with this weight, in the units of the forgotten
            mean of f₀² (≥ 0; 0: the plain fit; ~1e9: no family scale, unvisited entries keep the map's rates).
        follow_speed: scale the forward demand by the identified top speed ρ (item 5 of the module docstring).
        max_speed_scale: bound on ρ and 1/ρ (≥ 1).
        model: ``"entries"`` (steps 2–4: per-entry means and a family scale) or ``"fourier"`` (a Kalman filter
            on a smooth correction of the nominal map, below).
        noise: the standard deviation of one period's measured rate in the model's Kalman filter, as a fraction
            of the reach (> 0; a segment of w periods weighs w times one period).
        scale_sd, shape_sd: the prior standard deviations of the model's scale and of each coefficient of its
            correction (fractions of the reach, ≥ 0).
        drift: the random walk of every coefficient per second of learning, as a standard deviation (≥ 0): how
            fast the model may follow a robot that changes.
        explore: bounded exploration (item 7 of the module docstring; needs the map model): in a saturated move,
            a spin family not yet measured in that direction is probed when its best rate there, times
            (1 + ``explore``), exceeds the best the model knows (0: off).
        mirror: with the map model, each learned hold also teaches the mirror family (both spins reversed, the
            same |V| and ψ) its mirrored rates, with this multiple of the measurement noise (0: off; item 8).
        probe_time: a probe holds its entry ``settle`` + ``probe_time`` [s], then the choice takes over; with
            ``explore`` on, segments shorter than ``probe_time`` are not learned from (a hold cut short by the
            choice measures the stick-slip transient, not the entry).
        keep_loop_gain: with ``follow_speed``, the translation controller is fed e / ρ (its gains scaled by 1/ρ):
            the demanded speed for an error stays the designed one on any robot, and only the largest demand,
            at saturation, grows to the identified top speed (item 6 of the module docstring).
    """

    rate: float = 0.05
    settle: float = 0.05
    confidence: float = 20.0
    family_rate: float = 0.02
    max_scale: float = 3.0
    family_prior: float = 0.05
    segment: float = 0.5
    follow_speed: bool = False
    max_speed_scale: float = 20.0
    model: str = "entries"
    noise: float = 1.0
    scale_sd: float = 1.0
    shape_sd: float = 1.0
    drift: float = 0.01
    keep_loop_gain: bool = False
    explore: float = 0.0
    probe_time: float = 0.1
    mirror: float = 0.0

    def __post_init__(self) -> None:
        check_real("MapLearning.rate", self.rate, low=0.0, high=1.0, low_open=True)
        check_real("MapLearning.settle", self.settle, low=0.0, high=60.0)
        check_real("MapLearning.confidence", self.confidence, low=0.0, low_open=True)
        check_real("MapLearning.family_rate", self.family_rate, low=0.0, high=1.0, low_open=True)
        check_real("MapLearning.max_scale", self.max_scale, low=0.0, low_open=True)
        check_real("MapLearning.family_prior", self.family_prior, low=0.0)
        check_real("MapLearning.segment", self.segment, low=0.0, low_open=True)
        for name in ("follow_speed", "keep_loop_gain"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"MapLearning.{name} = {getattr(self, name)!r}; allowed: True or False")
        if self.keep_loop_gain and not self.follow_speed:
            raise ParameterError(
                "MapLearning.keep_loop_gain = True needs follow_speed = True (it scales the gains by the followed "
                "speed ρ); allowed: keep_loop_gain False, or both True"
            )
        check_real("MapLearning.max_speed_scale", self.max_speed_scale, low=1.0, high=1e3)
        if self.model not in MODELS:
            raise ParameterError(f"MapLearning.model = {self.model!r}; allowed: {', '.join(map(repr, MODELS))}")
        check_real("MapLearning.noise", self.noise, low=0.0, high=1e3, low_open=True)
        check_real("MapLearning.explore", self.explore, low=0.0, high=100.0)
        check_real("MapLearning.probe_time", self.probe_time, low=0.01, high=10.0)
        check_real("MapLearning.mirror", self.mirror, low=0.0, high=100.0)
        if self.mirror > 0.0 and self.model != "fourier":
            raise ParameterError(
                f"MapLearning.mirror = {self.mirror!r} needs model = 'fourier'; allowed: mirror 0, or model "
                "'fourier'"
            )
        if self.explore > 0.0 and self.model != "fourier":
            raise ParameterError(
                f"MapLearning.explore = {self.explore!r} needs model = 'fourier' (a probe of one entry informs "
                "its whole spin family only through the model); allowed: explore 0, or model 'fourier'"
            )
        for name in ("scale_sd", "shape_sd", "drift"):
            check_real(f"MapLearning.{name}", getattr(self, name), low=0.0, high=1e3)

    def packed(self) -> list[float]:
        """The allocator cfg entries 13–28 (learning on); entry 21 is the bound on ρ, 0 when it is not followed."""
        return [1.0, self.rate, self.settle, self.confidence, self.family_rate, self.max_scale, self.family_prior,
                self.segment, self.max_speed_scale if self.follow_speed else 0.0, float(MODELS.index(self.model)),
                self.noise, self.drift, float(self.keep_loop_gain), self.explore, self.probe_time,
                self.mirror]  # fmt: skip

    def prior_sd(self) -> np.ndarray:
        """Prior standard deviations of the model's :data:`N_BASIS` coefficients of one rate."""
        return np.array([self.scale_sd] + [self.shape_sd] * (N_BASIS - 1))

    @staticmethod
    def packed_off() -> list[float]:
        """The allocator cfg entries 13–28 with learning off."""
        return [0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.1, 0.0]


@njit(cache=True)
def _family(se, sd):  # type: ignore[no-untyped-def]
    return (2 if se > 0.0 else 0) + (1 if sd > 0.0 else 0)


@njit(cache=True)
def _refresh(a, fam):  # type: ignore[no-untyped-def]
    """The choice's rates of every entry of spin family ``fam`` from its own estimate and the family scale."""
    cfg = a.cfg
    F = a.fam[fam]
    smax = cfg[_C_SMAX]
    k = cfg[_C_PRIOR]
    sf = (F[0] + k) / (F[1] + k) if F[1] + k > 1e-300 else 1.0
    sr = (F[2] + k) / (F[3] + k) if F[3] + k > 1e-300 else 1.0
    sf = min(max(sf, -smax), smax)
    sr = min(max(sr, -smax), smax)
    for j in range(a.table.shape[0]):
        t0 = a.table0[j]
        if _family(t0[0], t0[1]) != fam:
            continue
        n = a.stats[j, 0]
        c = n / (n + cfg[_C_CONF])
        a.table[j, 5] = c * a.stats[j, 1] + (1.0 - c) * sf * t0[5]
        a.table[j, 6] = c * a.stats[j, 2] + (1.0 - c) * sr * t0[6]
    _refresh_speed(a)


@njit(cache=True)
def _refresh_speed(a):  # type: ignore[no-untyped-def]
    bound = a.cfg[_C_FOLLOW]
    if bound > 0.0:
        top = 0.0
        for j in range(a.table.shape[0]):
            top = max(top, abs(a.table[j, 5]))
        a.mem[_M_SPEED] = min(max(top, 1.0 / bound), bound)


@njit(cache=True)
def speed_scale(a):  # type: ignore[no-untyped-def]
    """ρ: the forward demand's scale of allocation block ``a`` (1 unless the identified speed is followed)."""
    return a.mem[_M_SPEED] if a.cfg[_C_ON] > 0.0 and a.cfg[_C_FOLLOW] > 0.0 else 1.0


@njit(cache=True)
def error_scale(a):  # type: ignore[no-untyped-def]
    """The divisor of the translation error fed to the controller: ρ with ``keep_loop_gain``, else 1."""
    return speed_scale(a) if a.cfg[_C_KEEP] > 0.0 else 1.0


@njit(cache=True)
def _update(a, i, f, r, w):  # type: ignore[no-untyped-def]
    """Entry ``i`` measured at rates ``f``, ``r`` (fractions of the reach) over ``w`` periods."""
    cfg = a.cfg
    st = a.stats[i]
    st[0] += w
    alpha = max(w / st[0], 1.0 - (1.0 - cfg[_C_RATE]) ** w)
    st[1] += alpha * (f - st[1])
    st[2] += alpha * (r - st[2])
    t0 = a.table0[i]
    fam = _family(t0[0], t0[1])
    F = a.fam[fam]
    b = 1.0 - (1.0 - cfg[_C_FAM]) ** w
    F[0] = (1.0 - b) * F[0] + b * f * t0[5]
    F[1] = (1.0 - b) * F[1] + b * t0[5] * t0[5]
    F[2] = (1.0 - b) * F[2] + b * r * t0[6]
    F[3] = (1.0 - b) * F[3] + b * t0[6] * t0[6]
    _refresh(a, fam)


@njit(cache=True)
def basis(psi, v):  # type: ignore[no-untyped-def]
    """The model's regressors after the scale at relation ``psi`` [rad] and scaled voltage ``v`` [-], into a
    fresh array (used when the block is built)."""
    out = np.empty(N_BASIS - 1)
    k = 0
    for n in range(2 * N_HARMONICS + 1):
        if n == 0:
            c = 1.0
        elif n % 2 == 1:
            c = math.cos((n + 1) // 2 * psi)
        else:
            c = math.sin(n // 2 * psi)
        out[k] = c
        out[k + 1] = c * v
        k += 2
    return out


def model_arrays(
    table: np.ndarray, prior_sd: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The map model's arrays of an allocation block with phase entries ``table``: the regressors per entry
    (|V| 2.2–3 V onto v ∈ [−1, 1]), the coefficients (0: the nominal map), their prior covariance (standard
    deviations ``prior_sd``), scratch and the mirror entries (:func:`mirror_table`). ``prior_sd`` None: the model
    is off, and the arrays are zeros (mirrors −1) of the same shapes (the compiled loop takes one block type;
    the regressors cost more than the rest of the block)."""
    m = table.shape[0]
    cov = np.zeros((4, 2, N_BASIS, N_BASIS))
    if prior_sd is None:
        bases = np.zeros((m, N_BASIS - 1))
    else:
        bases = np.array([basis(row[4], (row[3] - 2.6) / 0.4) for row in table]).reshape(m, -1)
        cov[:, :] = np.diag(prior_sd * prior_sd)
    mirror = np.full((m, 3), -1.0) if prior_sd is None else mirror_table(table)
    return np.ascontiguousarray(bases), np.zeros((4, 2, N_BASIS)), cov, np.zeros((2, N_BASIS)), mirror


@njit(cache=True)
def _model_rate(a, j, q):  # type: ignore[no-untyped-def]
    """Rate ``q`` (0 forward, 1 yaw) of entry ``j`` by the model: nominal × (1 + scale) + correction."""
    fam = _family(a.table0[j, 0], a.table0[j, 1])
    c = a.coef[fam, q]
    nominal = a.table0[j, 5 + q]
    out = nominal * (1.0 + c[0])
    for b in range(N_BASIS - 1):
        out += a.basis[j, b] * c[b + 1]
    return out


@njit(cache=True)
def _kalman(a, i, f, r, w, ts, noise_factor):  # type: ignore[no-untyped-def]
    """One Kalman update of the map model of entry ``i``'s family from rates ``f``, ``r`` measured over ``w``
    periods (the measurement noise times ``noise_factor``), then the choice's rates of every entry of that
    family."""
    cfg = a.cfg
    fam = _family(a.table0[i, 0], a.table0[i, 1])
    h = a.work[0]
    ph = a.work[1]
    noise = cfg[_C_NOISE] * cfg[_C_NOISE] * noise_factor * noise_factor / w
    drift = cfg[_C_DRIFT] * cfg[_C_DRIFT] * w * ts
    for q in range(2):
        y = f if q == 0 else r
        h[0] = a.table0[i, 5 + q]
        for b in range(N_BASIS - 1):
            h[b + 1] = a.basis[i, b]
        P = a.cov[fam, q]
        c = a.coef[fam, q]
        for b in range(N_BASIS):
            P[b, b] += drift
        pred = 0.0
        for b in range(N_BASIS):
            pred += h[b] * c[b]
            acc = 0.0
            for d in range(N_BASIS):
                acc += P[b, d] * h[d]
            ph[b] = acc
        s = noise
        for b in range(N_BASIS):
            s += h[b] * ph[b]
        innov = y - (a.table0[i, 5 + q] + pred)
        for b in range(N_BASIS):
            c[b] += ph[b] * innov / s
        for b in range(N_BASIS):
            for d in range(N_BASIS):
                P[b, d] -= ph[b] * ph[d] / s
    for j in range(a.table.shape[0]):
        t0 = a.table0[j]
        if _family(t0[0], t0[1]) == fam:
            a.table[j, 5] = _model_rate(a, j, 0)
            a.table[j, 6] = _model_rate(a, j, 1)


@njit(cache=True)
def _update_model(a, i, f, r, w, ts):  # type: ignore[no-untyped-def]
    """The map model learns entry ``i`` measured at rates ``f``, ``r`` over ``w`` periods; with ``mirror`` on,
    its mirror family learns the mirrored entry too (item 8 of the module docstring)."""
    a.stats[i, 0] += w
    _kalman(a, i, f, r, w, ts, 1.0)
    j = int(a.mirror[i, 0])
    if a.cfg[_C_MIRROR] > 0.0 and j >= 0:
        _kalman(a, j, a.mirror[i, 1] * f, a.mirror[i, 2] * r, w, ts, a.cfg[_C_MIRROR])
    _refresh_speed(a)


def mirror_table(table: np.ndarray) -> np.ndarray:
    """Per entry of a phase table (rows [s_e, s_d, Ω*, |V|, ψ, f, r, …]): the entry with both spins reversed at the
    same |V| and ψ (−1: none), and the signs of its forward and yaw rates against this entry's over their spin
    family in the table's own (nominal) rates: [index, sign f, sign r]."""
    m = table.shape[0]
    out = np.full((m, 3), -1.0)
    out[:, 1:] = 1.0
    key = {(row[0], row[1], round(row[3], 9), round(row[4] % (2 * math.pi), 9)): j for j, row in enumerate(table)}
    for j, row in enumerate(table):
        out[j, 0] = key.get((-row[0], -row[1], round(row[3], 9), round(row[4] % (2 * math.pi), 9)), -1)
    for se in (-1.0, 1.0):
        for sd in (-1.0, 1.0):
            rows = np.flatnonzero((table[:, 0] == se) & (table[:, 1] == sd) & (out[:, 0] >= 0))
            if rows.size == 0:
                continue
            other = out[rows, 0].astype(int)
            for q in (0, 1):
                dot = float(np.sum(table[rows, 5 + q] * table[other, 5 + q]))
                out[rows, 1 + q] = -1.0 if dot < 0.0 else 1.0
    return out


@njit(cache=True)
def learn_map(a, enc, ts, i_new):  # type: ignore[no-untyped-def]
    """One sample of map learning on allocation block ``a`` from the pose in encoder block ``enc``, period
    ``ts`` [s], ``i_new`` the entry chosen for the next period (module docstring); called before the allocator
    records ``i_new``.

    A *segment* of entry i starts once i has been applied ``settle`` [s]; it ends when another entry is chosen
    or after ``segment`` [s], and its mean rates (pose difference over its whole length, which averages the
    motor ripple) update the entry with the weight of its length in periods."""
    cfg = a.cfg
    mem = a.mem
    X = enc.mem[4]
    Y = enc.mem[5]
    phi = enc.mem[6]
    i = int(mem[_M_ENTRY])
    held = (mem[_M_RUN] + 1.0) * ts  # how long i has been applied by now [s]
    if i >= 0 and mem[_M_SEG] > 0.0 and int(mem[_M_SEG_I]) == i:
        mem[_M_COUNT] += 1.0
    elif i >= 0 and held >= cfg[_C_SETTLE] - 1e-12:
        mem[_M_SEG] = 1.0
        mem[_M_SEG_I] = i
        mem[_M_COUNT] = 0.0
        mem[_M_XS] = X
        mem[_M_YS] = Y
        mem[_M_PHIS] = phi
    else:
        mem[_M_SEG] = 0.0
    if mem[_M_SEG] > 0.0 and (i_new != i or mem[_M_COUNT] * ts >= cfg[_C_SEGMENT] - 1e-12):
        w = mem[_M_COUNT]
        if w >= 1.0 and (cfg[_C_EXPLORE] <= 0.0 or w * ts >= cfg[_C_PROBE] - 1e-9):  # exploring: whole segments
            ph = 0.5 * (phi + mem[_M_PHIS])
            dx = X - mem[_M_XS]
            dy = Y - mem[_M_YS]
            f = (dx * math.cos(ph) + dy * math.sin(ph)) / (w * ts * cfg[_C_FTOP])
            r = (phi - mem[_M_PHIS]) / (w * ts * cfg[_C_RTOP])
            if math.isfinite(f) and math.isfinite(r):
                if cfg[_C_MODEL] > 0.0:
                    _update_model(a, i, f, r, w, ts)
                else:
                    _update(a, i, f, r, w)
        if i_new == i:  # held on: the next segment starts here
            mem[_M_COUNT] = 0.0
            mem[_M_XS] = X
            mem[_M_YS] = Y
            mem[_M_PHIS] = phi
        else:
            mem[_M_SEG] = 0.0


def init_memory(mem: np.ndarray) -> None:
    """Map learning's slots of a fresh allocation block's memory: ρ = 1, no probe under way."""
    mem[_M_SPEED] = 1.0
    mem[_M_XI] = -1.0


def block_reach(block: object) -> tuple[float, float]:
    """The reach (F [m/s], R [rad/s]) that the rates of a phase allocation block are fractions of."""
    cfg = block.cfg  # type: ignore[attr-defined]
    return float(cfg[_C_FTOP]), float(cfg[_C_RTOP])


def visited_entries(block: object, min_samples: int = 1) -> list[int]:
    """Indices of the table entries of an allocation block learned from at least ``min_samples`` samples."""
    stats = block.stats  # type: ignore[attr-defined]
    return [int(i) for i in range(stats.shape[0]) if stats[i, 0] >= min_samples]
