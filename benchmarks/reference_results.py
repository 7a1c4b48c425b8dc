"""Print the plant's measured values next to the reference results of spec plant.md §3 (T2–T13).

    python benchmarks/reference_results.py

The tests (tests/test_plant.py) assert these with the spec's tolerances; this prints the numbers themselves.
"""

from __future__ import annotations

from stickslip import RobotParams, motor_speed, ripple, simulate, steady_rates


def forward(params: RobotParams, **drive: tuple[float, float]) -> float:
    return steady_rates(simulate(params, t_end=1.3, **drive)).forward * 1e3


def yaw(params: RobotParams, t_end: float = 1.3, **drive: tuple[float, float]) -> float:
    return steady_rates(simulate(params, t_end=t_end, **drive)).phidot


def main() -> None:
    p = RobotParams()
    print("T2  Omega(1, 2, 3 V) [rad/s]:", [round(float(motor_speed(v)), 2) for v in (1.0, 2.0, 3.0)])
    print(f"T6  translation at 3 V: {forward(p, voltages=(3.0, -3.0)):.3f} mm/s (spec 3.42)")
    volts = (1.9, 2.0, 2.1, 2.2, 2.3, 2.4, 2.5, 2.6, 2.7, 2.8, 2.9, 3.0)
    print("T7  speed map [mm/s]:", [round(forward(p, voltages=(v, -v)), 2) for v in volts])
    rates = [round(yaw(p, omegas=(w, w)), 3) for w in (160.0, 180.0, 190.0, 200.0)]
    print(f"T8  yaw at 160/180/190/200 rad/s: {rates} rad/s (spec 0 / 0.11 / 0.32 / 0.55)")
    print(f"T8  yaw at 3 V, mu = 0.1: {yaw(p.replace(mu=0.1), voltages=(3.0, 3.0)):.3f} rad/s (spec 0.82)")
    print(f"T8  yaw at (3, -1.5) V: {yaw(p, t_end=3.0, voltages=(3.0, -1.5)):.4f} rad/s (spec 0.0085)")
    print(f"T9  455.6 rad/s: {forward(p, omegas=(455.6, -455.6)):.1f} mm/s (spec 87), "
          f"rotation mode {yaw(p, omegas=(455.6, 455.6)):.2f} rad/s (spec 4.7)")  # fmt: skip
    mus = (0.05, 0.1, 0.2, 0.3, 0.36, 0.5, 0.7, 0.9)
    print(
        "T10 mu sweep, 455.6 rad/s [mm/s]:",
        [round(forward(p.replace(mu=m), omegas=(455.6, -455.6)), 1) for m in mus],
    )
    print("T10 mu sweep, 3 V [mm/s]:", [round(forward(p.replace(mu=m), voltages=(3.0, -3.0)), 2) for m in mus])
    ks = (1e2, 1e3, 1e4, 7.25e4, 1e5, 1e6)
    print("T11 k sweep, 3 V [mm/s]:", [round(forward(p.replace(k=k), voltages=(3.0, -3.0)), 2) for k in ks])
    print(
        "T11 k sweep, 455.6 rad/s [mm/s]:", [round(forward(p.replace(k=k), omegas=(455.6, -455.6)), 1) for k in ks]
    )
    coarse = forward(p, voltages=(3.0, -3.0), dt=2e-5)
    fine = forward(p, voltages=(3.0, -3.0), dt=2.5e-6)
    print(f"T12 3 V speed at dt = 2e-5 / 2.5e-6 s: {coarse:.5f} / {fine:.5f} mm/s ({abs(coarse / fine - 1):.1e})")
    p2p, freq = ripple(simulate(p, voltages=(3.0, -3.0), t_end=1.3, record_every=1))
    print(f"T13 ripple of x at 3 V: {p2p * 1e3:.3f} mm peak-to-peak at {freq:.1f} Hz (spec 0.26 mm, 24.6 Hz)")


if __name__ == "__main__":
    main()
