"""Imported by the local workers' fork server (:func:`stickslip.runs.executors.local_pool`): loads the
experiment catalogues and the compiled plant loops from Numba's cache once, in the server, so that every worker
forked from it starts with them loaded instead of loading them itself.

Nothing runs in parallel here (no Numba threads are started before the fork).
"""

from __future__ import annotations

import contextlib

from stickslip.runs.experiment import load_catalogues

load_catalogues()  # the experiments' modules, which unpickling a case's measure imports

with contextlib.suppress(Exception):  # a warm-up only: a worker loads what is missing itself
    from stickslip.robot.params import RobotParams
    from stickslip.robot.simulation import simulate

    simulate(RobotParams(), voltages=(3.0, -3.0), t_end=1e-3)
