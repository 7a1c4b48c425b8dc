"""The controller period T_c: its one default, and the one rule that decides the period a PID runs at.

The closed loop owns the period: :class:`~stickslip.control.closed_loop.LoopSettings` holds ``ts`` (and the
plant step ``dt``), and every controller block built for a loop gets its period from there. A PID's config may
name a period of its own (``NeuralPIDConfig.ts``, ``FixedPIDConfig.ts``; default None): it is the period the
PID runs at on its own (:func:`stickslip.run_siso`, ``pid.control``), and in a loop it must be the loop's, or
the loop refuses the controller (:func:`pid_period`). So a loop cannot run controllers built for one
period at another, and a PID left at ``ts=None`` simply takes the loop's.
"""

from __future__ import annotations

import math

from stickslip.common.validation import ParameterError

__all__ = ["TS", "pid_period"]

TS = 1e-2
"""The default controller period T_c [s]: 10 ms, of ``LoopSettings``, the control designs, the scenarios and
a PID run on its own without a ``ts`` (a choice within spec control.md §3's 1–10 ms; the paper's Simulink model
is continuous and gives none). Written only here."""

_REL_TOL = 1e-12
"""Relative difference below which a config's ``ts`` and the loop's are the same period (rounding only)."""


def pid_period(name: str, config_ts: float | None, loop_ts: float | None = None) -> float:
    """The sample period T_c [s] a PID whose config says ``config_ts`` runs at, in a loop at ``loop_ts``.

    On its own (``loop_ts`` None): ``config_ts``, or :data:`TS` when that is None. In a loop: ``loop_ts``,
    when ``config_ts`` is None or the same period (within rounding, relative 1e-12); a different one is refused.

    Raises:
        ParameterError: ``config_ts`` contradicts ``loop_ts``; the message names the controller (``name``), both
            periods and what is allowed.
    """
    if loop_ts is None:
        return TS if config_ts is None else float(config_ts)
    if config_ts is not None and not math.isclose(config_ts, loop_ts, rel_tol=_REL_TOL):
        raise ParameterError(
            f"{name} was built for ts = {config_ts!r} s but the loop runs at LoopSettings.ts = {loop_ts!r} s; "
            f"allowed: a controller built for ts = {loop_ts!r} s, or with ts = None (it then takes the loop's)"
        )
    return float(loop_ts)
