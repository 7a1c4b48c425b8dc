"""Public entry point of the robot's closed loop (paper Fig. 11): :func:`run_closed_loop` and its result."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import loop, plant
from .controller import FixedPID, NeuralPID
from .identifier import NeuralIdentifier
from .params import RobotParams
from .siso import LoopDivergedError
from .validation import ParameterError, check_int, check_real

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = ["ClosedLoopResult", "LoopSettings", "Primitive", "run_closed_loop"]

_UNITS = {
    "t": "s", "x_d": "m", "x": "m", "phi_d": "rad", "phi": "rad", "X": "m", "Y": "m", "x_raw": "m",
    "phi_raw": "rad", "e_t": "m", "e_r": "rad", "u_t": "V", "u_r": "V", "V_e": "V", "V_d": "V",
    "Kp_t": "V/m", "Ki_t": "V/(m s)", "Kd_t": "V s/m", "Kp_r": "V/rad", "Ki_r": "V/(rad s)", "Kd_r": "V s/rad",
    "J_t": "m/V", "J_r": "rad/V", "y_hat_t": "m", "y_hat_r": "rad", "sat_t": "1", "sat_r": "1",
}  # fmt: skip
_DESCRIPTIONS = {
    "t": "time of the controller sample",
    "x_d": "translation reference x_d",
    "x": "measured x (eq 21), averaged over the last motor period",
    "phi_d": "rotation reference phi_d",
    "phi": "measured yaw, averaged over the last motor period",
    "X": "world X (instantaneous)",
    "Y": "world Y (instantaneous)",
    "x_raw": "x of eq 21 (instantaneous)",
    "phi_raw": "yaw (instantaneous)",
    "e_t": "translation error x_d - x (eq 22)",
    "e_r": "rotation error phi_d - phi (eq 23)",
    "u_t": "translation controller output",
    "u_r": "rotation controller output",
    "V_e": "voltage of motor e",
    "V_d": "voltage of motor d",
    "J_t": "translation identifier Jacobian dx(k+1)/du_t(k)",
    "J_r": "rotation identifier Jacobian dphi(k+1)/du_r(k)",
    "y_hat_t": "translation identifier prediction of x(k+1)",
    "y_hat_r": "rotation identifier prediction of phi(k+1)",
    "sat_t": "translation controller output saturated (1) or not (0)",
    "sat_r": "rotation controller output saturated (1) or not (0)",
}


@dataclass(frozen=True)
class Primitive:
    """A motion primitive: constant voltages and the steady rates they give (from the motion map).

    Attributes:
        V_e, V_d: motor voltages [V]; forward: steady forward speed [m/s]; yaw: steady yaw rate [rad/s].
    """

    V_e: float
    V_d: float
    forward: float
    yaw: float


@dataclass(frozen=True)
class LoopSettings:
    """Sampled-data settings of the closed loop.

    Attributes:
        ts: controller period T_c [s], a whole multiple of ``dt``.
        dt: plant step [s].
        filter_period: fixed averaging window of the measured x and φ [s], used when ``adaptive_filter`` is off
            and while no motor turns; default: one motor period at 3 V, 2π/Ω(3 V) = 40.6 ms (plant.md T13).
        adaptive_filter: while both motors turn at one speed, average over one motor period at that speed (at
            most ``filter_max``), which removes the ripple at every voltage (default); otherwise, and with this
            off, average over ``filter_period``.
        filter_max: longest adaptive window [s].
        allocation: ``"mixer"`` (plant.md §1.6) or ``"primitives"`` (switching between ``primitives``).
        v_limit: motor voltage saturation [V].
        primitives: the primitives for ``"primitives"`` allocation.
        dwell: a chosen primitive is held at least this many controller samples.
        deadzone_inverse: V_min [V] of the mixer's dead-zone inverse (|V| ∈ (0, 3] → (V_min, 3]); 0 = off.
    """

    ts: float = 1e-2
    dt: float = 1e-5
    filter_period: float = 2.0 * math.pi / 154.76
    adaptive_filter: bool = True
    filter_max: float = 0.1
    allocation: str = "mixer"
    v_limit: float = 3.0
    primitives: tuple[Primitive, ...] = ()
    dwell: int = 1
    deadzone_inverse: float = 0.0

    def __post_init__(self) -> None:
        check_real("LoopSettings.dt", self.dt, low=0.0, low_open=True)
        check_real("LoopSettings.ts", self.ts, low=self.dt)
        ratio = self.ts / self.dt
        if not math.isclose(ratio, round(ratio), rel_tol=1e-9):
            raise ParameterError(f"LoopSettings.ts = {self.ts!r} must be a whole multiple of dt = {self.dt!r}")
        check_real("LoopSettings.filter_period", self.filter_period, low=self.dt)
        check_real("LoopSettings.filter_max", self.filter_max, low=self.dt)
        check_real("LoopSettings.v_limit", self.v_limit, low=0.0, low_open=True)
        check_int("LoopSettings.dwell", self.dwell, low=1)
        check_real(
            "LoopSettings.deadzone_inverse", self.deadzone_inverse, low=0.0, high=self.v_limit, high_open=True
        )
        if self.allocation not in ("mixer", "primitives"):
            raise ParameterError(f"LoopSettings.allocation = {self.allocation!r}; allowed: 'mixer', 'primitives'")
        if self.allocation == "primitives" and not self.primitives:
            raise ParameterError("LoopSettings.allocation = 'primitives' needs a non-empty primitives table")

    @property
    def steps_per_sample(self) -> int:
        """Plant steps per controller sample."""
        return round(self.ts / self.dt)

    def new_filter(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Empty measurement-filter state (ring of running sums, [head, count, Σx, Σφ, window, adaptive,
        fixed window]) for :func:`stickslip.loop.filtered_advance`."""
        n_f = max(1, round(self.filter_period / self.dt))
        n_max = max(n_f, round(self.filter_max / self.dt))
        filt = np.array([0.0, 0.0, 0.0, 0.0, n_f, float(self.adaptive_filter), n_f], dtype=np.float64)
        return np.zeros((n_max + 1, 2)), filt

    def primitive_table(self) -> NDArray[np.float64]:
        """(n, 4) table [V_e, V_d, forward / max |forward|, yaw / max |yaw|] for the compiled allocation."""
        if not self.primitives:
            return np.zeros((1, 4))
        table = np.array([[p.V_e, p.V_d, p.forward, p.yaw] for p in self.primitives], dtype=np.float64)
        for col in (2, 3):
            top = np.max(np.abs(table[:, col]))
            if top > 0:
                table[:, col] /= top
        return table


@dataclass(frozen=True)
class ClosedLoopResult:
    """Every signal of a closed-loop run at the controller rate (names and units in ``LOG_COLUMNS``/``units``).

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
        return dict(_UNITS)

    def to_dataset(self) -> xr.Dataset:
        """The log as an :class:`xarray.Dataset` (dimension ``t``) with units and descriptions."""
        import xarray as xr

        data = {
            name: ("t", values, {"units": _UNITS[name], "long_name": _DESCRIPTIONS.get(name, name)})
            for name, values in self.signals.items()
            if name != "t"
        }
        attrs: dict[str, Any] = {f"param_{k}": v for k, v in dataclasses.asdict(self.params).items()}
        attrs.update({"ts": self.settings.ts, "dt": self.settings.dt, "allocation": self.settings.allocation})
        attrs.update({k: v for k, v in self.meta.items() if isinstance(v, int | float | str)})
        return xr.Dataset(data, coords={"t": ("t", self.signals["t"], {"units": "s"})}, attrs=attrs)

    def to_netcdf(self, path: str | Path) -> Path:
        """Write the log to NetCDF."""
        path = Path(path)
        from .runs.atomic import write_netcdf

        write_netcdf(self.to_dataset(), path)
        return path


def _as_reference(name: str, value: ArrayLike, n: int | None) -> NDArray[np.float64]:
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        if n is None:
            raise ParameterError(f"{name}: a constant reference needs t_end")
        a = np.full(n, float(a))
    a = np.ascontiguousarray(a.ravel())
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} must be finite numbers, one per controller sample")
    return a


def run_closed_loop(
    params: RobotParams,
    x_d: ArrayLike,
    phi_d: ArrayLike,
    controller_t: NeuralPID | FixedPID,
    controller_r: NeuralPID | FixedPID,
    identifier_t: NeuralIdentifier,
    identifier_r: NeuralIdentifier,
    settings: LoopSettings | None = None,
    *,
    t_end: float | None = None,
    params_after: RobotParams | None = None,
    t_change: float | None = None,
) -> ClosedLoopResult:
    """Run the two-loop closed loop of Fig. 11 on the robot, from rest.

    Args:
        params: robot parameters.
        x_d, phi_d: references [m], [rad], one value per controller sample (or constants, with ``t_end``).
        controller_t, controller_r: translation and rotation controllers (used from, and left in, their state).
        identifier_t, identifier_r: their identifiers (likewise).
        settings: sampling, filter and allocation.
        t_end: horizon [s] for constant references.
        params_after, t_change: switch the plant to ``params_after`` at ``t_change`` [s] (robustness runs).

    Raises:
        ParameterError: bad settings, before any work.
        LoopDivergedError: a NaN or inf appeared; ``partial`` holds the :class:`ClosedLoopResult` up to then.
    """
    settings = LoopSettings() if settings is None else settings
    if settings.dt > params.max_stable_dt:
        raise ParameterError(
            f"LoopSettings.dt = {settings.dt!r} is above the stability limit {params.max_stable_dt:.3g}"
        )
    n = None if t_end is None else round(check_real("t_end", t_end, low=settings.ts) / settings.ts)
    xd = _as_reference("x_d", x_d, n)
    pd = _as_reference("phi_d", phi_d, xd.size if n is None else n)
    if xd.size != pd.size:
        raise ParameterError(f"x_d has {xd.size} samples and phi_d {pd.size}; they must match")
    n = xd.size
    if (params_after is None) != (t_change is None):
        raise ParameterError("give both params_after and t_change, or neither")
    k_change = n + 1
    p_after = plant.pack_params(params)
    if params_after is not None:
        if settings.dt > params_after.max_stable_dt:
            raise ParameterError(f"dt = {settings.dt!r} is above params_after's stability limit")
        k_change = round(check_real("t_change", t_change, low=0.0) / settings.ts)
        p_after = plant.pack_params(params_after)

    s = plant.initial_state()
    ring, filt = settings.new_filter()
    log = np.full((n, loop.N_LOG), np.nan)
    allocation = loop.MIXER if settings.allocation == "mixer" else loop.PRIMITIVES
    done, fault = loop.closed_loop_kernel(
        s, plant.pack_params(params), p_after, k_change, settings.dt, settings.steps_per_sample,
        xd, pd, ring, filt,
        *controller_t.kernel_args(), *controller_r.kernel_args(),
        *identifier_t.kernel_args(), *identifier_r.kernel_args(),
        allocation, settings.v_limit, settings.deadzone_inverse, settings.primitive_table(), settings.dwell, log,
    )  # fmt: skip
    meta = {
        "t_change": -1.0 if t_change is None else float(t_change),
        "final_state": s,
        "filter_ring": ring,
        "filter_state": filt,
    }
    result = ClosedLoopResult(
        {name: log[:done, i].copy() for i, name in enumerate(loop.LOG_COLUMNS)}, params, settings, meta
    )
    if fault:
        signal, block = loop.FAULTS[fault]
        raise LoopDivergedError(done * settings.ts, signal, block, result)
    return result
