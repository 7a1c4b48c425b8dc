"""Where the local linear model (stickslip.interop.lti.local_model) holds: its predicted rate changes against
the phase map's, at offsets of the relation and the voltage from the operating point.

    python benchmarks/lti_validity.py

For each operating point and offset, prints the error of the linear prediction of the forward speed [mm/s] and
the yaw rate [mrad/s], and that error as a fraction of the rate's largest magnitude on the map (its scale; a
fraction of the true change would be meaningless where the slope is zero, at an extremum or by symmetry).
"""

from __future__ import annotations

import numpy as np

from stickslip import RobotParams
from stickslip.interop.lti import operating_point
from stickslip.robot.maps import phase_map

POINTS = [("++", 3.0, 1.9635), ("+-", 2.6, 0.0), ("--", 2.8, 4.0)]
DPSI = (0.01, 0.02, 0.05, 0.1, 0.2)
DV = (0.05, 0.1, 0.2)


def main() -> None:
    p = RobotParams()
    for spin, v0, psi0 in POINTS:
        op = operating_point(p, spin=spin, voltage=v0, relation=psi0)
        rel = [psi0 + s * d for d in DPSI for s in (-1, 1)]
        ds = phase_map(p, voltages=(v0,), relations=tuple(rel), spins=(spin,))
        full = phase_map(p, voltages=(v0,), spins=(spin,))
        rows = []
        for k, name, unit in ((0, "forward_speed", "mm/s"), (2, "yaw_rate", "mrad/s")):
            scale = float(np.abs(full[name].values).max())
            true = ds[name].values[0, 0] - op.rates[k]
            pred = op.jacobian[k][1] * (np.asarray(rel) - psi0)
            err = np.abs(pred - true)
            per = [max(err[2 * i], err[2 * i + 1]) for i in range(len(DPSI))]
            rows.append(f"{name} " + ", ".join(f"±{d:g} rad: {e * 1e3:.3f} {unit} ({e / scale:.1%})"
                                               for d, e in zip(DPSI, per, strict=True)))  # fmt: skip
            volts = [v0 - d for d in DV]
            dv = phase_map(p, voltages=tuple(volts), relations=(psi0,), spins=(spin,))
            true = dv[name].values[0, :, 0] - op.rates[k]
            pred = op.jacobian[k][0] * (np.asarray(volts) - v0)
            err = np.abs(pred - true)
            rows.append(f"{name} " + ", ".join(f"-{d:g} V: {e * 1e3:.3f} {unit} ({e / scale:.1%})"
                                               for d, e in zip(DV, err, strict=True)))  # fmt: skip
        print(f"({spin}, {v0} V, {psi0} rad):\n  " + "\n  ".join(rows), flush=True)


if __name__ == "__main__":
    main()
