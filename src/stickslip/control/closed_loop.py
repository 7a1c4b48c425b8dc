"""Public entry point of the robot's closed loop (paper Fig. 11): :func:`run_closed_loop`, its settings and result.

The loop is assembled from named blocks (:mod:`stickslip.control.kernel`): the plant, the measurement filter and
the encoder (:mod:`stickslip.control.measurement`), two controllers and two identifiers, the allocation
(:mod:`stickslip.control.allocation`) and optionally a guidance loop that follows a path
(:mod:`stickslip.control.guidance`). :class:`ClosedLoop` holds those blocks and runs them in chunks, so Ctrl-C
stops a long run within a fraction of a second, and a run can be copied mid-way and continued (the identifier
diagnostic replays a run that way).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stickslip.common import progress
from stickslip.common.budget import format_bytes, memory_limit
from stickslip.common.validation import MAX_T_END, ParameterError, check_phase, check_real, shown
from stickslip.control import kernel as loop
from stickslip.control.allocation import Mixer, PhaseAllocator, Primitives
from stickslip.control.controller import FixedPID, NeuralPID
from stickslip.control.guidance import Path, no_guidance
from stickslip.control.identifier import NeuralIdentifier
from stickslip.control.measurement import Encoder, MeasurementFilter
from stickslip.control.sampling import TS
from stickslip.control.siso import LoopDivergedError
from stickslip.control.tracking import Tracker
from stickslip.robot import plant
from stickslip.robot.params import RobotParams

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = ["ClosedLoop", "ClosedLoopResult", "LoopSettings", "run_closed_loop"]

Allocation = Mixer | Primitives | PhaseAllocator

CHUNK_STEPS = 2_000_000
"""Plant steps per call of the compiled loop (≈ 0.12 s of wall time): Ctrl-C is handled between calls."""


@dataclass(frozen=True)
class LoopSettings:
    """Sampled-data settings of the closed loop: the one controller period, the blocks' options.

    The settings own the loop's timing: the controllers run at ``ts`` (a controller whose config leaves ``ts``
    at None takes it; one built for another period is refused, :mod:`stickslip.control.sampling`) and the
    plant steps at ``dt``.

    Attributes:
        ts: controller period T_c [s], a whole multiple of ``dt`` (default 10 ms,
            :data:`~stickslip.control.sampling.TS`).
        dt: plant step [s] (default :data:`~stickslip.robot.plant.PLANT_DT`).
        filter: the measurement filter.
        allocation: :class:`~stickslip.control.allocation.PhaseAllocator` (default), ``Mixer`` or ``Primitives``.
        encoder: how the motors' angles are known (phase allocation).
        v_limit: motor voltage saturation [V].
    """

    ts: float = TS
    dt: float = plant.PLANT_DT
    filter: MeasurementFilter = field(default_factory=MeasurementFilter)
    allocation: Allocation = field(default_factory=PhaseAllocator)
    encoder: Encoder = field(default_factory=Encoder)
    v_limit: float = 3.0

    def __post_init__(self) -> None:
        check_real("LoopSettings.dt", self.dt, low=0.0, low_open=True)
        check_real("LoopSettings.ts", self.ts, low=self.dt)
        ratio = self.ts / self.dt
        if not math.isclose(ratio, round(ratio), rel_tol=1e-9):
            raise ParameterError(f"LoopSettings.ts = {self.ts!r} must be a whole multiple of dt = {self.dt!r}")
        check_real("LoopSettings.v_limit", self.v_limit, low=0.0, low_open=True, high=3.0)
        for name, kinds in (("filter", MeasurementFilter), ("allocation", (Mixer, Primitives, PhaseAllocator)),
                            ("encoder", Encoder)):  # fmt: skip
            if not isinstance(getattr(self, name), kinds):
                raise ParameterError(f"LoopSettings.{name} = {getattr(self, name)!r} is not a valid {name}")

    @property
    def steps_per_sample(self) -> int:
        """Plant steps per controller sample."""
        return round(self.ts / self.dt)

    @property
    def allocation_name(self) -> str:
        """``"phase"``, ``"mixer"`` or ``"primitives"``."""
        return str(self.allocation.name)


def _guidance(path: Path | Tracker | None, params: RobotParams, settings: LoopSettings) -> Any:
    """The guidance block: none, line of sight along a :class:`Path`, or a :class:`Tracker`'s law."""
    if path is None:
        return no_guidance()
    if isinstance(path, Tracker):
        return path.block(settings.allocation.reach(params), settings.ts)  # type: ignore[union-attr]
    return path.block()


@dataclass(frozen=True)
class ClosedLoopResult:
    """Every signal of a closed-loop run at the controller rate (names, units:
    :data:`stickslip.control.kernel.SIGNALS`).

    Access a signal as an attribute (``result.x``, ``result.Kp_t``) or ``result["V_e"]``.
    """

    signals: dict[str, NDArray[np.float64]]
    params: RobotParams
    settings: LoopSettings
    meta: dict[str, Any]

    def __getattr__(self, name: str) -> NDArray[np.float64]:
        signals = object.__getattribute__(self, "signals")
        if name in signals:
            return signals[name]
        raise AttributeError(name)

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.signals[name]

    @property
    def n(self) -> int:
        """Number of controller samples logged."""
        return int(self.signals["t"].size)

    @property
    def units(self) -> dict[str, str]:
        """Unit of every signal."""
        return {name: unit for name, (unit, _) in loop.SIGNALS.items()}

    @property
    def path(self) -> Path | None:
        """The path followed (guidance runs), else None."""
        return self.meta.get("path")

    def to_dataset(self) -> xr.Dataset:
        """The log as an :class:`xarray.Dataset` (dimension ``t``) with units and descriptions."""
        import xarray as xr

        data = {
            name: ("t", values, {"units": loop.SIGNALS[name][0], "long_name": loop.SIGNALS[name][1]})
            for name, values in self.signals.items()
            if name != "t"
        }
        attrs: dict[str, Any] = {f"param_{k}": v for k, v in dataclasses.asdict(self.params).items()}
        attrs.update({"ts": self.settings.ts, "dt": self.settings.dt, "allocation": self.settings.allocation_name,
                      "encoder": self.settings.encoder.source})  # fmt: skip
        attrs.update({k: v for k, v in self.meta.items() if isinstance(v, int | float | str)})
        if self.path is not None:
            attrs["path_points"] = np.asarray(self.path.vertices()).ravel()
        return xr.Dataset(data, coords={"t": ("t", self.signals["t"], {"units": "s"})}, attrs=attrs)

    def to_netcdf(self, path: str | FilePath) -> FilePath:
        """Write the log to NetCDF."""
        path = FilePath(path)
        from stickslip.common.atomic import write_netcdf

        write_netcdf(self.to_dataset(), path)
        return path


def _as_reference(name: str, value: ArrayLike, n: int | None) -> NDArray[np.float64]:
    raw = np.asarray([value]) if isinstance(value, str) else np.asarray(value)
    if raw.dtype.kind not in "fiu" or raw.ndim > 1:
        raise ParameterError(
            f"{name} = {shown(value)} (dtype {raw.dtype}, shape {raw.shape}); allowed: a real number or a 1-D "
            "array of real numbers, one per controller sample"
        )
    a = raw.astype(np.float64)
    if a.ndim == 0:
        if n is None:
            raise ParameterError(f"{name}: a constant reference needs t_end")
        a = np.full(n, float(a))
    a = np.ascontiguousarray(a.ravel())
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} must be finite numbers, one per controller sample")
    return a


BYTES_PER_SAMPLE = 8 * (2 * loop.N_LOG + 4)
"""Memory per controller sample of a run [bytes]: the log, its copy in the result and the reference series."""


def check_loop_memory(n: int, ts: float, max_memory: float | None = None) -> None:
    """Refuse a run of ``n`` controller samples (period ``ts`` [s]) whose log would not fit in the memory limit
    (:func:`~stickslip.common.budget.memory_limit`), naming ``t_end`` and the longest that fits; nothing is
    allocated to find out."""
    limit = memory_limit(max_memory)
    need = float(n) * BYTES_PER_SAMPLE
    if need > limit:
        raise ParameterError(
            f"t_end = {n * ts:.6g} s ({n:.3g} samples of {ts:g} s) would log about {format_bytes(need)} (limit "
            f"{format_bytes(limit)}, STICKSLIP_MEMORY_LIMIT); allowed: "
            f"t_end <= {limit / BYTES_PER_SAMPLE * ts:.4g} s"
        )


def _copy_block(b: Any) -> Any:
    return type(b)(*(f.copy() if isinstance(f, np.ndarray) else f for f in b))


class ClosedLoop:
    """The blocks of one closed-loop run and where it has got to; :func:`run_closed_loop` is the usual entry.

    Build it with :meth:`start`; :meth:`run` advances it to a sample, :meth:`copy` makes an independent copy
    (for replays), :meth:`result` wraps the log so far.
    """

    def __init__(self, blocks: dict[str, Any], log: NDArray[np.float64], params: RobotParams,
                 settings: LoopSettings, meta: dict[str, Any]) -> None:  # fmt: skip
        self.blocks = blocks
        self.log = log
        self.k = 0
        self.params = params
        self.settings = settings
        self.meta = meta

    @classmethod
    def start(
        cls,
        params: RobotParams,
        x_d: NDArray[np.float64],
        phi_d: NDArray[np.float64],
        controllers: tuple[NeuralPID | FixedPID, NeuralPID | FixedPID],
        identifiers: tuple[NeuralIdentifier, NeuralIdentifier],
        settings: LoopSettings,
        *,
        params_after: RobotParams | None = None,
        k_change: int | None = None,
        path: Path | Tracker | None = None,
        phases: tuple[float, float] = (0.0, 0.0),
    ) -> ClosedLoop:
        """Blocks for a run of ``x_d.size`` samples from rest (motor angles ``phases`` [rad]); the controllers'
        blocks run at ``settings.ts`` (a controller built for another period is refused)."""
        n = x_d.size
        check_loop_memory(n, settings.ts)
        s = plant.initial_state((check_phase("phases[0]", phases[0]), check_phase("phases[1]", phases[1])))
        p0 = plant.pack_params(params)
        p1 = p0 if params_after is None else plant.pack_params(params_after)
        blocks = {
            "plant": loop.PlantBlock(
                s,
                p0,
                p1,
                n + 1 if k_change is None else int(k_change),
                settings.dt,
                settings.steps_per_sample,
                np.zeros(plant.N_AUX),
            ),
            "filter": settings.filter.block(settings.dt),
            "encoder": settings.encoder.block(s),
            "ctl_t": _controller("controller_t", controllers[0], settings).block(settings.ts, "controller_t"),
            "ctl_r": _controller("controller_r", controllers[1], settings).block(settings.ts, "controller_r"),
            "id_t": identifiers[0].block(),
            "id_r": identifiers[1].block(),
            "alloc": settings.allocation.block(params, settings.v_limit),
            "guidance": _guidance(path, params, settings),
            "ref": loop.ReferenceBlock(x_d, phi_d, np.zeros(n), np.zeros(n)),
        }
        meta: dict[str, Any] = {
            "path": path.track_path if isinstance(path, Tracker) else path,
            "plan": path.plan if isinstance(path, Tracker) else None,
            "phases": tuple(phases),
        }
        return cls(blocks, np.full((n, loop.N_LOG), np.nan), params, settings, meta)

    @property
    def n(self) -> int:
        """Samples of the whole horizon."""
        return int(self.log.shape[0])

    def run(self, k_end: int | None = None) -> int:
        """Advance to sample ``k_end`` (default: the end) in chunks; returns the fault code (0: none)."""
        k_end = self.n if k_end is None else min(int(k_end), self.n)
        chunk = max(1, CHUNK_STEPS // self.settings.steps_per_sample)
        b = self.blocks
        while self.k < k_end:
            k1 = min(k_end, self.k + chunk)
            done, fault = loop.closed_loop_kernel(
                b["plant"], b["filter"], b["encoder"], (b["ctl_t"], b["ctl_r"]), (b["id_t"], b["id_r"]),
                b["alloc"], b["guidance"], b["ref"], self.k, k1, self.log,
            )  # fmt: skip
            progress.advance(float((int(done) - self.k) * self.settings.steps_per_sample))
            self.k = int(done)
            if fault:
                return int(fault)
        return 0

    def copy(self) -> ClosedLoop:
        """An independent copy of the blocks, the log and the position (the controllers' objects are not tied
        to the copy)."""
        other = ClosedLoop({k: _copy_block(v) for k, v in self.blocks.items()}, self.log.copy(), self.params,
                           self.settings, dict(self.meta))  # fmt: skip
        other.k = self.k
        return other

    def measured(self) -> tuple[float, float]:
        """The filtered (x̄, φ̄) the next sample would see [m], [rad]."""
        from stickslip.control.measurement import PHI, X_BODY, filter_output

        f = self.blocks["filter"]
        return float(filter_output(f, X_BODY)), float(filter_output(f, PHI))

    def result(self) -> ClosedLoopResult:
        """The log of the samples done so far."""
        meta = dict(self.meta)
        meta["final_state"] = self.blocks["plant"].s.copy()
        return ClosedLoopResult(
            {name: self.log[: self.k, i].copy() for i, name in enumerate(loop.LOG_COLUMNS)}, self.params,
            self.settings, meta,
        )  # fmt: skip


def _controller(name: str, controller: NeuralPID | FixedPID, settings: LoopSettings) -> NeuralPID | FixedPID:
    """``controller``, checked to be a PID that can run at ``settings.ts`` (the one rule:
    :func:`stickslip.control.sampling.pid_period`)."""
    if not isinstance(controller, NeuralPID | FixedPID):
        raise ParameterError(f"{name} must be a NeuralPID or FixedPID, got {type(controller).__name__}")
    controller.period_for(settings.ts, name)
    return controller


def run_closed_loop(
    params: RobotParams,
    x_d: ArrayLike | None,
    phi_d: ArrayLike | None,
    controller_t: NeuralPID | FixedPID,
    controller_r: NeuralPID | FixedPID,
    identifier_t: NeuralIdentifier,
    identifier_r: NeuralIdentifier,
    settings: LoopSettings | None = None,
    *,
    t_end: float | None = None,
    params_after: RobotParams | None = None,
    t_change: float | None = None,
    path: Path | Tracker | None = None,
    phases: tuple[float, float] = (0.0, 0.0),
    max_memory: float | None = None,
) -> ClosedLoopResult:
    """Run the two-loop closed loop of Fig. 11 on the robot, from rest.

    Args:
        params: robot parameters.
        x_d, phi_d: references [m], [rad], one value per controller sample (or constants, with ``t_end``);
            None (both) with a ``path``.
        controller_t, controller_r: translation and rotation controllers (used from, and left in, their state);
            they run at ``settings.ts``, so their configs' ``ts`` must be that or None.
        identifier_t, identifier_r: their identifiers (likewise).
        settings: controller period (default 10 ms), plant step, filter, allocation (default: phase-aware),
            encoder.
        t_end: horizon [s] for constant references or a path.
        params_after, t_change: switch the plant to ``params_after`` at ``t_change`` [s] (robustness runs).
        path: follow this path with the line-of-sight guidance, or a plan with a tracking law
            (:class:`~stickslip.control.tracking.Tracker`, phase allocation only); the references are then the
            guidance's.
        phases: initial motor angles (θ_e, θ_d) [rad].
        max_memory: refuse a run whose log would exceed this [bytes] (default 4 GiB or STICKSLIP_MEMORY_LIMIT).

    Raises:
        ParameterError: bad settings or input, before any work.
        LoopDivergedError: a NaN or inf appeared; ``partial`` holds the :class:`ClosedLoopResult` up to then.
    """
    settings = LoopSettings() if settings is None else settings
    if not isinstance(params, RobotParams):
        raise ParameterError(f"params must be a RobotParams, got {type(params).__name__}")
    for p, label in ((params, "params"), (params_after, "params_after")):
        if p is not None and settings.dt > p.max_stable_dt:
            raise ParameterError(
                f"LoopSettings.dt = {settings.dt!r} s is above the stability limit {p.max_stable_dt:.3g} s of "
                f"{label} (k = {p.k:g} N/m, M = {p.M:g} kg); allowed: dt <= {p.max_stable_dt:.3g} s"
            )
    _controller("controller_t", controller_t, settings)
    _controller("controller_r", controller_r, settings)
    n = None if t_end is None else round(check_real("t_end", t_end, low=settings.ts, high=MAX_T_END) / settings.ts)
    if n is not None:
        check_loop_memory(n, settings.ts)  # before the references are built
    if path is not None:
        if not isinstance(path, Path | Tracker):
            raise ParameterError(
                f"path must be a stickslip.control.guidance.Path or a stickslip.control.tracking.Tracker, got "
                f"{type(path).__name__}"
            )
        if isinstance(path, Tracker) and not isinstance(settings.allocation, PhaseAllocator):
            raise ParameterError(
                f"a Tracker with allocation {settings.allocation_name!r}: tracking feeds rates forward through "
                "the phase map; allowed: the phase allocation"
            )
        if n is None:
            raise ParameterError("a path needs t_end")
        if x_d is not None or phi_d is not None:
            raise ParameterError(
                "x_d and phi_d with a path: the guidance makes the references; allowed: x_d=None, phi_d=None"
            )
        x_d = phi_d = 0.0
    if x_d is None or phi_d is None:
        raise ParameterError("give the references x_d and phi_d (or a path)")
    xd = _as_reference("x_d", x_d, n)
    pd = _as_reference("phi_d", phi_d, xd.size if n is None else n)
    if xd.size != pd.size:
        raise ParameterError(f"x_d has {xd.size} samples and phi_d {pd.size}; they must match")
    if n is not None and xd.size != n:
        raise ParameterError(
            f"t_end = {t_end!r} s is {n} samples at ts = {settings.ts:g} s but the references have {xd.size}; "
            "allowed: t_end that matches the references, or no t_end"
        )
    n = xd.size
    need = n * loop.N_LOG * 8
    limit = memory_limit(max_memory)
    if need > limit:
        raise ParameterError(
            f"t_end = {n * settings.ts:g} s would log {format_bytes(need)} at ts = {settings.ts:g} s, above the "
            f"memory limit {format_bytes(limit)} (STICKSLIP_MEMORY_LIMIT or max_memory); allowed: "
            f"t_end <= {limit / (loop.N_LOG * 8) * settings.ts:.4g} s"
        )
    if (params_after is None) != (t_change is None):
        raise ParameterError("give both params_after and t_change, or neither")
    k_change = None
    if t_change is not None:
        horizon = n * settings.ts
        k_change = round(check_real("t_change", t_change, low=0.0, high=horizon, high_open=True) / settings.ts)

    run = ClosedLoop.start(
        params, xd, pd, (controller_t, controller_r), (identifier_t, identifier_r), settings,
        params_after=params_after, k_change=k_change, path=path, phases=phases,
    )  # fmt: skip
    run.meta["t_change"] = -1.0 if t_change is None else float(t_change)
    fault = run.run()
    result = run.result()
    if fault:
        signal, block = loop.FAULTS[fault]
        raise LoopDivergedError(run.k * settings.ts, signal, block, result)
    return result
