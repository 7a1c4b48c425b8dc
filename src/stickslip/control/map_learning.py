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
   family's scaled map before.

Per-sample rates carry the motor-cycle ripple (a 10 ms period is about a quarter cycle at 3 V); the running
mean over tens of samples, at ever-changing motor phases, averages it out. The lateral column is not learned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from stickslip.common.validation import check_real

__all__ = ["MapLearning", "block_reach", "learn_map", "visited_entries"]

# Allocation-block cfg and mem positions used here (allocation.py builds them in this order).
_C_ON, _C_RATE, _C_SETTLE, _C_CONF, _C_FAM, _C_SMAX, _C_PRIOR, _C_SEGMENT, _C_FTOP, _C_RTOP = range(13, 23)
_M_ENTRY, _M_RUN, _M_SEG, _M_SEG_I, _M_COUNT, _M_XS, _M_YS, _M_PHIS = 0, 7, 8, 9, 10, 11, 12, 13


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
    """

    rate: float = 0.05
    settle: float = 0.05
    confidence: float = 20.0
    family_rate: float = 0.02
    max_scale: float = 3.0
    family_prior: float = 0.05
    segment: float = 0.5

    def __post_init__(self) -> None:
        check_real("MapLearning.rate", self.rate, low=0.0, high=1.0, low_open=True)
        check_real("MapLearning.settle", self.settle, low=0.0, high=60.0)
        check_real("MapLearning.confidence", self.confidence, low=0.0, low_open=True)
        check_real("MapLearning.family_rate", self.family_rate, low=0.0, high=1.0, low_open=True)
        check_real("MapLearning.max_scale", self.max_scale, low=0.0, low_open=True)
        check_real("MapLearning.family_prior", self.family_prior, low=0.0)
        check_real("MapLearning.segment", self.segment, low=0.0, low_open=True)

    def packed(self) -> list[float]:
        """The allocator cfg entries 13–20 (learning on)."""
        return [1.0, self.rate, self.settle, self.confidence, self.family_rate, self.max_scale, self.family_prior,
                self.segment]  # fmt: skip

    @staticmethod
    def packed_off() -> list[float]:
        """The allocator cfg entries 13–20 with learning off."""
        return [0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0]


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
        if w >= 1.0:
            ph = 0.5 * (phi + mem[_M_PHIS])
            dx = X - mem[_M_XS]
            dy = Y - mem[_M_YS]
            f = (dx * math.cos(ph) + dy * math.sin(ph)) / (w * ts * cfg[_C_FTOP])
            r = (phi - mem[_M_PHIS]) / (w * ts * cfg[_C_RTOP])
            if math.isfinite(f) and math.isfinite(r):
                _update(a, i, f, r, w)
        if i_new == i:  # held on: the next segment starts here
            mem[_M_COUNT] = 0.0
            mem[_M_XS] = X
            mem[_M_YS] = Y
            mem[_M_PHIS] = phi
        else:
            mem[_M_SEG] = 0.0


def block_reach(block: object) -> tuple[float, float]:
    """The reach (F [m/s], R [rad/s]) that the rates of a phase allocation block are fractions of."""
    cfg = block.cfg  # type: ignore[attr-defined]
    return float(cfg[_C_FTOP]), float(cfg[_C_RTOP])


def visited_entries(block: object, min_samples: int = 1) -> list[int]:
    """Indices of the table entries of an allocation block learned from at least ``min_samples`` samples."""
    stats = block.stats  # type: ignore[attr-defined]
    return [int(i) for i in range(stats.shape[0]) if stats[i, 0] >= min_samples]
