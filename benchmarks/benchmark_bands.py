"""Mean IAE ratio to the robust PID by friction band, and divergences on slippery robots, of a benchmark folder.

    python benchmarks/benchmark_bands.py DIR      # DIR: a `stickslip run benchmark --out DIR` folder

Bands of the test robots' μ: [0, 0.22), [0.22, 0.33), [0.33, ∞). Per variant: the mean over the band's robots
(and the neural designs' seeds) of IAE / the robust PID's IAE on the same robot, diverged runs left out as in
``summary.json``; and how many runs diverged on the slippery band.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import xarray as xr

BANDS = ((0.0, 0.22), (0.22, 0.33), (0.33, np.inf))


def bands(folder: Path) -> list[str]:
    """One printed line per variant."""
    ds = xr.open_dataset(folder / "benchmark.nc", engine="scipy")
    mu = np.array([r["mu"] for r in json.loads((folder / "benchmark.json").read_text())["test_robots"]])
    robots = [c for c in ds.condition.values if str(c).startswith("robot-")]
    pop = ds.iae.sel(condition=robots)
    robust = pop.sel(variant="robust_pid").isel(seed=0)
    lines = []
    for v in ds.variant.values:
        n_seeds = 1 if str(v).endswith("_pid") else ds.seed.size
        ratio = (pop.sel(variant=v) / robust).values[:, :n_seeds]
        cells = []
        for lo, hi in BANDS:
            sel = ratio[(mu >= lo) & (mu < hi)]
            sel = sel[np.isfinite(sel)]
            cells.append(f"μ in [{lo:g}, {hi:g}): {np.mean(sel):.3f}" if sel.size else "-")
        div = ds.diverged.sel(variant=v, condition=robots).values[:, :n_seeds][mu < 0.22]
        lines.append(f"{v!s:18s} " + " | ".join(cells)
                     + f" | slippery divergences {int(np.nansum(div))} of {div.size} runs")  # fmt: skip
    return lines


if __name__ == "__main__":
    if len(sys.argv) != 2 or not (Path(sys.argv[1]) / "benchmark.nc").is_file():
        sys.exit("usage: python benchmarks/benchmark_bands.py DIR (a `stickslip run benchmark --out DIR` folder)")
    print("\n".join(bands(Path(sys.argv[1]))))
