"""The robot's cycle-averaged local model as a python-control ``StateSpace`` (extra ``stickslip[control]``).

Averaged over its motor cycles, the robot is a kinematic vehicle whose body-frame rates (forward speed v,
lateral speed w, yaw rate r) are set by the motors' common voltage |V| and phase relation ψ (plant.md §1.7,
:mod:`stickslip.robot.maps`): (v, w, r) = F(spin, |V|, ψ), the phase map. At an operating point (spin, V₀, ψ₀) with
rates (v₀, w₀, r₀), the deviations of the pose from its nominal motion, in the frame of the robot at the point
(heading 0), obey to first order

    ẋ = δv − w₀ φ,   ẏ = δw + v₀ φ,   φ̇ = δr,     (δv, δw, δr) = J (δV, δψ),   J = ∂F/∂(|V|, ψ),

the planar kinematics ẋ = v cos φ − w sin φ, ẏ = v sin φ + w cos φ linearised at φ = 0. J comes from the
phase map by central differences (:func:`operating_point`). Motors with a lag (``tau_m`` > 0) add the motor
speed as a state: δω̇ = (Ω′(V₀) δV − δω) / τ_m, the rates then follow δω, not δV. ψ is an input: the relation
the motors hold (the phase allocation steers it within a controller period; ψ̇ = ω_d − s ω_e).

:func:`loop_model` is the single-input model a translation PID sees through one of the loop's allocations:
u_t [V] → filtered x [m], an integrator with the allocation's gain and the loop's delays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from stickslip.common.validation import ParameterError, check_real
from stickslip.robot.actuator import motor_speed
from stickslip.robot.maps import SPINS, phase_map
from stickslip.robot.params import RobotParams
from stickslip.robot.plant import PLANT_DT

if TYPE_CHECKING:  # pragma: no cover
    import control

    from stickslip.control.closed_loop import LoopSettings

__all__ = ["OperatingPoint", "local_model", "loop_model", "operating_point"]

INPUTS = ("V", "psi")
"""Inputs of :func:`local_model`: common motor voltage magnitude |V| [V], phase relation ψ [rad]."""
OUTPUTS = ("x", "y", "phi", "forward", "lateral", "yaw")
"""Outputs of :func:`local_model`: pose deviation x, y [m], φ [rad]; rate deviations v, w [m/s], r [rad/s]."""


def _control() -> Any:
    try:
        import control
    except ImportError:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "stickslip.interop.lti needs python-control, which is not installed; install the extra: "
            "pip install 'stickslip[control]'"
        ) from None
    return control


@dataclass(frozen=True)
class OperatingPoint:
    """A point of the phase map and the map's slopes there.

    Attributes:
        spin: spin signs of motors e and d (``"++"``, ``"--"``, ``"+-"``, ``"-+"``;
        :data:`stickslip.robot.maps.SPINS`).
        voltage: |V| [V]; relation: ψ [rad].
        rates: steady (forward [m/s], lateral [m/s], yaw [rad/s]) at the point.
        jacobian: 3 × 2, ∂(forward, lateral, yaw)/∂(|V|, ψ) [m/(s V), m/(s rad); rad/(s V), 1/s].
        omega: the motors' speed there, motor_gain · Ω(V) [rad/s]; domega_dv: its slope [rad/(s V)].
        one_sided: True when the voltage slope is a backward difference (at 3 V eq 20 is clamped above).
        dv, dpsi: the difference steps [V], [rad].
    """

    spin: str
    voltage: float
    relation: float
    rates: tuple[float, float, float]
    jacobian: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    omega: float
    domega_dv: float
    one_sided: bool
    dv: float
    dpsi: float


def operating_point(
    params: RobotParams | None = None,
    *,
    spin: str = "++",
    voltage: float = 3.0,
    relation: float = 1.9635,
    dv: float = 0.02,
    dpsi: float = 0.02,
    t_settle: float = 0.3,
    t_measure: float = 0.5,
    dt: float = PLANT_DT,
) -> OperatingPoint:
    """The steady rates at (``spin``, ``voltage``, ``relation``) and their slopes, from the phase map.

    Runs :func:`stickslip.robot.maps.phase_map` on the 3 × 3 grid (|V| ± ``dv``) × (ψ ± ``dpsi``) (2 × 3 at 3 V,
    where eq 20 is clamped above: a backward difference) and takes central differences. The default point is
    plant.md §1.7's fast forward relation (equal spin, 3 V, ψ = 1.9635 rad = 15 · 2π/48: 6.61 mm/s at Table 1).
    """
    params = RobotParams() if params is None else params
    if not isinstance(params, RobotParams):
        raise ParameterError(f"operating_point params must be a RobotParams, got {type(params).__name__}")
    if spin not in SPINS:
        raise ParameterError(f"operating_point spin = {spin!r}; allowed: {', '.join(SPINS)}")
    dv = check_real("operating_point dv", dv, low=0.0, low_open=True, high=0.2)
    dpsi = check_real("operating_point dpsi", dpsi, low=0.0, low_open=True, high=0.5)
    v0 = check_real("operating_point voltage", voltage, low=0.2 + dv, low_open=True, high=3.0)
    psi0 = check_real("operating_point relation", relation)
    one_sided = v0 + dv > 3.0
    volts = (v0 - dv, v0) if one_sided else (v0 - dv, v0, v0 + dv)
    ds = phase_map(params, voltages=volts, relations=(psi0 - dpsi, psi0, psi0 + dpsi), spins=(spin,),
                   t_settle=t_settle, t_measure=t_measure, dt=dt)  # fmt: skip
    rates = np.stack([ds[v].values[0] for v in ("forward_speed", "lateral_speed", "yaw_rate")])  # (3, V, ψ)
    c = 1  # the centre voltage is index 1 in both layouts
    d_psi = (rates[:, c, 2] - rates[:, c, 0]) / (2.0 * dpsi)
    d_v = (rates[:, 1, 1] - rates[:, 0, 1]) / dv if one_sided else (rates[:, 2, 1] - rates[:, 0, 1]) / (2 * dv)
    w = params.motor_gain * np.asarray(motor_speed(np.array([v0 - dv, v0, min(v0 + dv, 3.0)])))
    dw = (w[1] - w[0]) / dv if one_sided else (w[2] - w[0]) / (2 * dv)
    jac = tuple((float(d_v[i]), float(d_psi[i])) for i in range(3))
    return OperatingPoint(spin, v0, psi0, tuple(float(r) for r in rates[:, c, 1]), jac,  # type: ignore[arg-type]
                          float(w[1]), float(dw), one_sided, dv, dpsi)  # fmt: skip


def local_model(
    params: RobotParams | None = None, *, point: OperatingPoint | None = None, **point_options: Any
) -> control.StateSpace:
    """The cycle-averaged local model at an operating point as a continuous-time ``control.StateSpace``.

    Inputs ``V`` (deviation of the common voltage magnitude [V]) and ``psi`` (of the phase relation [rad]);
    states ``x``, ``y`` [m], ``phi`` [rad] (the pose deviation in the frame of the robot at the point), plus
    ``omega`` [rad/s] (the motors' speed deviation) when ``params.tau_m`` > 0; outputs ``x``, ``y``, ``phi``
    and the rate deviations ``forward``, ``lateral`` [m/s], ``yaw`` [rad/s] (module docstring for the
    equations). ``point`` is an :func:`operating_point` (else one is computed with ``point_options``, e.g.
    ``spin="+-", voltage=2.6, relation=0.0``). Select a channel by name: ``sys["x", "psi"]``.
    """
    params = RobotParams() if params is None else params
    if point is None:
        point = operating_point(params, **point_options)
    elif point_options:
        raise ParameterError(f"local_model: give point or {', '.join(sorted(point_options))}, not both")
    ct = _control()
    v0, w0, _ = point.rates
    J = np.asarray(point.jacobian)  # (3, 2)
    lag = params.tau_m > 0.0
    n = 4 if lag else 3
    A = np.zeros((n, n))
    B = np.zeros((n, 2))
    C = np.zeros((6, n))
    D = np.zeros((6, 2))
    A[0, 2] = -w0
    A[1, 2] = v0
    C[0:3, 0:3] = np.eye(3)
    if lag:
        if point.domega_dv == 0.0:
            raise ParameterError(f"local_model: eq 20 is flat at voltage = {point.voltage!r} V; no speed input")
        per_omega = J[:, 0] / point.domega_dv  # rates per rad/s of motor speed
        A[0:3, 3] = per_omega
        A[3, 3] = -1.0 / params.tau_m
        B[3, 0] = point.domega_dv / params.tau_m
        B[0:3, 1] = J[:, 1]
        C[3:6, 3] = per_omega
        D[3:6, 1] = J[:, 1]
    else:
        B[0:3, :] = J
        D[3:6, :] = J
    states = ["x", "y", "phi"] + (["omega"] if lag else [])
    spin = {"++": "equal", "--": "equal_back", "+-": "opposite", "-+": "opposite_back"}[point.spin]
    name = f"stickslip_{spin}_{round(point.voltage * 1000)}mV_psi{round(point.relation * 1000)}mrad"
    return ct.ss(A, B, C, D, inputs=list(INPUTS), outputs=list(OUTPUTS), states=states, name=name)


def _pade_delay(ct: Any, tau: float, order: int = 2) -> Any:
    num, den = ct.pade(tau, order)
    return ct.tf(num, den)


def loop_model(
    params: RobotParams | None = None,
    settings: LoopSettings | None = None,
    *,
    u_limit: float = 3.0,
    voltage: float = 2.6,
    point: OperatingPoint | None = None,
) -> control.StateSpace:
    """The model u_t [V] → filtered x [m] of the translation loop through ``settings.allocation``.

    G(s) = K e^(−sτ) / s (the delay by its second-order Padé approximant), continuous time: discretise it with
    the controller's zero-order hold (``control.c2d(G, settings.ts)``), which adds the half-period of the hold.

    - Phase allocation: a loop output u asks for the fraction u / u_limit of the phase map's largest forward
      speed (:meth:`~stickslip.control.allocation.PhaseAllocator.reach`), so K = reach / u_limit [m/(s V)]
      (``u_limit``:
      the translation controller's output limit); τ = one
      controller period to steer the relation + half the filter's fixed window (the motors' speeds differ while
      steering, so the filter averages over ``settings.filter.period``).
    - Mixer: V_e = −V_d = |V| with the relation held at 0 (``+-`` spin, plant.md §1.6): K = ∂v/∂|V| at
      ``voltage`` (the operating point, :func:`operating_point` at ψ = 0, or ``point``) × the dead-zone inverse's
      slope (v_limit − V_min) / v_limit; τ = half a motor period at that voltage (the adaptive filter's window).

    The primitives allocation switches between a few voltage pairs and has no local linear model (refused).
    """
    from stickslip.control.allocation import Mixer, PhaseAllocator
    from stickslip.control.closed_loop import LoopSettings

    params = RobotParams() if params is None else params
    settings = LoopSettings() if settings is None else settings
    u_limit = check_real("loop_model u_limit", u_limit, low=0.0, low_open=True)
    ct = _control()
    alloc = settings.allocation
    filt = settings.filter
    if isinstance(alloc, PhaseAllocator):
        reach, _ = alloc.reach(params)
        gain = reach / u_limit
        tau = settings.ts + 0.5 * filt.period
    elif isinstance(alloc, Mixer):
        if point is None:
            point = operating_point(params, spin="+-", voltage=voltage, relation=0.0)
        slope = point.jacobian[0][0]
        v_min = alloc.deadzone_inverse
        gain = slope * ((settings.v_limit - v_min) / settings.v_limit if v_min > 0 else 1.0)
        window = 2.0 * math.pi / point.omega if filt.adaptive and point.omega > 0 else filt.period
        tau = 0.5 * min(window, filt.max_window)
    else:
        raise ParameterError(
            f"loop_model: allocation {settings.allocation_name!r} has no local linear model; allowed: phase, mixer"
        )
    integrator = ct.tf([gain], [1.0, 0.0])
    g = ct.series(_pade_delay(ct, tau), integrator)
    sys = ct.ss(g, inputs=["u_t"], outputs=["x"], name=f"translation_loop_{settings.allocation_name}")
    return sys
