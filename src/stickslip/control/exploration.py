"""Bounded exploration of the phase map: map learning's ``explore`` (its module docstring, item 7).

In a saturated move with room to spare, a spin group not yet measured in the demanded direction, whose best entry
would beat the best known if it were (1 + ``explore``) times as fast as the model says, is *probed*: its best entry
is held for ``settle`` + ``probe_time`` [s], long enough for one learned segment, which informs its whole family
through the map model. Each group and direction is probed at most once (not at all once the choice has used it).
"""

from __future__ import annotations

from numba import njit

from stickslip.control.map_learning import (
    _C_EXPLORE,
    _C_FTOP,
    _C_ON,
    _C_PROBE,
    _C_SETTLE,
    _M_SPEED,
    _M_XD,
    _M_XDONE,
    _M_XI,
    _M_XT,
    _family,
)

__all__ = ["explore", "probe_room_ok"]


@njit(cache=True)
def _group(fam):  # type: ignore[no-untyped-def]
    """The exploration group of spin family ``fam``: ``--`` and ``++`` are one (their forward rates are the same
    entry for entry: the robot reversed in both motors is its own mirror image), ``-+`` and ``+-`` their own."""
    return 0 if fam == 0 or fam == 3 else fam


@njit(cache=True)
def _direction_seen(a, group, sgn):  # type: ignore[no-untyped-def]
    """Whether an entry of exploration ``group`` moving the robot in direction ``sgn`` has been learned from."""
    for j in range(a.table.shape[0]):
        t0 = a.table0[j]
        if a.stats[j, 0] > 0.0 and _group(_family(t0[0], t0[1])) == group and sgn * a.table[j, 5] > 0.0:
            return True
    return False


@njit(cache=True)
def explore(a, want_f, room, ts):  # type: ignore[no-untyped-def]
    """The entry to probe over the next period (item 7 of the module docstring), or −1: the choice decides.
    ``want_f``: the forward demand (fraction of the reach); ``room``: the translation output is at its limit and
    the reference further than the identified top speed covers in a probe; ``ts``: the period [s]."""
    cfg = a.cfg
    mem = a.mem
    if cfg[_C_ON] <= 0.0 or cfg[_C_EXPLORE] <= 0.0:
        return -1
    sgn = 1.0 if want_f > 0.0 else -1.0
    side = 0 if want_f > 0.0 else 1
    i = int(mem[_M_XI])
    if i >= 0:  # a probe under way: hold it until one segment has been measured
        mem[_M_XT] += ts
        done = mem[_M_XT] >= cfg[_C_SETTLE] + cfg[_C_PROBE] - 1e-9
        if not done and sgn == mem[_M_XD]:
            return i
        if done:  # measured: that group and side are done
            t0 = a.table0[i]
            mem[_M_XDONE + 2 * _group(_family(t0[0], t0[1])) + (0 if mem[_M_XD] > 0.0 else 1)] = 1.0
        mem[_M_XI] = -1.0
        return -1
    if not room:
        return -1
    top = 0.0
    for j in range(a.table.shape[0]):
        top = max(top, sgn * a.table[j, 5])
    pick = -1
    pick_rate = 0.0
    for group in (0, 1, 2):
        flag = _M_XDONE + 2 * group + side
        if mem[flag] > 0.0:
            continue
        if _direction_seen(a, group, sgn):
            mem[flag] = 1.0
            continue
        best = -1
        rate = 0.0
        for j in range(a.table.shape[0]):
            t0 = a.table0[j]
            if _group(_family(t0[0], t0[1])) == group and sgn * a.table[j, 5] > rate:
                best = j
                rate = sgn * a.table[j, 5]
        # a group as good as the best known is the choice's own; one that cannot beat it even so is not tried
        if best >= 0 and rate < 0.9 * top and rate * (1.0 + cfg[_C_EXPLORE]) > top and rate > pick_rate:
            pick = best
            pick_rate = rate
    if pick >= 0:
        mem[_M_XI] = pick
        mem[_M_XT] = 0.0
        mem[_M_XD] = sgn
    return pick


@njit(cache=True)
def probe_room_ok(a, distance):  # type: ignore[no-untyped-def]
    """Whether a reference ``distance`` [m] away leaves room for a probe (module docstring, item 7)."""
    cfg = a.cfg
    return distance > a.mem[_M_SPEED] * cfg[_C_FTOP] * (cfg[_C_SETTLE] + cfg[_C_PROBE])
