"""The control design: controllers and identifiers of both loops, and how the defaults were chosen."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from stickslip.common.validation import ParameterError
from stickslip.control.allocation import PhaseAllocator
from stickslip.control.closed_loop import LoopSettings
from stickslip.control.controller import FixedPID, FixedPIDConfig, NeuralPID, NeuralPIDConfig
from stickslip.control.estimators import GainEstimatorConfig, estimator_code
from stickslip.control.identifier import NeuralIdentifier, NeuralIdentifierConfig
from stickslip.control.map_learning import MapLearning
from stickslip.control.sampling import TS, pid_period  # TS re-exported: the default controller period

__all__ = [
    "DESIGNS",
    "TS",
    "ControlDesign",
    "default_design",
    "design_named",
    "design_settings",
    "make_controllers",
    "make_identifiers",
    "paper_design",
    "safe_design",
    "with_estimator",
]

HAND_T = (600.0, 300.0, 50.0)
"""Hand design of the translation PID: 3 V for a 5 mm error, integral time 2 s, derivative time 83 ms."""
HAND_R = (60.0, 30.0, 5.0)
"""Hand design of the rotation PID: 3 V for 0.05 rad, same times."""


@dataclass(frozen=True)
class ControlDesign:
    """The controllers and identifiers of both loops, and the fixed PID's gains (the tuning's start point).

    Attributes:
        neural_t, neural_r: neural self-tuning PIDs of the translation and rotation loops.
        ident_t, ident_r: their identifiers.
        fixed_t, fixed_r: (Kp, Ki, Kd) of the fixed PIDs [V/m, V/(m s), V s/m] and [V/rad, V/(rad s), V s/rad].
        map_learning: online learning of the phase allocator's map (:mod:`stickslip.control.map_learning`) in
            the runs of this design's neural controllers; None = the map as given. Applied by
            :func:`design_settings`.
        identify_motors: the phase allocator identifies the motors' lag online in those runs
            (:mod:`stickslip.control.motor_id`; ``PhaseAllocator.identify_motors``).
    """

    neural_t: NeuralPIDConfig
    neural_r: NeuralPIDConfig
    ident_t: NeuralIdentifierConfig
    ident_r: NeuralIdentifierConfig
    fixed_t: tuple[float, float, float]
    fixed_r: tuple[float, float, float]
    map_learning: MapLearning | None = None
    identify_motors: bool = False

    @property
    def ts(self) -> float:
        """The controller period T_c [s] the design's controllers are built for (their scales depend on it): the
        neural configs' ``ts``, or the default :data:`~stickslip.control.sampling.TS` when left at None."""
        return pid_period("design", self.neural_t.ts)


def default_design(seed: int = 0, ts: float = TS) -> ControlDesign:
    """The documented default design (README "The closed loop").

    Translation: K_max is 8 × the hand design :data:`HAND_T` and η = 1, the lowest worst-case IAE over seeds in
    the ``neural-design`` study on ``translate``. Rotation: K_max is 2 × :data:`HAND_R`, η = 0.01.
    Inputs and cost are normalised by 1 mm (0.01 rad). ``jacobian_scale`` = 1e-5 m/V × (T_c / 1 s), i.e. 1e-7 m/V
    at T_c = 10 ms (rotation: 1e-2 rad/V × T_c / 1 s): the order of the identifiers' J_m in closed loop, not of
    the plant's own one-sample gain, which is two orders larger (through the phase allocation a full 3 V asks
    for 6.9 mm/s, 69 µm per 10 ms sample: 2.3e-5 m/V; through the mixer 3.42 mm/s, 1.1e-5 m/V). Both loops are
    told the sign of their plant gain
    (+1: a larger command moves the robot further forward, or turns it further), because online identification
    in closed loop, without excitation, often returns a one-step Jacobian of the wrong sign (see the README).
    """
    neural_t = NeuralPIDConfig(
        kp_max=8 * HAND_T[0], ki_max=8 * HAND_T[1], kd_max=8 * HAND_T[2], ts=ts, u_limit=3.0, hidden=6, eta=1.0,
        e_scale=1e-3, i_scale=1e-3, d_scale=1e-3, y_scale=1e-3, u_scale=3.0, jacobian_scale=1e-5 * ts,
        jacobian_sign=1, seed=seed,
    )  # fmt: skip
    neural_r = NeuralPIDConfig(
        kp_max=2 * HAND_R[0], ki_max=2 * HAND_R[1], kd_max=2 * HAND_R[2], ts=ts, u_limit=3.0, hidden=6, eta=0.01,
        e_scale=1e-2, i_scale=1e-2, d_scale=1e-2, y_scale=1e-2, u_scale=3.0, jacobian_scale=1e-2 * ts,
        jacobian_sign=1, seed=seed + 1,
    )  # fmt: skip
    ident_t = NeuralIdentifierConfig(
        n_u=2, n_y=2, hidden=8, eta=0.05, u_scale=3.0, y_scale=0.02, residual=True, dy_scale=3.42e-3 * ts,
        seed=seed + 2,
    )  # fmt: skip
    ident_r = NeuralIdentifierConfig(
        n_u=2, n_y=2, hidden=8, eta=0.05, u_scale=3.0, y_scale=0.2, residual=True, dy_scale=0.1 * ts,
        seed=seed + 3,
    )  # fmt: skip
    return ControlDesign(neural_t, neural_r, ident_t, ident_r, HAND_T, HAND_R)


def paper_design(seed: int = 0, ts: float = TS) -> ControlDesign:
    """The paper's design kept as it is (issue 9, item 5): what the paper states, nothing we added.

    The paper (§2-2) gives the learning rate η = 0.01 (eqs 11–15, "determined by trial and error"), the cost
    E = ½ e_c² (eq 10) and the plant Jacobian J_p ≈ J_m from the identifier (eq 16), and nothing else. So,
    against :func:`default_design`: η = 0.01 in both loops (ours: 1 in translation) and no known sign of the plant
    gain (``jacobian_sign`` = 0: every sample is learned from, whatever the sign of J_m). "Eqs 10–16 literally"
    is read as control.md §1 reads them: the gradient of E through J_m by the full chain rule (eqs 12–15 as
    printed drop ∂u/∂K and f′, which spec control.md calls a misprint); the compiled law is the same as ours.
    Sampling: the paper gives no controller period (its Simulink model is continuous); it learns on every
    controller sample, as ours does, at the same T_c = ``ts`` [s]. Where the paper is silent (hidden units, K_max,
    input normalisation, the identifier) the choices are ours and the same as the default, so that a table row
    of ``paper`` against ``neural`` shows what η and the sign bought.
    """
    d = default_design(seed=seed, ts=ts)
    return dataclasses.replace(
        d,
        neural_t=dataclasses.replace(d.neural_t, eta=0.01, jacobian_sign=0),
        neural_r=dataclasses.replace(d.neural_r, eta=0.01, jacobian_sign=0),
    )


SAFE_T: dict[str, Any] = {
    "normalised": True,
    "leakage": 0.1,
    "dead_band": 2e-5,
    "gain_rate": 0.05,
    "kp_min": 0.1 * HAND_T[0],
}
"""The safe-adaptation settings of the translation loop (:func:`safe_design`; units: dead band [m], Kp_min
[V/m], leakage and gain rate [1])."""
SAFE_R: dict[str, Any] = {
    "normalised": True,
    "leakage": 0.1,
    "dead_band": 1e-3,
    "gain_rate": 0.05,
    "kp_min": 0.1 * HAND_R[0],
}
"""The same for the rotation loop (dead band [rad], Kp_min [V/rad])."""


def safe_design(seed: int = 0, ts: float = TS, only: tuple[str, ...] | None = None) -> ControlDesign:
    """The default design with safe adaptation (issue 9, item 4; :mod:`stickslip.control.controller`): normalised
    gradient, leakage σ = 0.1 towards the initial weights, a dead band of 20 µm (1e-3 rad), gains moving at most
    5 % of K_max a sample, and Kp ≥ 0.1 × the hand design's Kp. ``only``: just these of the settings
    (:data:`SAFE_T` keys; the ablation). The values were chosen on the nominal robot (translate and
    track-staircase, 3 seeds): the 5 % rate is the issue's target on a gain jump, the others the smallest round
    values that keep every network output off its bounds there (``stickslip run safe-adaptation``)."""
    d = default_design(seed=seed, ts=ts)
    keys = tuple(SAFE_T) if only is None else only
    unknown = [k for k in keys if k not in SAFE_T]
    if unknown:
        raise ParameterError(f"safe-adaptation setting {unknown[0]!r}; allowed: {', '.join(SAFE_T)}")
    return dataclasses.replace(
        d,
        neural_t=dataclasses.replace(d.neural_t, **{k: SAFE_T[k] for k in keys}),
        neural_r=dataclasses.replace(d.neural_r, **{k: SAFE_R[k] for k in keys}),
    )


DESIGNS: dict[str, Callable[..., ControlDesign]] = {"neural": default_design, "paper": paper_design,
                                                    "safe": safe_design}  # fmt: skip
"""The named designs (``--opt design=NAME``): ``neural`` (the README default), ``paper`` (the paper's) and
``safe`` (the default with safe adaptation), then the estimator and map-learning designs (issue 9, item 3):
``mfac``, ``rls``, ``map-learning``, ``rls-map-learning``, ``safe-map-learning`` (appended below)."""


F_NOMINAL = 6.98e-3
"""Reach of the nominal robot through the phase allocation [m/s] (its phase map's largest |forward| at 3 V)."""
R_NOMINAL = 0.146
"""Yaw reach of the nominal robot through the phase allocation [rad/s]."""


def with_estimator(design: ControlDesign, estimator: str) -> ControlDesign:
    """``design`` with both identifiers replaced by the gain estimator ``estimator`` (``neural``: unchanged).

    The estimators model the one-sample increment (``residual``, as the network does) and start from the nominal
    robot's one-sample gain through the phase allocation, φ̂(1) = reach / u_limit × T_c: 6.98 mm/s / 3 V × T_c
    [m/V] (2.3e-5 m/V at 10 ms) and 0.146 rad/s / 3 V × T_c [rad/V], sign +1 (the known sign, as the default
    design's controllers are told). Unlike the network's J_m (≈ 1e-7 m/V in closed loop), their J is of that
    order, so each controller's ``jacobian_scale`` is set to φ̂(1): the learning step then has the size it has
    in the default design when J equals its starting value. MFAC: η = 0.5, μ = 1 V², ε_φ = 1 % of φ̂(1),
    ε_u = 1e-4 V. RLS: λ = 0.99 (a memory of ~100 samples), P(0) = 10 I, trace P ≤ 1e3, floor 10 % of φ̂(1).
    """
    code = estimator_code(estimator)
    if code == 0:
        return design
    ts = design.ts
    out = []
    for ident, ctl, reach in ((design.ident_t, design.neural_t, F_NOMINAL), (design.ident_r, design.neural_r,
                                                                             R_NOMINAL)):  # fmt: skip
        phi0 = reach / ctl.u_limit * ts
        gain = GainEstimatorConfig(phi0=phi0, eta=0.5, mu=1.0, eps_phi=0.01 * phi0, eps_du=1e-4, forgetting=0.99,
                                   p0=10.0, p_max=1e3, sign=1, floor=0.1 * phi0)  # fmt: skip
        out.append((dataclasses.replace(ident, estimator=estimator, gain=gain),
                    dataclasses.replace(ctl, jacobian_scale=phi0)))  # fmt: skip
    return dataclasses.replace(design, ident_t=out[0][0], neural_t=out[0][1], ident_r=out[1][0],
                               neural_r=out[1][1])  # fmt: skip


def mfac_design(seed: int = 0, ts: float = TS) -> ControlDesign:
    """The default design with compact-form MFAC estimators in place of the neural identifiers."""
    return with_estimator(default_design(seed=seed, ts=ts), "mfac")


def rls_design(seed: int = 0, ts: float = TS) -> ControlDesign:
    """The default design with RLS estimators (forgetting, projected onto the known sign)."""
    return with_estimator(default_design(seed=seed, ts=ts), "rls")


def map_learning_design(seed: int = 0, ts: float = TS) -> ControlDesign:
    """The default design (neural identifiers) whose phase allocator learns its map online (defaults of
    :class:`~stickslip.control.map_learning.MapLearning`)."""
    return dataclasses.replace(default_design(seed=seed, ts=ts), map_learning=MapLearning())


def rls_map_learning_design(seed: int = 0, ts: float = TS) -> ControlDesign:
    """RLS estimators and the learning phase allocator together."""
    return dataclasses.replace(rls_design(seed=seed, ts=ts), map_learning=MapLearning())


def safe_map_learning_design(seed: int = 0, ts: float = TS) -> ControlDesign:
    """The safe-adaptation design (:func:`safe_design`) with the learning phase allocator."""
    return dataclasses.replace(safe_design(seed=seed, ts=ts), map_learning=MapLearning())


IDENTIFIED_LEARNING = MapLearning(model="fourier", settle=0.3, follow_speed=True, keep_loop_gain=True)
"""The map identification of :func:`identified_design`."""


def identified_design(seed: int = 0, ts: float = TS) -> ControlDesign:
    """The default design on an allocator that identifies what differs between robots (issue 16, item 2): the
    map model from the nominal map as its prior (holds of ≥ 0.3 s), the top speed followed with the loop gain
    kept (the translation controller fed e / ρ), and the motors' lag. No exploration: on the nominal robot it
    gives the default design's ``translate`` to the digit (exploration cost 20 % there). Chosen on the training
    population (seed 1, 16 robots): IAE over the limit, median / mean / worst 1.74 / 2.16 / 4.92 against the
    default design's 2.03 / 4.65 / 32.3."""
    d = default_design(seed=seed, ts=ts)
    return dataclasses.replace(d, map_learning=IDENTIFIED_LEARNING, identify_motors=True)


DESIGNS.update({"mfac": mfac_design, "rls": rls_design, "map-learning": map_learning_design,
                "rls-map-learning": rls_map_learning_design,
                "safe-map-learning": safe_map_learning_design, "identified": identified_design})  # fmt: skip


def design_settings(
    design: ControlDesign, settings: LoopSettings, pair: tuple[Any, Any] | None = None
) -> LoopSettings:
    """``settings`` with the design's map learning and motor identification applied to a phase allocator, for a
    run of the controller ``pair`` (only when one of them is adaptive: the fixed baselines keep the map as
    given); else unchanged."""
    adaptive = pair is None or any(getattr(c, "adaptive", False) for c in pair)
    learns = design.map_learning is not None or design.identify_motors
    if not learns or not adaptive or not isinstance(settings.allocation, PhaseAllocator):
        return settings
    alloc = settings.allocation
    alloc = dataclasses.replace(alloc, learning=design.map_learning or alloc.learning,
                                identify_motors=design.identify_motors or alloc.identify_motors)  # fmt: skip
    return dataclasses.replace(settings, allocation=alloc)


def design_named(name: str, seed: int = 0, ts: float = TS) -> ControlDesign:
    """The design called ``name`` (see :data:`DESIGNS`); an unknown name is refused listing the allowed ones."""
    if name not in DESIGNS:
        raise ParameterError(f"option design = {name!r}; allowed: {', '.join(DESIGNS)}")
    return DESIGNS[name](seed=seed, ts=ts)


def with_gain_scale(design: ControlDesign, multiplier: float, eta: float) -> ControlDesign:
    """``design`` with the translation K_max = ``multiplier`` × :data:`HAND_T` and learning rate ``eta``."""
    nt = dataclasses.replace(
        design.neural_t, kp_max=HAND_T[0] * multiplier, ki_max=HAND_T[1] * multiplier,
        kd_max=HAND_T[2] * multiplier, eta=eta,
    )  # fmt: skip
    return dataclasses.replace(design, neural_t=nt)


def make_controllers(
    design: ControlDesign,
    kind: str,
    fixed_t: tuple[float, float, float] | None = None,
    fixed_r: tuple[float, float, float] | None = None,
) -> tuple[NeuralPID | FixedPID, NeuralPID | FixedPID]:
    """Fresh (translation, rotation) controllers of ``kind`` ``"neural"`` or ``"fixed"`` (gains default to the
    design's)."""
    if kind == "neural":
        return NeuralPID(design.neural_t), NeuralPID(design.neural_r)
    if kind == "fixed":
        gt = design.fixed_t if fixed_t is None else fixed_t
        gr = design.fixed_r if fixed_r is None else fixed_r
        return FixedPID(FixedPIDConfig(*gt, ts=design.ts)), FixedPID(FixedPIDConfig(*gr, ts=design.ts))
    raise ParameterError(f"controller kind = {kind!r}; allowed: 'neural', 'fixed'")


def make_identifiers(design: ControlDesign) -> tuple[NeuralIdentifier, NeuralIdentifier]:
    """Fresh (translation, rotation) identifiers of ``design``."""
    return NeuralIdentifier(design.ident_t), NeuralIdentifier(design.ident_r)
