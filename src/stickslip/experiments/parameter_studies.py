"""Open-loop parameter studies of the paper's §3-1 and §5: one robot parameter varied at a time.

The paper (§5) investigated "the effects of the base spring, friction coefficient, robot mass, location of
actuators, and base length"; §3-1 shows the first two (Figs 5–7 for the leg stiffness k, Figs 8–10 for μ). Six
studies share one implementation, defined by the table :data:`STUDIES`:

=====================  ==============  =========================================================  ===========
experiment             swept           values                                                      paper
=====================  ==============  =========================================================  ===========
``leg-stiffness``      k               10² … 10⁶ N/m                                              Figs 5–7
``friction``           μ               0.05 … 0.9                                                 Figs 8–10
``mass``               M               5 … 12 g                                                   §5
``actuator-location``  d1              0 … 12.5 mm                                                §5
``base-length``        l               30 … 80 mm                                                 §5
``eccentric-mass``     m_e = m_d       0.5 … 1.5 × Table 1 (0.45 … 1.35 g)                        (new)
``eccentric-radius``   r_e = r_d       0.5 … 1.5 × Table 1 (0.53 … 1.59 mm)                       (new)
=====================  ==============  =========================================================  ===========

Each study drives the robot in translation (V_e = −V_d) at two operating points, the paper's 455.6 rad/s (set
directly: eq 20 cannot reach it below 3 V, plant.md §2.3) and the ±3 V limit of the real motors, and records
X, Y and φ against time and the steady rates for every value (:func:`sweep`). The five studies of §5 also
reduce, for every value, the phase map of that robot (:func:`stickslip.robot.maps.phase_map`: steady rates against
the motors' phase relation ψ, four spins, several voltages) to its best forward and backward speed and its
best |yaw rate|, with the (spin, voltage, ψ) where each occurs (:func:`phase_map_sweep`). ``--opt relations``
sets the phase map's ψ grid (24 points by default, coarser than the phase-map experiment's 48 so that a study
runs in seconds; 0 turns the maps off, the default for ``leg-stiffness`` and ``friction``, whose μ dependence
the ``phase-map`` experiment already shows); ``--opt map_voltages=full`` uses the phase map's five voltages
instead of 2.6 and 3.0 V.

Every study varies one parameter with the others at Table 1 (or ``--set``). In particular the yaw inertia I is
not scaled with M or l (it is a field of its own, ``--set I=…``), and M is the total mass, so a heavier
eccentric does not make the robot heavier. The value ranges (why each, in :data:`STUDIES`) stay where the model
holds: the robot keeps ground contact at 3 V (the motors' vertical force 2 m r ω² stays below M g) and the
motors sit within the triangle of legs (d1 ≤ l/3). Every value is checked against the stability limit before
any work (``Experiment.check`` through ``variants``): the fastest leg mode at Table 1 is the yaw mode
√(k l²/I), so a longer base lowers the limit (``base-length --set k=1e7`` is refused at l = 80 mm) while a
lighter robot does not, within the mass study (the translation mode √(3k/M) is faster only below M = 3I/l² =
1.7 g).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict

import numba
import numpy as np
import xarray as xr

from stickslip.common.atomic import write_netcdf
from stickslip.common.budget import format_bytes, memory_limit
from stickslip.common.validation import ParameterError, short
from stickslip.plots import figures as plots
from stickslip.robot.analysis import steady_rates
from stickslip.robot.maps import PHASE_MAP_VOLTAGES, SPINS, phase_map
from stickslip.robot.params import RobotParams
from stickslip.robot.plant import PLANT_DT
from stickslip.robot.plausibility import MOTOR_SPEED, UNLOADED, allowing
from stickslip.robot.simulation import BYTES_PER_SAMPLE, check_stable, simulate
from stickslip.runs.experiment import Context, Estimate, Option, register

__all__ = [
    "DRIVES",
    "K_VALUES",
    "MAP_VOLTAGES",
    "MU_VALUES",
    "STUDIES",
    "Drive",
    "Study",
    "best_rates",
    "phase_map_sweep",
    "sweep",
]


class Drive(TypedDict, total=False):
    """An operating point: the keyword argument of :func:`~stickslip.simulate` that sets the drive (one of the
    two)."""

    voltages: tuple[float, float]
    omegas: tuple[float, float]


DRIVES: dict[str, Drive] = {
    "455.6 rad/s": {"omegas": (455.6, -455.6)},
    "3 V": {"voltages": (3.0, -3.0)},
}
"""Translation operating points: name -> keyword arguments of :func:`~stickslip.simulate`."""
INTENDED = {"455.6 rad/s": (MOTOR_SPEED, UNLOADED)}
"""Plausibility warnings silenced on purpose per drive: the paper sets 455.6 rad/s directly (beyond eq 20)."""

_T1 = RobotParams()
K_VALUES = (1e2, 1e3, 1e4, 72_509.185, 1e5, 1e6)
"""Leg stiffnesses [N/m] of the k sweep (plant.md T11; 72 509 N/m is Table 1)."""
MU_VALUES = (0.05, 0.1, 0.2, 0.3, 0.36, 0.5, 0.7, 0.9)
"""Friction coefficients of the μ sweep (plant.md T10; 0.36 is Table 1)."""
_FACTORS = (0.5, 0.75, 0.875, 1.0, 1.125, 1.25, 1.5)
"""Scalings of Table 1's eccentric mass and radius: the same for both studies, so that they can be compared."""

MAP_VOLTAGES = {"coarse": (2.6, 3.0), "full": PHASE_MAP_VOLTAGES}
"""Motor voltage magnitudes [V] of the studies' phase maps (``--opt map_voltages``). At Table 1 every extreme
of the full map (best forward and backward speed, best |yaw rate|) is at 3 V."""


@dataclass(frozen=True)
class Study:
    """One parameter study: which RobotParams fields it sets, to which values, and how to show them.

    Attributes:
        name: experiment name (``stickslip run NAME``).
        dim: name of the swept coordinate in the Dataset (a field name when one field is swept).
        fields: RobotParams fields set to each value (two for the eccentric studies: both motors).
        values: the swept values, in SI units (``unit``), Table 1's among them.
        quick: the values of ``--quick`` (three, Table 1's among them).
        unit: SI unit of the values ("1" for none).
        long_name: description of the coordinate.
        symbol: label in figures.
        log: plot the values on a log axis.
        paper: the paper's figures or section.
        why: why this range (shown in ``stickslip list`` and the README).
        relations: default ψ grid of the phase-map summary (0: off).
    """

    name: str
    dim: str
    fields: tuple[str, ...]
    values: tuple[float, ...]
    quick: tuple[float, ...]
    unit: str
    long_name: str
    symbol: str
    log: bool
    paper: str
    why: str
    relations: int = 24

    @property
    def range_text(self) -> str:
        """The swept range, e.g. ``0.005 ... 0.012 kg``."""
        unit = "" if self.unit == "1" else f" {self.unit}"
        return f"{short(min(self.values))} ... {short(max(self.values))}{unit}"

    def variant(self, params: RobotParams, value: float) -> RobotParams:
        """``params`` with every swept field set to ``value`` (validated)."""
        return dataclasses.replace(params, **{f: float(value) for f in self.fields})


def _scaled(field: str) -> tuple[float, ...]:
    return tuple(f * getattr(_T1, field) for f in _FACTORS)


STUDIES: dict[str, Study] = {
    s.name: s
    for s in (
        Study("leg-stiffness", "k", ("k",), K_VALUES, (1e2, 1e4, 1e5), "N/m", "leg tangential stiffness", "k",
              True, "Figs 5-7", "the paper's decades around Table 1's 72 509 N/m (plant.md T11)", relations=0),
        Study("friction", "mu", ("mu",), MU_VALUES, (0.05, 0.2, 0.36, 0.7), "1", "Coulomb friction coefficient",
              "μ", False, "Figs 8-10", "from ice-like to rubber-like floors around Table 1's 0.36 (plant.md T10)",
              relations=0),
        Study("mass", "M", ("M",), (5e-3, 6e-3, 7.2e-3, 8e-3, 9e-3, 10e-3, 12e-3), (5e-3, 7.2e-3, 12e-3), "kg",
              "total mass of the robot", "M", False, "§5",
              "from just above 4.7 g, below which the motors' vertical force at 3 V (2 x 0.0229 N) lifts the "
              "robot off the ground, to 12 g, where it no longer moves within 3 V; I is kept at Table 1"),
        Study("actuator-location", "d1", ("d1",), (0.0, 2.5e-3, 5e-3, 7.5e-3, 10e-3, 12.5e-3),
              (0.0, 10e-3, 12.5e-3), "m", "lateral offset of each motor from the centre line", "d1", False, "§5",
              "from both motors on the centre line to 12.5 mm, just inside l/3 = 13.3 mm, where the triangle of "
              "legs is l/3 wide at the motors' x = 0"),
        Study("base-length", "l", ("l",), (0.03, 0.035, 0.04, 0.05, 0.06, 0.08), (0.03, 0.04, 0.08), "m",
              "side of the equilateral triangle of legs", "l", False, "§5",
              "from 30 mm = 3 d1, where the motors reach the triangle's sides, to 2 x Table 1's 40 mm; I is kept "
              "at Table 1"),
        Study("eccentric-mass", "m_ecc", ("m_e", "m_d"), _scaled("m_e"), _scaled("m_e")[::3], "kg",
              "eccentric mass of each motor, m_e = m_d", "m_e = m_d", False, "(new)",
              "0.5 ... 1.5 x Table 1's 0.9 g: at 1.5 x the motors' vertical force at 3 V is 97 % of the weight "
              "M g, beyond it the robot would leave the ground"),
        Study("eccentric-radius", "r_ecc", ("r_e", "r_d"), _scaled("r_e"), _scaled("r_e")[::3], "m",
              "eccentricity of each motor, r_e = r_d", "r_e = r_d", False, "(new)",
              "0.5 ... 1.5 x Table 1's 1.061 mm, the same factors as eccentric-mass (only m r enters the model, "
              "F = m r omega^2)"),
    )
}  # fmt: skip
"""The parameter studies by experiment name, in the order they are registered."""


def sweep(
    params: RobotParams,
    name: str,
    values: Sequence[float],
    *,
    fields: Sequence[str] | None = None,
    duration: float = 2.0,
    record_interval: float = 2e-4,
    phases: tuple[float, float] = (0.0, 0.0),
    drives: dict[str, Drive] = DRIVES,
    t_steady: float = 0.3,
    max_memory: float | None = None,
) -> xr.Dataset:
    """Simulate every (drive, value) case; returns trajectories (drive, value, t) and steady rates.

    ``name`` is the swept coordinate and, unless ``fields`` (RobotParams fields set to each value) is given,
    the swept RobotParams field; ``duration`` [s] of each run; trajectories are recorded every
    ``record_interval`` [s]; steady rates are means over whole motor periods after ``t_steady`` [s]. Every case
    is checked against the stability limit, and the whole sweep against the memory limit ``max_memory``
    [bytes] (default ``$STICKSLIP_MEMORY_LIMIT`` or 4 GiB), before any case runs.
    """
    dt = PLANT_DT
    fields = tuple(fields) if fields is not None else (name,)
    record_every = max(1, round(record_interval / dt))
    n_rec = round(duration / dt) // record_every + 1
    cases = [dataclasses.replace(params, **{f: float(v) for f in fields}) for v in values]
    for value, p in zip(values, cases, strict=True):
        check_stable(p, dt, where=f" at {name} = {value:g}")
    need = sweep_memory(len(drives) * len(values), duration, record_interval)
    limit = memory_limit(max_memory)
    if need > limit:
        raise ParameterError(
            f"record_interval = {record_interval:g} s would keep about {format_bytes(need)} for "
            f"{len(drives) * len(values)} runs of {duration:g} s (limit {format_bytes(limit)}); allowed: a longer "
            "record_interval or a shorter duration"
        )
    traj = {sig: np.empty((len(drives), len(values), n_rec)) for sig in ("X", "Y", "phi", "x")}
    rates = {r: np.empty((len(drives), len(values))) for r in ("speed", "lateral_rate", "yaw_rate")}
    t = np.arange(n_rec) * (record_every * dt)
    for i, (drive_name, drive) in enumerate(drives.items()):
        for j, p in enumerate(cases):
            with allowing(*INTENDED.get(drive_name, ())):
                r = simulate(p, t_end=duration, dt=dt, phases=phases, record_every=record_every, **drive)
            for sig in traj:
                traj[sig][i, j] = getattr(r, sig)
            sr = steady_rates(r, t_start=t_steady)
            rates["speed"][i, j] = sr.forward
            rates["lateral_rate"][i, j] = sr.Ydot
            rates["yaw_rate"][i, j] = sr.phidot
    dims3 = ("drive", name, "t")
    dims2 = ("drive", name)
    ds = xr.Dataset(
        {
            "X": (dims3, traj["X"], {"units": "m", "long_name": "world x position"}),
            "Y": (dims3, traj["Y"], {"units": "m", "long_name": "world y position"}),
            "phi": (dims3, traj["phi"], {"units": "rad", "long_name": "yaw angle"}),
            "x": (dims3, traj["x"], {"units": "m", "long_name": "body-axis displacement (eq 21)"}),
            "speed": (dims2, rates["speed"], {"units": "m/s", "long_name": "steady forward speed"}),
            "lateral_rate": (dims2, rates["lateral_rate"], {"units": "m/s", "long_name": "steady dY/dt"}),
            "yaw_rate": (dims2, rates["yaw_rate"], {"units": "rad/s", "long_name": "steady yaw rate"}),
        },
        coords={
            "drive": ("drive", list(drives), {"long_name": "operating point (translation, V_e = -V_d)"}),
            name: (name, np.asarray(values, dtype=float), _coord_attrs(name, fields)),
            "t": ("t", t, {"units": "s", "long_name": "time"}),
        },
        attrs={
            "swept": name,
            "swept_fields": " ".join(fields),
            "phase_mismatch": phases[1] - phases[0],
            "dt": dt,
            "t_steady": t_steady,
            **{f"param_{f}": v for f, v in dataclasses.asdict(params).items() if f not in fields},
        },
    )
    return ds


def _coord_attrs(name: str, fields: Sequence[str]) -> dict[str, str]:
    """Units, description, figure symbol and axis scale of a swept coordinate (from :data:`STUDIES`)."""
    study = next((s for s in STUDIES.values() if s.dim == name and s.fields == tuple(fields)), None)
    if study is None:
        return {"long_name": name, "symbol": name, "scale": "linear"}
    return {"units": study.unit, "long_name": study.long_name, "symbol": study.symbol,
            "scale": "log" if study.log else "linear"}  # fmt: skip


def best_rates(pm: xr.Dataset) -> dict[str, tuple[float, str, float, float]]:
    """The extremes of one phase map (:func:`stickslip.robot.maps.phase_map`) over spin, voltage and relation.

    Returns ``{"forward": …, "backward": …, "yaw": …}``, each ``(rate, spin, voltage [V], relation [rad])``:
    the largest forward speed [m/s], the most negative forward speed [m/s], and the yaw rate [rad/s] of largest
    magnitude (signed), with the map entry where it occurs (the first on ties).
    """
    out: dict[str, tuple[float, str, float, float]] = {}
    fwd = pm.forward_speed.values
    yaw = pm.yaw_rate.values
    for key, arr, score in (("forward", fwd, fwd), ("backward", fwd, -fwd), ("yaw", yaw, np.abs(yaw))):
        i, j, k = np.unravel_index(int(np.nanargmax(score)), score.shape)
        out[key] = (float(arr[i, j, k]), str(pm.spin.values[i]), float(pm.voltage.values[j]),
                    float(pm.relation.values[k]))  # fmt: skip
    return out


def phase_map_sweep(
    params: RobotParams,
    name: str,
    values: Sequence[float],
    *,
    fields: Sequence[str] | None = None,
    voltages: tuple[float, ...] = MAP_VOLTAGES["coarse"],
    n_relation: int = 24,
) -> xr.Dataset:
    """The phase map of the robot at every value, and its best rates (:func:`best_rates`) against the value.

    ``name``, ``fields`` and ``values`` as in :func:`sweep`; ``voltages`` [V] and ``n_relation`` (ψ grid on
    [0, 2π)) as in :func:`stickslip.robot.maps.phase_map`, with its default timing (settle 0.3 s, Hann mean over
    0.5 s) and ideal motors. Returns the maps ``map_forward_speed``, ``map_lateral_speed`` [m/s], ``map_yaw_rate``
    [rad/s] over (name, spin, voltage, relation) and, over ``name``: ``best_forward``, ``best_backward`` [m/s],
    ``best_yaw`` [rad/s], each with ``*_relation`` [rad], ``*_voltage`` [V] and ``*_spin``.
    """
    fields = tuple(fields) if fields is not None else (name,)
    maps = []
    best: dict[str, list[tuple[float, str, float, float]]] = {"forward": [], "backward": [], "yaw": []}
    for v in values:
        pm = phase_map(dataclasses.replace(params, **{f: float(v) for f in fields}), voltages=voltages,
                       n_relation=n_relation)  # fmt: skip
        maps.append(pm)
        for key, entry in best_rates(pm).items():
            best[key].append(entry)
    stacked = xr.concat(maps, dim=name, combine_attrs="drop_conflicts")
    ds = xr.Dataset(
        {f"map_{var}": stacked[var] for var in ("forward_speed", "lateral_speed", "yaw_rate")},
        coords={name: (name, np.asarray(values, dtype=float), _coord_attrs(name, fields))},
    )
    what = {"forward": ("m/s", "best forward speed of the phase map (max over spin, voltage, relation)"),
            "backward": ("m/s", "best backward speed of the phase map (min forward speed)"),
            "yaw": ("rad/s", "yaw rate of largest magnitude on the phase map (signed)")}  # fmt: skip
    for key, (unit, long_name) in what.items():
        rate, spin, volt, rel = (list(col) for col in zip(*best[key], strict=True))
        var = f"best_{key}"
        ds[var] = (name, np.asarray(rate), {"units": unit, "long_name": long_name})
        ds[f"{var}_relation"] = (name, np.asarray(rel), {"units": "rad", "long_name": f"phase relation of {var}"})
        ds[f"{var}_voltage"] = (name, np.asarray(volt), {"units": "V", "long_name": f"|V| of {var}"})
        ds[f"{var}_spin"] = (name, np.asarray(spin), {"long_name": f"spin (signs of omega_e, omega_d) of {var}"})
    ds.attrs.update(map_t_settle=0.3, map_t_measure=0.5, map_relations=int(n_relation),
                    relation_definition="theta_d - s*theta_e, s = sign(omega_e)*sign(omega_d)")  # fmt: skip
    return ds


def sweep_memory(n_cases: int, duration: float, record_interval: float) -> float:
    """Peak memory [bytes] of a sweep: its trajectories plus one simulation's record."""
    record_every = max(1, round(record_interval / PLANT_DT))
    n_rec = round(duration / PLANT_DT) // record_every + 1
    return n_rec * (n_cases * 4 * 8 + BYTES_PER_SAMPLE)


def _map_cases(study: Study, options: dict[str, Any], quick: bool) -> int:
    """Phase-map cases (summed over the values) of a run; 0 when the maps are off."""
    n_rel = int(options["relations"])
    return len(_values(study, quick)) * len(SPINS) * len(MAP_VOLTAGES[str(options["map_voltages"])]) * n_rel


def _values(study: Study, quick: bool) -> tuple[float, ...]:
    return study.quick if quick else study.values


def _variants(study: Study) -> Any:
    def variants(params: RobotParams, options: dict[str, Any], quick: bool) -> list[tuple[str, RobotParams]]:
        return [(f" at {study.dim} = {v:g} of the sweep", study.variant(params, v)) for v in _values(study, quick)]

    return variants


def _estimate(study: Study) -> Any:
    def estimate(params: RobotParams, options: dict[str, Any], quick: bool) -> Estimate:
        n = len(DRIVES) * len(_values(study, quick))
        duration, interval = float(options["duration"]), float(options["record_interval"])
        need = sweep_memory(n, duration, interval)
        ok_interval = interval * math.ceil(need / memory_limit())
        traj_steps = n * duration / PLANT_DT
        map_steps = _map_cases(study, options, quick) * 0.8 / PLANT_DT  # settle 0.3 s + measure 0.5 s per case
        # The maps run in parallel over cases, the trajectories on one core: count the slower part's cores.
        threads = numba.get_num_threads() if map_steps > traj_steps else 1
        return Estimate(
            traj_steps + map_steps, need, threads=threads, ticks=True,
            shrink=f"--opt record_interval >= {ok_interval:.3g} or a shorter --opt duration",
        )  # fmt: skip

    return estimate


def _fixes(study: Study) -> Any:
    def fixes(options: dict[str, Any]) -> dict[str, str]:
        swept = study.dim if len(study.fields) > 1 else study.fields[0]
        out = {f: f"sweeps {swept} over {study.range_text}" for f in study.fields}
        if int(options["relations"]) > 0:
            why = "computes phase maps of a relation that stays put, with ideal motors (--opt relations=0: none)"
            out.update(tau_m=why, mismatch=why)
        return out

    return fixes


def _validate(study: Study) -> Any:
    def validate(params: RobotParams, options: dict[str, Any]) -> None:
        if int(options["relations"]) == 0 and options["map_voltages"] != "coarse":
            raise ParameterError(
                f"option map_voltages = {options['map_voltages']!r} acts only on the phase maps, which "
                f"relations = 0 turns off; allowed: --opt relations in [4, 720], or no --opt map_voltages"
            )

    return validate


def _slug(drive: str) -> str:
    return drive.replace(" ", "").replace("/", "_").replace(".", "p")


def _report(ds: xr.Dataset, maps: xr.Dataset | None) -> None:
    """Print the steady speeds and the phase map's best rates against the swept value."""
    name = ds.attrs["swept"]
    unit = ds[name].attrs.get("units", "")
    unit = "" if unit == "1" else f" {unit}"
    for value in ds[name].values:
        line = f"    {ds[name].attrs.get('symbol', name)} = {value:g}{unit}: translation " + ", ".join(
            f"{float(ds.speed.sel(drive=d, **{name: value})) * 1e3:.3f} mm/s at {d}" for d in ds.drive.values
        )
        if maps is not None:
            b = maps.sel({name: value})

            def where(key: str, b: xr.Dataset = b) -> str:
                return (f"{b[f'best_{key}_spin'].item()}, {float(b[f'best_{key}_voltage']):g} V, "
                        f"psi {float(b[f'best_{key}_relation']):.2f}")  # fmt: skip

            line += (
                f"; phase map: forward {float(b.best_forward) * 1e3:+.2f} mm/s ({where('forward')}), "
                f"backward {float(b.best_backward) * 1e3:+.2f} mm/s ({where('backward')}), "
                f"|yaw| {abs(float(b.best_yaw)):.3f} rad/s ({where('yaw')})"
            )
        print(line, flush=True)


def _run_study(ctx: Context, study: Study) -> list[Path]:
    values = _values(study, ctx.quick)
    ds = sweep(
        ctx.params, study.dim, values, fields=study.fields, duration=float(ctx.options["duration"]),
        phases=ctx.phases, record_interval=float(ctx.options["record_interval"]),
    )  # fmt: skip
    maps = None
    if int(ctx.options["relations"]) > 0:
        maps = phase_map_sweep(
            ctx.params, study.dim, values, fields=study.fields,
            voltages=MAP_VOLTAGES[str(ctx.options["map_voltages"])], n_relation=int(ctx.options["relations"]),
        )  # fmt: skip
        ds = xr.merge([ds, maps], combine_attrs="override")
        ds.attrs.update(maps.attrs)
    _report(ds, maps)
    nc = ctx.out / f"{study.name}.nc"
    write_netcdf(ds, nc)
    written = [nc]
    for drive in ds.drive.values:
        path = ctx.out / f"{study.name}_{_slug(str(drive))}.png"
        written.append(plots.save(plots.sweep_trajectories(ds, str(drive)), path))
    written.append(plots.save(plots.sweep_speeds(ds), ctx.out / f"{study.name}_speed.png"))
    if maps is not None:
        written.append(plots.save(plots.sweep_phase_map_best(ds), ctx.out / f"{study.name}_phase-map.png"))
    return written


def _register(study: Study) -> None:
    sym = study.symbol
    relations_help = "phase-map relation grid points on [0, 2 pi) per value, 0 = no phase maps"

    def run(ctx: Context) -> list[Path]:
        return _run_study(ctx, study)

    run.__doc__ = f"The {study.dim} study ({study.paper}): {study.why}."
    run.__name__ = f"run_{study.name.replace('-', '_')}"
    summary = f"X, Y and phi against time for several {sym} ({study.range_text}), at 455.6 rad/s and at 3 V"
    if study.relations:
        summary += "; the phase map's best forward speed and yaw rate against it"
    register(
        study.name,
        summary,
        figures=study.paper,
        fixes=_fixes(study),
        phase_mismatch=True,
        variants=_variants(study),
        estimate=_estimate(study),
        validate=_validate(study),
        duration=Option(2.0, "simulated time of each run [s]", low=0.4, high=1e4, quick=0.5),
        record_interval=Option(2e-4, "recording interval of the trajectories [s]", low=PLANT_DT, high=1.0),
        relations=Option(study.relations, relations_help, low=4, high=720, special=(0,),
                         quick=8 if study.relations else None),
        map_voltages=Option("coarse", "phase-map voltages: coarse = 2.6 and 3.0 V, full = 2.2 ... 3.0 V in 0.2 V "
                            "steps", choices=tuple(MAP_VOLTAGES)),
    )(run)  # fmt: skip


for _study in STUDIES.values():
    _register(_study)
