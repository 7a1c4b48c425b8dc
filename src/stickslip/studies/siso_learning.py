"""The SISO suite (issue 9, item 6): does the neural PID's online learning earn its keep on plain SISO plants?

For each plant of :mod:`stickslip.studies.siso_plants`, tracking y_d(k) = 0.5 sin(2π k / 200) (dimensionless)
with :func:`stickslip.run_siso`, three controllers:

- ``frozen``: a :class:`FixedPID` at exactly the network's initial gains (the gains its random weights give at
  zero input, before any learning); what the learning starts from;
- ``learning``: the :class:`NeuralPID` with its :class:`NeuralIdentifier` (eqs 5–16), learning online;
- ``tuned``: a fixed PID tuned offline by :func:`stickslip.control.tuning.tune_gains` (Nelder–Mead on log gains,
from
  the README design's seed-0 initial gains, whatever the network's K_max) on the whole run's RMSE, on the
  same plant and reference. It knows the plant and the reference: an oracle baseline, not what a user of an
  unknown plant has. Its gains are not bounded by the network's K_max.

One controller design for all plants, the README's (``NeuralPIDConfig`` of :data:`PID_CONFIG`, identifier
:data:`ID_CONFIG`): the spec asks for a plant-agnostic controller, so it is not re-designed per plant.
Seeds: the network's seed s and the identifier's 100 + s; ``frozen`` follows the seed's initial gains;
``tuned`` is one PID per plant (repeated along the seed axis).

Scores: RMSE of e = y_d − y over the first third (early) and the last third (late) of the run. Targets
(issue 9): learning lowers the late RMSE by ≥ 30 % from ``frozen``, and its late RMSE is within 10 % of
``tuned``'s; both taken on the means over seeds.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr

from stickslip.common.validation import ParameterError, check_int, check_real
from stickslip.control.controller import FixedPID, FixedPIDConfig, NeuralPID, NeuralPIDConfig
from stickslip.control.estimators import GainEstimatorConfig
from stickslip.control.identifier import NeuralIdentifier, NeuralIdentifierConfig
from stickslip.control.siso import SISOResult, run_siso
from stickslip.control.tuning import tune_gains
from stickslip.studies.siso_plants import PLANTS, make_plant

__all__ = [
    "CONTROLLERS",
    "ID_CONFIG",
    "PID_CONFIG",
    "TARGET_REDUCTION",
    "TARGET_WITHIN_TUNED",
    "reference",
    "siso_suite",
    "suite_table",
    "with_estimator",
]

PID_CONFIG = NeuralPIDConfig(
    kp_max=0.8, ki_max=60.0, kd_max=0.001, ts=0.01, u_limit=1.0, eta=0.01,
    e_scale=0.1, i_scale=0.01, d_scale=10.0, y_scale=0.1, seed=0,
)  # fmt: skip
"""The README's neural PID (K_max 0.8, 60 s⁻¹, 0.001 s; T_c 0.01 s; |u| ≤ 1; η = 0.01)."""
ID_CONFIG = NeuralIdentifierConfig(n_u=1, n_y=1, hidden=10, eta=0.1, seed=100)
"""The README's identifier (u(k) and y(k) in, 10 hidden neurons, η = 0.1)."""
CONTROLLERS = ("frozen", "learning", "tuned")


def with_estimator(id_config: NeuralIdentifierConfig, estimator: str) -> NeuralIdentifierConfig:
    """``id_config`` with the plant-gain estimator ``estimator`` (:mod:`stickslip.control.estimators`): MFAC or
    RLS on the output level, starting from a gain of 1 with the sign +1 (every plant of the suite has ∂y/∂u ≥ 0;
    the README's plant 3 u² is 0 at u = 0); ``neural``: unchanged."""
    if estimator == "neural":
        return id_config
    gain = GainEstimatorConfig(phi0=1.0, mu=0.01, sign=1, floor=0.01, eps_phi=0.01, eps_du=1e-5)
    return dataclasses.replace(id_config, estimator=estimator, gain=gain)


TARGET_REDUCTION = 0.30
"""Target: 1 − late RMSE(learning) / late RMSE(frozen) ≥ 0.30."""
TARGET_WITHIN_TUNED = 0.10
"""Target: late RMSE(learning) ≤ 1.10 × late RMSE(tuned)."""
_SIGNALS = ("y", "u", "kp", "ki", "kd")


def reference(n: int) -> np.ndarray:
    """y_d(k) = 0.5 sin(2π k / 200), k = 0 … n−1 (dimensionless)."""
    return 0.5 * np.sin(2.0 * np.pi * np.arange(n) / 200.0)


def _rmse(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def _thirds(e: np.ndarray) -> tuple[float, float]:
    third = e.size // 3
    return _rmse(e[:third]), _rmse(e[-third:])


class _Logged:
    """Wraps a plant and logs its true ∂y(k+1)/∂u(k) at each call."""

    def __init__(self, plant: Any) -> None:
        self.plant = plant
        self.jac: list[float] = []

    def __call__(self, u: float) -> float:
        self.jac.append(self.plant.jacobian(u))
        return self.plant(u)


def _fixed(gains: tuple[float, float, float], cfg: NeuralPIDConfig) -> FixedPID:
    return FixedPID(FixedPIDConfig(*gains, ts=cfg.ts, u_limit=cfg.u_limit))


def _initial_gains(cfg: NeuralPIDConfig) -> tuple[float, float, float]:
    return NeuralPID(cfg).gains


def siso_suite(
    plants: tuple[str, ...] = tuple(PLANTS),
    *,
    n: int = 3000,
    seeds: int = 5,
    eta: float = PID_CONFIG.eta,
    tune_evals: int = 80,
    tune_start: tuple[float, float, float] | None = None,
    pid_config: NeuralPIDConfig = PID_CONFIG,
    id_config: NeuralIdentifierConfig = ID_CONFIG,
    progress: Callable[[str], None] | None = None,
) -> xr.Dataset:
    """Run the suite: every plant × (frozen, learning, tuned) × seed, ``n`` samples each.

    Args:
        plants: names from :data:`~stickslip.studies.siso_plants.PLANTS`.
        n: samples per run (≥ 300); seeds: number of network seeds (≥ 1).
        eta: the learning network's learning rate η (dimensionless; the README's 0.01).
        tune_evals: closed-loop runs the offline tuning may use per plant.
        tune_start: the tuning's start gains (Kp [1], Ki [1/s], Kd [s]); None: the initial gains of the README
            design :data:`PID_CONFIG` (seed 0), so that the oracle does not change with the network's K_max.
        pid_config, id_config: the neural PID and identifier (η of the PID replaced by ``eta``).
        progress: called with a short message per plant.

    Returns:
        A Dataset with y_d(plant, k) and y, u, kp, ki, kd (plant, controller, seed, k), the learning run's
        identifier Jacobian ``J_m`` and the plant's true ``J_true`` (plant, seed, k), and the scores
        ``rmse_early``, ``rmse_late`` (plant, controller, seed). A run that diverged keeps NaN after it stopped.
    """
    for p in plants:
        if p not in PLANTS:
            raise ParameterError(f"plant = {p!r}; allowed: {', '.join(PLANTS)}")
    n = check_int("n", n, low=300, high=1_000_000)
    seeds = check_int("seeds", seeds, low=1, high=100)
    eta = check_real("eta", eta, low=0.0, high=10.0)
    tune_evals = check_int("tune_evals", tune_evals, low=1, high=10_000)
    start = _initial_gains(PID_CONFIG) if tune_start is None else tuple(float(g) for g in tune_start)
    for g in start:
        check_real("tune_start gain", g, low=0.0, low_open=True)
    ref = reference(n)
    shape = (len(plants), len(CONTROLLERS), seeds, n)
    sig = {name: np.full(shape, np.nan) for name in _SIGNALS}
    jm = np.full((len(plants), seeds, n), np.nan)
    jt = np.full_like(jm, np.nan)
    early = np.full(shape[:3], np.nan)
    late = np.full(shape[:3], np.nan)
    tuned_gains = np.full((len(plants), 3), np.nan)
    start_gains = np.full((len(plants), seeds, 3), np.nan)

    def store(i: int, c: int, s: int, res: SISOResult) -> None:
        for name in _SIGNALS:
            sig[name][i, c, s, : res.n] = getattr(res, name)
        if res.n == n:
            early[i, c, s], late[i, c, s] = _thirds(res.e)
        else:  # diverged: scored as infinite
            early[i, c, s] = late[i, c, s] = np.inf

    for i, name in enumerate(plants):
        if progress is not None:
            progress(name)
        cfg0 = dataclasses.replace(pid_config, eta=eta)

        def cost(g: tuple[float, float, float], name: str = name, cfg0: NeuralPIDConfig = cfg0) -> float:
            res = run_siso(make_plant(name, n), ref, _fixed(g, cfg0))
            return _rmse(res.e)

        tr = tune_gains(cost, start, max_evals=tune_evals)  # type: ignore[arg-type]
        tuned_gains[i] = tr.gains
        tuned = _run(run_siso, make_plant(name, n), ref, _fixed(tr.gains, cfg0))
        for s in range(seeds):
            cfg = dataclasses.replace(pid_config, eta=eta, seed=pid_config.seed + s)
            icfg = dataclasses.replace(id_config, seed=id_config.seed + s)
            g0 = _initial_gains(cfg)
            start_gains[i, s] = g0
            store(i, 0, s, _run(run_siso, make_plant(name, n), ref, _fixed(g0, cfg)))
            plant = _Logged(make_plant(name, n))
            res = _run(run_siso, plant, ref, NeuralPID(cfg), NeuralIdentifier(icfg))
            store(i, 1, s, res)
            jm[i, s, : res.n] = res.jacobian
            jt[i, s, : res.n] = plant.jac[: res.n]
            store(i, 2, s, tuned)

    dims = ("plant", "controller", "seed", "k")
    units = {"y": "1", "u": "1", "kp": "1", "ki": "1/s", "kd": "s"}
    longs = {"y": "plant output", "u": "plant input", "kp": "proportional gain", "ki": "integral gain",
             "kd": "derivative gain"}  # fmt: skip
    data: dict[str, Any] = {
        name: (dims, sig[name], {"units": units[name], "long_name": longs[name]}) for name in _SIGNALS
    }
    data["y_d"] = (("plant", "k"), np.broadcast_to(ref, (len(plants), n)).copy(), {"long_name": "reference"})
    data["J_m"] = (("plant", "seed", "k"), jm, {"long_name": "learning run: identifier's dy(k+1)/du(k) (eq 16)"})
    data["J_true"] = (("plant", "seed", "k"), jt, {"long_name": "learning run: the plant's true dy(k+1)/du(k)"})
    data["rmse_early"] = (dims[:3], early, {"long_name": "RMSE of e over the first third"})
    data["rmse_late"] = (dims[:3], late, {"long_name": "RMSE of e over the last third"})
    data["tuned_gains"] = (("plant", "gain"), tuned_gains, {"long_name": "offline-tuned (Kp, Ki, Kd)"})
    data["start_gains"] = (("plant", "seed", "gain"), start_gains,
                           {"long_name": "the network's initial (Kp, Ki, Kd) = the frozen PID's"})  # fmt: skip
    return xr.Dataset(
        data,
        coords={
            "plant": list(plants), "controller": list(CONTROLLERS), "seed": np.arange(seeds),
            "k": np.arange(n), "gain": ["kp", "ki", "kd"],
        },
        attrs={
            "reference": "y_d(k) = 0.5 sin(2 pi k / 200)", "eta": eta, "samples": n, "seeds": seeds,
            "tune_evals": tune_evals, "ts": pid_config.ts,
            "equations": "; ".join(f"{p}: {make_plant(p, n).equation}" for p in plants),
            "tuned": "offline Nelder-Mead on the whole run's RMSE, same plant and reference (oracle)",
        },
    )  # fmt: skip


def _run(fn: Callable[..., SISOResult], *args: Any) -> SISOResult:
    """``run_siso(*args)``; a run that diverged returns its partial log."""
    from stickslip.control.siso import LoopDivergedError

    try:
        return fn(*args)
    except LoopDivergedError as err:
        partial = err.partial
        assert isinstance(partial, SISOResult)  # run_siso's error keeps the log up to the divergence
        return partial


def suite_table(ds: xr.Dataset) -> dict[str, Any]:
    """The suite's table from :func:`siso_suite`'s Dataset: per plant, per controller the early and late RMSE
    (mean over seeds, and per seed), and the two targets, each with whether it is met."""
    out: dict[str, Any] = {}
    for p in ds.plant.values:
        row: dict[str, Any] = {}
        for c in CONTROLLERS:
            e = ds.rmse_early.sel(plant=p, controller=c).values
            la = ds.rmse_late.sel(plant=p, controller=c).values
            row[c] = {"rmse_early": float(np.mean(e)), "rmse_late": float(np.mean(la)),
                      "rmse_late_per_seed": [float(v) for v in la]}  # fmt: skip
        fro, lrn, tun = (row[c]["rmse_late"] for c in CONTROLLERS)
        reduction = 1.0 - lrn / fro
        ratio = lrn / tun
        jm = ds.J_m.sel(plant=p).values
        jt = ds.J_true.sel(plant=p).values
        ok = np.isfinite(jm) & np.isfinite(jt) & (jt != 0.0)
        row["late_reduction_vs_frozen"] = float(reduction)
        row["target_reduction_met"] = bool(reduction >= TARGET_REDUCTION)
        row["late_ratio_to_tuned"] = float(ratio)
        row["target_within_tuned_met"] = bool(ratio <= 1.0 + TARGET_WITHIN_TUNED)
        row["tuned_gains"] = [float(v) for v in ds.tuned_gains.sel(plant=p).values]
        row["start_gains_seed0"] = [float(v) for v in ds.start_gains.sel(plant=p, seed=0).values]
        row["jacobian_sign_agreement"] = float(np.mean(np.sign(jm[ok]) == np.sign(jt[ok]))) if ok.any() else None
        row["jacobian_ratio_median"] = float(np.median(jm[ok] / jt[ok])) if ok.any() else None
        out[str(p)] = row
    return {
        "settings": {k: ds.attrs[k] for k in ("reference", "eta", "samples", "seeds", "tune_evals", "tuned")},
        "targets": {
            "late_reduction_vs_frozen": f">= {TARGET_REDUCTION:g}",
            "late_ratio_to_tuned": f"<= {1 + TARGET_WITHIN_TUNED:g}",
        },
        "plants": out,
    }
