"""The SISO suite experiment (issue 9, item 6): ``stickslip run siso-suite --out DIR``.

Runs :func:`stickslip.studies.siso_learning.siso_suite` and writes ``siso-suite.nc`` (every run's signals and
scores), ``siso-suite.json`` (the table, :func:`~stickslip.studies.siso_learning.suite_table`) and one figure per
plant, ``siso-suite_<plant>.png``. No robot is simulated, so no ``--set`` of a robot parameter applies.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from stickslip.common.atomic import write_json, write_netcdf
from stickslip.control.estimators import ESTIMATORS
from stickslip.plots import figures as plots
from stickslip.robot.params import RobotParams
from stickslip.runs.experiment import Context, Option, register
from stickslip.studies.siso_learning import ID_CONFIG, PID_CONFIG, siso_suite, suite_table, with_estimator
from stickslip.studies.siso_plants import PLANTS

__all__ = ["run_siso_suite"]

_NO_ROBOT = {f.name: "runs SISO benchmark plants, not the robot" for f in dataclasses.fields(RobotParams)}


@register(
    "siso-suite",
    "neural PID on three SISO plants (Narendra, time-varying, 3x gain step): frozen vs learning vs tuned PID",
    figures="(SISO plants)",
    fixes=_NO_ROBOT,
    quick_in_options=True,
    plant=Option("all", "which plant", choices=("all", *PLANTS)),
    samples=Option(3000, "samples per run", low=300, high=1_000_000, quick=600),
    seeds=Option(5, "seeds of the network and identifier (mean reported)", low=1, high=100, quick=1),
    eta=Option(PID_CONFIG.eta, "learning rate of the learning network", low=0.0, high=10.0),
    gain_scale=Option(1.0, "multiplier on the network's K_max (README design: 1)", low=0.01, high=1000.0),
    jacobian_sign=Option(0, "known sign of dy/du the learning may use (0: unknown, as designed)", low=0, high=1),
    estimator=Option(
        "neural",
        "the identifier's estimator of the plant gain (neural: the README's network; mfac, "
        "rls: start phi0 = 1, sign +1)",
        choices=ESTIMATORS,
    ),
    tune_evals=Option(80, "closed-loop runs of the offline PID tuning per plant", low=1, high=10_000, quick=15),
)
def run_siso_suite(ctx: Context) -> list[Path]:
    """Run the suite, write NetCDF, JSON and a figure per plant, and print the table."""
    o = ctx.options
    plants = tuple(PLANTS) if o["plant"] == "all" else (str(o["plant"]),)
    g = float(o["gain_scale"])
    cfg = dataclasses.replace(
        PID_CONFIG, kp_max=PID_CONFIG.kp_max * g, ki_max=PID_CONFIG.ki_max * g, kd_max=PID_CONFIG.kd_max * g,
        jacobian_sign=int(o["jacobian_sign"]),
    )  # fmt: skip
    ds = siso_suite(
        plants, n=int(o["samples"]), seeds=int(o["seeds"]), eta=float(o["eta"]), tune_evals=int(o["tune_evals"]),
        pid_config=cfg, id_config=with_estimator(ID_CONFIG, str(o["estimator"])),
        progress=lambda name: print(f"    {name} ...", flush=True),
    )  # fmt: skip
    ds.attrs["gain_scale"] = g
    ds.attrs["estimator"] = str(o["estimator"])
    ds.attrs["jacobian_sign"] = int(o["jacobian_sign"])
    table = suite_table(ds)
    table["settings"].update(gain_scale=g, jacobian_sign=int(o["jacobian_sign"]), estimator=str(o["estimator"]))
    print("    plant         RMSE late: frozen / learning / tuned   change vs frozen   learning / tuned")
    for p, r in table["plants"].items():
        print(
            f"    {p:<13} {r['frozen']['rmse_late']:.4f} / {r['learning']['rmse_late']:.4f} / "
            f"{r['tuned']['rmse_late']:.4f}   {-r['late_reduction_vs_frozen']:+.0%} "
            f"({'met' if r['target_reduction_met'] else 'not met'})   {r['late_ratio_to_tuned']:.2f} "
            f"({'met' if r['target_within_tuned_met'] else 'not met'})"
        )
    paths = [
        write_netcdf(ds, ctx.out / "siso-suite.nc"),
        write_json(ctx.out / "siso-suite.json", table),
    ]
    for p in plants:
        paths.append(plots.save(plots.siso_suite_plant(ds, p), ctx.out / f"siso-suite_{p}.png"))
    return paths
