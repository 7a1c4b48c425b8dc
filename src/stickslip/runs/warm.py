"""Imported by the local workers' fork server (:func:`stickslip.runs.executors.local_pool`): loads the
experiment registry and the compiled plant loops from Numba's cache once, in the server, so that every worker
forked from it starts with them loaded instead of loading them itself.

Nothing runs in parallel here (no Numba threads are started before the fork).
"""

from __future__ import annotations

import contextlib

from .. import experiments  # noqa: F401  (the registry the workers look experiments up in)

with contextlib.suppress(Exception):  # a warm-up only: a worker loads what is missing itself
    from ..params import RobotParams
    from ..simulation import simulate

    simulate(RobotParams(), voltages=(3.0, -3.0), t_end=1e-3)
