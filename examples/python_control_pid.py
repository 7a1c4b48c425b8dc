"""Design the translation PID with python-control on the robot's local model, then run it in our closed loop.

For each allocation (the phase-aware default and the plant.md mixer) this

1. builds the model the translation PID sees, u_t [V] → filtered x [m] (:func:`stickslip.interop.lti.loop_model`:
   an integrator with the allocation's gain from the phase map — for the mixer the slope ∂v/∂|V| of the
   cycle-averaged local model at 2.6 V — and the loop's delays);
2. discretises it with the controller's zero-order hold (``control.c2d``) and designs a PID for a phase margin
   (60° by default) on the discrete loop, with our PID's own discrete law: C(z) = Kp + Ki T_c z/(z − 1) +
   Kd (z − 1)/(T_c z), integral corner a quarter of the crossover, derivative time 0.25/ω_c; the crossover is
   found with ``control.stability_margins``;
3. runs those gains as a :class:`stickslip.FixedPID` in the ``translate`` scenario (x_d = 20 mm, 20 s) with
   :func:`stickslip.run_closed_loop`, and prints the IAE against the repository's PID tuned offline on the
   scenario itself (Nelder–Mead, 40 closed-loop runs) and the hand design it starts from.

Run: ``python examples/python_control_pid.py`` (about 45 s; ``--quick``: 6 s horizon, 4 tuning runs and the
phase allocation on a coarse phase map of 2.6 and 3 V and 24 relations).
Needs the extra ``stickslip[control]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import warnings
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import brentq

from stickslip import LoopSettings, PhaseAllocator, RobotParams, run_closed_loop
from stickslip.control.design import ControlDesign, default_design, make_controllers, make_identifiers
from stickslip.control.metrics import loop_metrics
from stickslip.interop.lti import local_model, loop_model, operating_point
from stickslip.studies.scenarios import SCENARIOS, run_once, run_scenario, scenario_settings


@dataclass(frozen=True)
class PIDDesign:
    """Gains [V/m, V/(m s), V s/m] and what the linear design predicts: crossover [rad/s], margins [deg, -]."""

    kp: float
    ki: float
    kd: float
    crossover: float
    phase_margin: float
    gain_margin: float


def pid_tf(kp: float, ki: float, kd: float, ts: float) -> ct.TransferFunction:
    """Our PID's discrete law (stickslip.control.controller, eq 5): Kp + Ki T_c z/(z − 1) + Kd (z − 1)/(T_c z)."""
    d = kd / ts  # over the common denominator z (z − 1):
    return ct.tf([kp + ki * ts + d, -kp - 2.0 * d, d], [1.0, -1.0, 0.0], ts)


def design_pid(G: ct.StateSpace, ts: float, phase_margin: float = 60.0, ti: float = 4.0,
               td: float = 0.25) -> PIDDesign:  # fmt: skip
    """PID for ``phase_margin`` [deg] on the plant ``G`` (continuous) sampled with a zero-order hold at ``ts``.

    Ki = Kp ω_c / ``ti``, Kd = Kp ``td`` / ω_c; Kp puts the crossover of the discrete loop at ω_c, and ω_c is
    solved for so that the loop's phase margin is ``phase_margin``.
    """
    Gd = ct.c2d(ct.tf(G), ts, "zoh")

    def gains(wc: float) -> tuple[float, float, float]:
        shape = pid_tf(1.0, wc / ti, td / wc, ts)
        z = np.exp(1j * wc * ts)
        kp = 1.0 / abs(complex(shape(z)) * complex(Gd(z)))
        return kp, kp * wc / ti, kp * td / wc

    def margins(wc: float) -> tuple[float, float, float]:
        L = pid_tf(*gains(wc), ts) * Gd
        with warnings.catch_warnings():  # its note that it evaluates the margins on the frequency response
            warnings.filterwarnings("ignore", message="stability_margins: Falling back", category=UserWarning)
            gm, pm, _, _, wgc, _ = ct.stability_margins(L)
        return float(pm), float(gm), float(wgc)

    def excess(wc: float) -> float:
        return margins(wc)[0] - phase_margin

    # the phase margin falls as the crossover rises (integrator and delay): bracket its first crossing
    grid = np.geomspace(1e-3, 0.5, 60) * (math.pi / ts)
    values = [excess(w) for w in grid]
    i = next((j for j in range(1, grid.size) if values[j - 1] > 0 >= values[j]), None)
    if i is None:
        raise ValueError(f"no crossover below the Nyquist rate has a phase margin of {phase_margin:g} deg")
    wc = brentq(excess, grid[i - 1], grid[i], xtol=1e-9)
    pm, gm, wgc = margins(wc)
    return PIDDesign(*gains(wc), crossover=wgc, phase_margin=pm, gain_margin=gm)


def main(argv: list[str] | None = None) -> dict[str, dict[str, float]]:
    """Run the example; returns {allocation: {"designed": IAE, "tuned": IAE, "hand": IAE, ...}} [m s]."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 s horizon and 4 tuning runs (a smoke test)")
    ap.add_argument("--phase-margin", type=float, default=60.0, help="phase margin of the design [deg]")
    ap.add_argument("--allocation", choices=("phase", "mixer", "both"), default="both")
    args = ap.parse_args(argv)
    if not 20.0 <= args.phase_margin <= 85.0:
        msg = f"python_control_pid: --phase-margin = {args.phase_margin:g}; allowed: 20 ... 85 deg"
        print(msg, file=sys.stderr)
        raise SystemExit(2)

    params = RobotParams()
    scenario = SCENARIOS["translate"]
    design = default_design()
    t_end, tune_evals = (6.0, 4) if args.quick else (scenario.t_end, 40)
    names = ("phase", "mixer") if args.allocation == "both" else (args.allocation,)

    # The cycle-averaged local model at the phase map's fastest entry, for the record.
    lm = local_model(params)
    op = operating_point(params)
    print(f"local model at spin ++, 3 V, psi = {op.relation:.4f} rad: forward {op.rates[0] * 1e3:.3f} mm/s, "
          f"d forward/d psi = {lm.D[3, 1] * 1e3:.3f} mm/s per rad, d yaw/d psi = {lm.D[5, 1]:.4f} 1/s")

    out: dict[str, dict[str, float]] = {}
    for name in names:
        settings = scenario_settings(scenario, params, design.ts, allocation=name)
        if args.quick and name == "phase":  # the parameter studies' coarse phase map: 2 s instead of 11 s
            settings = dataclasses.replace(settings, allocation=PhaseAllocator(voltages=(2.6, 3.0), n_relation=24))
        G = loop_model(params, settings)
        pid = design_pid(G, design.ts, args.phase_margin)
        gain = float(ct.tf(G).num[0][0][-1] / ct.tf(G).den[0][0][-2])  # K of K e^(-s tau)/s
        pair = make_controllers(design, "fixed", (pid.kp, pid.ki, pid.kd), design.fixed_r)
        res = run_once(scenario, params, settings, design, pair, t_end)
        designed = loop_metrics(res)["translation"]
        ref = run_scenario(scenario, params, design=design, t_end=t_end, tune_evals=tune_evals, settings=settings)
        tuned = ref.metrics["fixed"]["translation"]
        out[name] = {"designed": designed["iae"], "tuned": tuned["iae"], "hand": ref.hand_iae,
                     "kp": pid.kp, "ki": pid.ki, "kd": pid.kd, "crossover": pid.crossover,
                     "phase_margin": pid.phase_margin, "gain_margin": pid.gain_margin,
                     "overshoot": designed["overshoot"], "arrival_time": designed["arrival_time"]}  # fmt: skip
        tg = ref.tuning.tuned_gains
        print(f"\n[{name}] model: K = {gain * 1e3:.4g} mm/s per V, {G.nstates} states (integrator, Pade delay)")
        print(f"  design: Kp = {pid.kp:.4g} V/m, Ki = {pid.ki:.4g} V/(m s), Kd = {pid.kd:.4g} V s/m; crossover "
              f"{pid.crossover:.3g} rad/s, phase margin {pid.phase_margin:.1f} deg, gain margin "
              f"{pid.gain_margin:.3g}")
        print(f"  tuned (repository, {ref.tuning.evaluations} runs): Kp = {tg[0]:.4g}, Ki = {tg[1]:.4g}, "
              f"Kd = {tg[2]:.4g}")
        print(f"  IAE over {t_end:g} s [mm s]: python-control design {designed['iae'] * 1e3:.2f}, tuned "
              f"{tuned['iae'] * 1e3:.2f}, hand design {ref.hand_iae * 1e3:.2f}; design overshoot "
              f"{designed['overshoot'] * 100:.2f} %, arrival {designed['arrival_time']:.2f} s")
        for step in SMALL_STEPS:
            predicted, measured = small_step(params, settings, design, G, pid, step)
            out[name][f"overshoot_{step * 1e3:g}mm"] = measured
            out[name]["overshoot_predicted"] = predicted
            print(f"  step x_d = {step * 1e3:g} mm: overshoot predicted by the linear loop "
                  f"{predicted * 100:.1f} %, in our closed loop {measured * 100:.1f} %")
    return out


SMALL_STEPS = (2e-4, 5e-4, 1e-3)
"""Small steps [m] on which the linear prediction is compared with the closed loop (|Kp e| is about 3 V at
0.5 mm: larger steps saturate, and the 20 mm of ``translate`` is mostly saturated travel)."""


def small_step(params: RobotParams, settings: LoopSettings, design: ControlDesign, G: ct.StateSpace,
               pid: PIDDesign, step: float, t_end: float = 3.0) -> tuple[float, float]:  # fmt: skip
    """Overshoot (fraction of ``step``) of the linear discrete loop and of our closed loop, for a small step."""
    n = round(t_end / design.ts)
    Gd = ct.c2d(ct.tf(G), design.ts, "zoh")
    T = ct.feedback(pid_tf(pid.kp, pid.ki, pid.kd, design.ts) * Gd, 1)
    y = np.squeeze(ct.step_response(T, T=np.arange(n) * design.ts).outputs)
    pair = make_controllers(design, "fixed", (pid.kp, pid.ki, pid.kd), design.fixed_r)
    res = run_closed_loop(params, np.full(n, step), np.zeros(n), *pair, *make_identifiers(design), settings)
    return float(y.max() - 1.0), float(res.x.max() / step - 1.0)


if __name__ == "__main__":
    main()
