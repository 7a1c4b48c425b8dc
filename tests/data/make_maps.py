"""Compute the maps the tests share ahead of time, into tests/data/maps (see tests/helpers.py SEEDED_MAPS).

    python -m tests.data.make_maps

Run it after a change to the code that computes a map (the unit test of the seeds says when): it removes the
old files and writes the phase map of each robot of :func:`tests.helpers.seeded_map_robots` and the motion map
behind the nominal robot's motion primitives, in the maps' disk-cache format (one file each, a few tens of kB).
"""

from __future__ import annotations

import os

from tests.helpers import SEEDED_MAPS, seeded_map_robots


def main() -> None:
    SEEDED_MAPS.mkdir(parents=True, exist_ok=True)
    for old in SEEDED_MAPS.glob("*.nc"):
        old.unlink()
    os.environ["STICKSLIP_CACHE_DIR"] = str(SEEDED_MAPS)  # read when a map is kept, so set before
    from stickslip.control.allocation import primitives
    from stickslip.robot.maps import cached_phase_map
    from stickslip.robot.params import RobotParams

    for name, robot in seeded_map_robots().items():
        cached_phase_map(robot)
        print(f"phase map of {name}")
    primitives(RobotParams())
    print("motion map of the nominal robot's primitives")
    for path in sorted(SEEDED_MAPS.glob("*.nc")):
        print(f"  {path.name}: {path.stat().st_size / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
