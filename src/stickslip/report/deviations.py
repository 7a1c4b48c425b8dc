"""Every place where this implementation departs from the paper, with its reason and the measurement behind it.

One table, read by the HTML report of ``stickslip reproduce`` (:mod:`stickslip.report.html`) and printed as
Markdown for the README (``python -m stickslip.report.deviations``), so that both say the same. Each
:class:`Deviation` names what the paper does or claims, what we do or measure, why, the command that shows it,
the value recorded when the README was written, and, where the run's own outputs hold it, a function that
measures it again from a results folder (a ``stickslip reproduce`` or ``stickslip run all`` folder).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stickslip.common.atomic import read_json

__all__ = ["DEVIATIONS", "Deviation", "deviations_markdown", "measured"]

Measure = Callable[[Path], str | None]


@dataclass(frozen=True)
class Deviation:
    """One departure from the paper.

    Attributes:
        key: short identifier.
        topic: what it is about (one line).
        paper: what the paper does, or claims.
        ours: what this implementation does, or measures.
        reason: why.
        command: the command (or test) that shows it.
        recorded: the measurement as recorded in the README (with its source).
        measure: ``measure(folder)``: the same measurement taken from a results folder's own files, as text;
            None when the folder does not hold what it needs.
        kind: ``model`` (how the equations are completed), ``control`` (a design choice) or ``result`` (a
            claim of the paper this implementation does not reproduce).
    """

    key: str
    topic: str
    paper: str
    ours: str
    reason: str
    command: str
    recorded: str
    measure: Measure | None = None
    kind: str = "model"


def _json(path: Path) -> Any:
    try:
        return read_json(path)
    except (OSError, ValueError):
        return None


def _complete(folder: Path) -> bool:
    from stickslip.runs.store import folder_state

    return folder_state(folder).state == "complete"


def _g(value: Any, scale: float = 1.0, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "never"
    return f"{float(value) * scale:.{digits}g}"


def _s(value: Any) -> str:
    """A time [s] as text, 'never' for None/NaN."""
    text = _g(value)
    return text if text == "never" else f"{text} s"


def _metrics(folder: Path, name: str) -> dict | None:
    if not _complete(folder / name):
        return None
    data = _json(folder / name / "metrics.json")
    return data if isinstance(data, dict) else None


def _loop(folder: Path, name: str, loop: str, metric: str) -> tuple[Any, Any] | None:
    m = _metrics(folder, name)
    if m is None:
        return None
    try:
        return m["neural"][loop][metric], m["fixed"][loop][metric]
    except (KeyError, TypeError):
        return None


def _measure_mixer_rotation(folder: Path) -> str | None:
    """Yaw rate at the mixer's relation 0 against the phase map's best, at Table 1 and 3 V."""
    if not _complete(folder / "phase-map"):
        return None
    import numpy as np
    import xarray as xr

    with xr.open_dataset(folder / "phase-map" / "phase-map.nc", engine="scipy") as ds:
        mu = ds.mu.values
        sub = ds.yaw_rate.isel(mu=int(np.argmin(np.abs(mu - 0.36)))).isel(
            voltage=int(np.argmax(ds.voltage.values))
        )
        at_zero = float(np.max(np.abs(sub.isel(relation=0).values)))
        best = float(np.max(np.abs(sub.values)))
    rot = _loop(folder, "rotate", "rotation", "arrival_time")
    text = (
        f"phase map at μ = 0.36, 3 V: |yaw| {at_zero:.3g} rad/s at the mixer's relation 0, best {best:.3g} rad/s"
    )
    if rot is not None:
        text += f"; rotate (phase allocation) in the ±0.01 rad band for good from {_s(rot[0])} (neural)"
    return text


def _measure_eta(folder: Path) -> str | None:
    """The neural design study's worst IAE over seeds at η = 1 and at the paper's η = 0.01 (8 × the hand gains)."""
    if not _complete(folder / "neural-design"):
        return None
    import xarray as xr

    with xr.open_dataset(folder / "neural-design" / "neural-design.nc", engine="scipy") as ds:
        worst = ds.iae.max("seed")
        try:
            row = worst.sel(multiplier=8.0, method="nearest")
            ours = float(row.sel(eta=1.0, method="nearest"))
            paper = float(row.sel(eta=0.01, method="nearest"))
        except (KeyError, ValueError):
            return None
        seeds = ds.sizes.get("seed", 1)
    return (
        f"worst IAE of translate over {seeds} seed(s), K_max 8×: η = 1 {ours * 1e3:.4g} mm s, "
        f"η = 0.01 {paper * 1e3:.4g} mm s"
    )


def _measure_tuning(folder: Path) -> str | None:
    if not _complete(folder / "translate"):
        return None
    run = _json(folder / "translate" / "scenario.json") or {}
    t = run.get("tuning") or {}
    try:
        gains = ", ".join(f"{g:.4g}" for g in t["tuned_gains"])
        text = (f"translate: tuned (Kp, Ki, Kd) = ({gains}) in {t['evaluations']} runs, IAE "
                f"{t['start_iae'] * 1e3:.4g} → {t['tuned_iae'] * 1e3:.4g} mm s")  # fmt: skip
    except (KeyError, TypeError):
        return None
    iae = _loop(folder, "translate", "translation", "iae")
    return text + (f"; neural {iae[0] * 1e3:.4g} mm s" if iae and isinstance(iae[0], float) else "")


def _measure_sign(folder: Path) -> str | None:
    """The seed study (sign given): track-ramp's IAE over seeds, and how often J_m had the plant's sign."""
    if not _complete(folder / "seed-study"):
        return None
    data = _json(folder / "seed-study" / "seed-study.json") or {}
    try:
        r = data["track-ramp"]
        iae = f"{r['mean']['iae'] * 1e3:.3g} ({r['min']['iae'] * 1e3:.3g}–{r['max']['iae'] * 1e3:.3g}) mm s"
        share = r["min"]["jacobian_positive"] * 100
    except (KeyError, TypeError):
        return None
    return (
        f"sign given: track-ramp IAE {iae} over the seeds, although J_m > 0 in only {share:.0f} % of "
        "the worst seed's samples (the sign keeps the others out of the learning)"
    )


def _measure_premise(folder: Path) -> str | None:
    """Share of checks where the one-sample gain has the steady speed's sign, per sample period (premise.nc)."""
    path = folder / "identifier-check" / "premise.nc"
    if not _complete(folder / "identifier-check") or not path.is_file():
        return None
    import xarray as xr

    with xr.open_dataset(path, engine="scipy") as ds:
        parts = [f"{s}: {float(v) * 100:.1f} %" for s, v in zip(ds.sampling.values, ds.consistent_fraction.values,
                                                                strict=True)]  # fmt: skip
    return "one-sample gain with the steady speed's sign: " + ", ".join(parts)


def _measure_low_friction(folder: Path) -> str | None:
    arr = _loop(folder, "rotate-low-friction", "rotation", "arrival_time")
    sse = _loop(folder, "rotate-low-friction", "rotation", "steady_state_error")
    if arr is None or sse is None:
        return None
    return (f"in the ±0.01 rad band for good from {_s(arr[0])} / {_s(arr[1])} (neural / fixed); "
            "steady-state error "
            f"{_g(sse[0])} / {_g(sse[1])} rad")  # fmt: skip


def _measure_goto(folder: Path) -> str | None:
    m = _metrics(folder, "goto")
    if m is None:
        return None
    try:
        n, f = m["neural"]["path"], m["fixed"]["path"]
        text = (
            f"within 0.5 mm of the goal for good from {_s(n['time_within_0.5mm'])} / "
            f"{_s(f['time_within_0.5mm'])} (neural / fixed); final distance {_g(n['final_distance'], 1e3)} / "
            f"{_g(f['final_distance'], 1e3)} mm"
        )
        if n.get("plan_time") is not None:  # planned and tracked (results of 0.5.3 on)
            text += (f"; complete at {_s(n['completion_time'])} / {_s(f['completion_time'])}, the plan's "
                     f"minimum {_s(n['plan_time'])}")  # fmt: skip
        return text
    except (KeyError, TypeError):
        return None


def _measure_paths(folder: Path) -> str | None:
    parts = []
    for name in ("square", "circle"):
        m = _metrics(folder, name)
        try:
            n, f = m["neural"]["path"]["cross_track_rms"], m["fixed"]["path"]["cross_track_rms"]  # type: ignore[index]
        except (KeyError, TypeError):
            continue
        over = [m[c]["path"].get("time_over_plan") for c in ("neural", "fixed")]  # type: ignore[index]
        took = f", {_g(over[0])} / {_g(over[1])} × its plan's minimum time" if None not in over else ""
        parts.append(f"{name} {_g(n, 1e3)} / {_g(f, 1e3)} mm{took}")
    return ("RMS cross-track error (neural / fixed): " + ", ".join(parts)) if parts else None


def _measure_benchmark(folder: Path) -> str | None:
    if not _complete(folder / "benchmark"):
        return None
    s = _json(folder / "benchmark" / "summary.json") or {}
    rec = _json(folder / "benchmark" / "benchmark.json") or {}
    try:
        n = s["neural"]
        size = f"{rec['options']['robots']} robots × {rec['options']['seeds']} seed(s)"
        return (
            f"{size}: neural IAE / robust PID mean {n['iae_ratio_mean']:.3f}, worst {n['iae_ratio_worst']:.3f}, "
            f"{n['divergences']} divergences; oracle PID mean {s['oracle_pid']['iae_ratio_mean']:.3f}"
        )
    except (KeyError, TypeError):
        return None


def _measure_siso(folder: Path) -> str | None:
    if not _complete(folder / "siso-suite"):
        return None
    data = _json(folder / "siso-suite" / "siso-suite.json") or {}
    parts = []
    for plant, rec in (data.get("plants") or {}).items():
        try:
            frozen, learning = rec["frozen"]["rmse_late"], rec["learning"]["rmse_late"]
        except (KeyError, TypeError):
            continue
        parts.append(f"{plant} {100 * (learning / frozen - 1):+.0f} %")
    return ("late RMSE, learning against frozen: " + ", ".join(parts)) if parts else None


DEVIATIONS: tuple[Deviation, ...] = (
    Deviation(
        "eq19-half",
        "Eq 19's two “½” factors",
        "eq 19 multiplies f_ax and f_cx by ½",
        "read as l/2 (the legs' arm), as spec plant.md §1.4 does",
        "½ has no unit of length: the moment would not be a torque",
        "tests/test_plant.py (reference results T1–T13)",
        "every reference result T1–T13 of plant.md met",
    ),
    Deviation(
        "normal-new-angles",
        "Motor angles in the friction update",
        "gives no integration scheme",
        "the normal forces of the friction update use the motors' vertical forces at the new motor angles",
        "with the old angles the 3 V speed moved by 1.3 % between Δt = 2e-5 and 2.5e-6 s "
        "(plant.md T12 asks 0.1 %)",
        "python benchmarks/reference_results.py",
        "0.003 % over the same Δt range; T6 3.422 mm/s (README, 2026-12-15)",
    ),
    Deviation(
        "study-ranges",
        "Ranges of the parameter studies",
        "§5 varies mass, actuator location and base length (ranges not all given)",
        "M 5–12 g, eccentrics 0.5–1.5 × Table 1, d1 0–12.5 mm, l 30–80 mm",
        "the model holds only while the robot keeps its weight on the ground at 3 V and the motors stay inside "
        "the triangle of legs",
        "stickslip run mass actuator-location base-length --out DIR",
        "at 1.5 × eccentrics the motors' vertical force is 97 % of M g",
    ),
    Deviation(
        "motion-map-averaging",
        "Motion with unequal motor speeds",
        "speeds at constant voltages, read from single runs",
        "averaged over whole beat periods (2–20 s, Hann window)",
        "two motors at different speeds drift through every phase relation, and the motion depends on it",
        "stickslip run motion-map --out DIR",
        "0.2 V off the translation diagonal the long-run speed falls from 3.4 to about 1 mm/s",
    ),
    Deviation(
        "phase-allocation",
        "Allocation of the two loops' outputs to the motors",
        "gives no allocation of the two loops' outputs to the two motors",
        "a phase-aware allocator that picks a phase-map entry (spin, |V|, relation ψ) and steers ψ to it",
        "the natural mixer of plant.md §1.6 leaves the relation at 0, where V_e = V_d does not rotate the robot "
        "at μ = 0.36",
        "stickslip run rotate --opt allocation=mixer --out DIR; stickslip run phase-map --out DIR",
        "mixer: φ stays below 1e-3 rad; seed study translate IAE 61.0 (mixer) against 32.6 mm s",
        _measure_mixer_rotation,
        "control",
    ),
    Deviation(
        "full-chain-rule",
        "Learning law of the self-tuning PID",
        "eqs 12–15 as printed",
        "the full chain rule through ∂u/∂K and f′ (eqs 10–16), checked against finite differences",
        "spec control.md: the printed eqs drop ∂u/∂K = [e, Σe, Δe] and f′",
        "tests/test_controller.py",
        "gradients equal finite differences (test)",
        kind="control",
    ),
    Deviation(
        "eta-and-scales",
        "Learning rate and gain scale of the translation PID",
        "η = 0.01; gains and input scales not given",
        "inputs normalised (1 mm, 0.01 rad), K = K_max (1 + o)/2 with K_max 8 × a hand design, "
        "η = 1 (rotation 0.01)",
        "chosen by the design study on translate; `--opt design=paper` runs the paper's η",
        "stickslip run neural-design --out DIR",
        "worst IAE over 5 seeds 33.32 mm s at 8 ×, 33.29–33.63 for any η, frozen 33.59",
        _measure_eta,
        "control",
    ),
    Deviation(
        "jacobian-sign",
        "Sign of the plant gain",
        "learns through the identifier's Jacobian alone",
        "both neural PIDs are told that a larger command moves the robot further (jacobian_sign = 1)",
        "without it the identifier returns a Jacobian of the wrong sign for whole runs and the gains collapse",
        "stickslip run seed-study --opt jacobian_sign=0 --out DIR",
        "track-ramp IAE 59.8 (0.82–294) without the sign against 1.06 (0.82–1.49) mm s with it",
        _measure_sign,
        "control",
    ),
    Deviation(
        "eq16-premise",
        "The plant gain that eq 16 learns through",
        "learns through the one-step Jacobian ∂y(k+1)/∂u(k); no sample period given",
        "at the scenarios' 10 ms the one-sample gain has no reliable sign; sampling every two motor revolutions "
        "(--opt cycles=2) gives it one",
        "the effect of a step on the next filtered sample depends on the motor's phase within a revolution",
        "stickslip run identifier-check --out DIR",
        "consistent 76.7 % at 10 ms, 79.5 % at one revolution, 98.3 % at two (README)",
        _measure_premise,
        "result",
    ),
    Deviation(
        "identifier",
        "Neural identifier",
        "an MLP predicting the next output",
        "a residual model x̂(k+1) = x̄(k) + Δ̂ with u(k), u(k−1) and two increments, 8 hidden units, η = 0.05",
        "the position is an integral of the motion: predicting its increment is what the network can learn",
        "stickslip run identifier-check --out DIR",
        "the plant's one-step ∂x̄/∂u changes sign along a run (35 % positive on translate, mixer)",
        kind="control",
    ),
    Deviation(
        "sampling-and-filter",
        "Controller period and measurement",
        "no period and no filter given",
        "T_c = 10 ms with zero-order hold; x, φ averaged over the last motor period",
        "x ripples at the motor frequency (0.26 mm peak-to-peak at 3 V, plant.md T13)",
        "stickslip run translate --opt ts=0.005 --out DIR",
        "20 s closed loop in 0.147–0.150 s wall",
        kind="control",
    ),
    Deviation(
        "fixed-pid",
        "The fixed PID it is compared with",
        "a conventional PID cannot be used on this highly nonlinear plant (§1)",
        "the same law with fixed gains, tuned offline per scenario (Nelder–Mead, 40 runs from the hand design), "
        "controls it as well as the neural PID (the fair benchmark tunes once on the nominal robot)",
        "the paper shows no fixed PID; the strongest one we could tune is the honest comparison",
        "stickslip run translate --out DIR; stickslip run benchmark --out DIR",
        "translate: neural 32.6, tuned fixed 32.9, hand design 36.9 mm s",
        _measure_tuning,
        "result",
    ),
    Deviation(
        "low-friction-rotation",
        "Rotation on a slippery floor",
        "rotates the robot to φ_d = 0.2 rad (Figs 16–19) and answers changing environments (§1)",
        "rotate 0.2 rad at μ = 0.1 never holds ±0.005 rad",
        "the steady phase map stops describing a change of entry on this floor (φ jumps 0.09 rad in 40 ms)",
        "stickslip run rotate-low-friction --out DIR",
        "never in the band; steady-state error 0.018 / 0.012 rad (neural / fixed)",
        _measure_low_friction,
        "result",
    ),
    Deviation(
        "goto",
        "Reaching a point and heading",
        "several specific paths are followed",
        "goto (15 mm, 10 mm, 0) is not within 0.5 mm of the goal by 10 s",
        "the fastest turn on the spot without drift is 0.103 rad/s: turning to the goal and back takes 11.4 s "
        "alone, and the planner's minimum is 14.0 s",
        "stickslip run goto --out DIR",
        "complete at 15.3 / 16.1 s (neural / fixed), the plan's minimum 14.0 s",
        _measure_goto,
        "result",
    ),
    Deviation(
        "paths",
        "Following a square and a circle",
        "paths followed closely",
        "RMS cross-track error 0.13-0.18 mm, but 1.1-2.1 times the plan's minimum time to complete",
        "the robots turn slower than the plan while they hold their position, and the plan waits for them",
        "stickslip run square circle --out DIR",
        "square 0.180 / 0.162 mm, 2.01 / 1.14 ×; circle 0.128 / 0.0328 mm, 2.12 / 1.23 × (neural / fixed)",
        _measure_paths,
        "result",
    ),
    Deviation(
        "benchmark",
        "The neural PID against fixed PIDs on robots it does not know",
        "adaptation makes the neural PID better than a fixed PID when the robot changes",
        "designed on the nominal robot, neither neural design beats the robust PID on average or at worst",
        "the gains matter little here (the per-robot oracle is only 7.5 % better); "
        "the nominal phase map fails first",
        "stickslip run benchmark --out DIR",
        "64 robots × 3 seeds: neural mean 1.010, worst 2.130, 11 divergences; oracle 0.925",
        _measure_benchmark,
        "result",
    ),
    Deviation(
        "siso",
        "The self-tuning PID on SISO plants",
        "the controller applies to any type of system",
        "learning does not lower the late tracking error against the frozen network on three SISO plants",
        "on a sinusoid Σe is a quarter period behind e, so the integral gain's gradient averages to about zero",
        "stickslip run siso-suite --out DIR",
        "late RMSE +6 %, +0 %, +5 % (target −30 %)",
        _measure_siso,
        "result",
    ),
)
"""Every deviation from the paper; ``kind``: a model completion, a control choice or a claim not reproduced."""


def measured(dev: Deviation, folder: str | Path | None) -> str | None:
    """``dev``'s measurement from ``folder``'s own outputs, or None (no folder, missing or unreadable files)."""
    if folder is None or dev.measure is None:
        return None
    try:
        return dev.measure(Path(folder))
    except Exception:  # a folder of another version, a half-written file: the recorded value stands
        return None


def deviations_markdown(folder: str | Path | None = None) -> str:
    """The deviations as a Markdown table (the README's); with ``folder``, measured again from its outputs."""
    rows = ["| topic | paper | here | why | shown by | measured |", "|---|---|---|---|---|---|"]
    for d in DEVIATIONS:
        value = measured(d, folder) or d.recorded
        cells = [d.topic, d.paper, d.ours, d.reason, f"`{d.command}`", value]
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows)


if __name__ == "__main__":  # pragma: no cover
    import sys

    print(deviations_markdown(sys.argv[1] if len(sys.argv) > 1 else None))
