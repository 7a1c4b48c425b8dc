"""Helpers shared by tests in several folders (import them from here, never from another test module)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
"""The repository's root folder."""
EXAMPLES = ROOT / "src" / "stickslip" / "examples"
"""The example study files (installed with the package)."""
SCRIPTS = ROOT / "examples"
"""The example scripts (of the repository, not installed)."""
DATA = Path(__file__).resolve().parent / "data"
"""Small files the tests read (tests/data)."""

SEEDED_MAPS = DATA / "maps"
"""The maps many tests need (:func:`seeded_map_robots`, the nominal robot's motion primitives), computed ahead by
``python -m tests.data.make_maps`` in the maps' disk-cache format: a test run copies them into its cache
(tests/conftest.py), so that a fresh clone does not compute them in every run. Keyed by the code that computes
a map (:func:`stickslip.robot.map_cache.code_fingerprint`): after a change to it they are not read, the tests
compute the maps themselves, and a unit test asks for them to be made again."""


def seeded_map_robots():  # type: ignore[no-untyped-def]
    """The robots whose phase maps (the allocator's default grid) the default run needs, by name: the nominal
    robot of every closed loop, and the off-nominal robots the validators check the maps of (``translate --set
    mu=5`` gives no forward motion; ``rotate-low-friction`` runs at mu = 0.1; the sweep-translate example's
    first case)."""
    from stickslip.robot.params import RobotParams

    return {"nominal": RobotParams(), "mu-0.1": RobotParams(mu=0.1), "mu-5": RobotParams(mu=5.0),
            "mu-0.25-k-2e4": RobotParams(mu=0.25, k=2e4)}  # fmt: skip


T = np.arange(1000) * 0.01
"""10 s at 100 Hz: the time axis of :func:`closed_loop_log`."""


def closed_loop_log(**signals):  # type: ignore[no-untyped-def]
    """A made-up closed-loop result on :data:`T`: every logged signal zero except those given."""
    from stickslip import LoopSettings, RobotParams
    from stickslip.control.closed_loop import ClosedLoopResult
    from stickslip.control.kernel import SIGNALS

    base = {name: np.zeros_like(T) for name in SIGNALS}
    base["t"] = T
    base.update(signals)
    return ClosedLoopResult(base, RobotParams(), LoopSettings(), {})


def constant_run(params, v_e: float, v_d: float, t_end: float = 0.3):  # type: ignore[no-untyped-def]
    """A made-up recorded run (``stickslip animate``) at constant voltages (no log to compare: X, Y, φ are NaN)."""
    from stickslip.report.animate.replay import RecordedRun

    n = round(t_end / 0.01)
    nan = np.full(n, np.nan)
    sig = {"t": np.arange(n) * 0.01, "V_e": np.full(n, v_e), "V_d": np.full(n, v_d), "theta_e": np.zeros(n),
           "theta_d": np.zeros(n), "X": nan, "Y": nan, "phi_raw": nan}  # fmt: skip
    return RecordedRun(Path("."), "translate", "neural", sig, params, None, n + 1, 0.01, 1e-5, None, "")


def pool_workers(pid: int) -> list[int]:
    """Processes whose parent's parent is ``pid``: the local pool's workers under its fork server (Linux /proc)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                status = (entry / "status").read_text()
            except OSError:
                continue
            ppid = next(ln.split()[1] for ln in status.splitlines() if ln.startswith("PPid:"))
            parents[int(entry.name)] = int(ppid)
    children = {p for p, pp in parents.items() if pp == pid}
    return [p for p, pp in parents.items() if pp in children]
