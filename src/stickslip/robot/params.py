"""Physical parameters of the robot (paper Table 1), as a frozen, validated dataclass.

Vary one parameter with ``dataclasses.replace(params, mu=0.2)``: the copy is validated again.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

from stickslip.common.validation import ParameterError, check_real

__all__ = ["RobotParams"]

# (low bound, strict?, high bound, strict?) for each field; every field must also be finite.
_BOUNDS: dict[str, tuple[float, bool, float | None, bool]] = {
    "M": (0.0, True, None, False),
    "I": (0.0, True, None, False),
    "l": (0.0, True, None, False),
    "d1": (0.0, False, None, False),
    "h": (0.0, False, None, False),
    "m_e": (0.0, False, None, False),
    "m_d": (0.0, False, None, False),
    "r_e": (0.0, False, None, False),
    "r_d": (0.0, False, None, False),
    "mu": (0.0, False, None, False),
    "k": (0.0, True, None, False),
    "g": (0.0, True, None, False),
    "tau_m": (0.0, False, 10.0, False),
    "mismatch": (-0.5, True, 0.5, True),
    "motor_gain": (0.0, True, 10.0, False),
}


@dataclass(frozen=True)
class RobotParams:
    """Stick-slip robot with three elastic legs and two eccentric-mass motors (paper Table 1, spec plant.md §1.1).

    All values are SI. The motor winding R = 11.2 Ω and L = 0.102 mH of Table 1 are not fields: the static
    actuator map of eq 20 is the whole actuator model (plant.md §2.7).

    Attributes:
        M: total mass [kg].
        I: yaw inertia about the centre of mass [kg m²].
        l: side of the equilateral triangle of legs [m].
        d1: lateral offset of each motor from the centre line [m].
        h: height of the centre of mass above the ground [m].
        m_e: eccentric mass of motor e [kg].
        m_d: eccentric mass of motor d [kg].
        r_e: eccentricity of motor e [m].
        r_d: eccentricity of motor d [m].
        mu: Coulomb friction coefficient, static = kinetic [-].
        k: tangential stiffness of each leg [N/m].
        g: gravitational acceleration [m/s²].
        tau_m: time constant of a first-order lag of each motor's speed [s]; 0 = the static map of eq 20.
        mismatch: speed mismatch ε of motor d, ω_d = (1 + ε) Ω(V_d) [-], |ε| < 0.5; 0 = identical motors.
        motor_gain: scale of both motors' speed (motor constant) [-]; 1 = eq 20 as fitted.

    The last three describe motors that are not ideal (defaults: the paper's ideal motors). They act on
    every input, voltages through eq 20 and motor speeds given directly alike: the commanded speed
    ω_cmd becomes the target motor_gain · (1, 1 + ε) · ω_cmd, which the motor speed follows with lag tau_m.
    """

    M: float = 7.2e-3
    I: float = 9.2e-7  # noqa: E741 - the paper's symbol
    l: float = 0.04  # noqa: E741 - the paper's symbol
    d1: float = 0.01
    h: float = 5.7e-3
    m_e: float = 9e-4
    m_d: float = 9e-4
    r_e: float = 1.061e-3
    r_d: float = 1.061e-3
    mu: float = 0.36
    k: float = 72_509.185
    g: float = 9.807
    tau_m: float = 0.0
    mismatch: float = 0.0
    motor_gain: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            low, low_open, high, high_open = _BOUNDS[f.name]
            value = check_real(
                f"RobotParams.{f.name}",
                getattr(self, f.name),
                low=low,
                low_open=low_open,
                high=high,
                high_open=high_open,
            )
            object.__setattr__(self, f.name, value)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the fields, in declaration order."""
        return tuple(f.name for f in fields(cls))

    def replace(self, **changes: float) -> RobotParams:
        """Return a validated copy with ``changes`` applied; unknown names raise :class:`ParameterError`."""
        unknown = sorted(set(changes) - set(self.field_names()))
        if unknown:
            raise ParameterError(
                f"unknown RobotParams field(s) {', '.join(unknown)}; valid names: {', '.join(self.field_names())}"
            )
        return dataclasses.replace(self, **changes)

    @property
    def leg_positions(self) -> tuple[tuple[float, float], ...]:
        """Body-frame positions (x, y) [m] of legs a, b, c (plant.md §1.1)."""
        s3 = math.sqrt(3.0)
        return (
            (s3 * self.l / 6.0, self.l / 2.0),
            (-s3 * self.l / 3.0, 0.0),
            (s3 * self.l / 6.0, -self.l / 2.0),
        )

    @property
    def max_stable_dt(self) -> float:
        """Largest stable semi-implicit Euler step [s]: 2 / fastest leg mode (translation or yaw), plant.md §4."""
        w_translation = math.sqrt(3.0 * self.k / self.M)
        w_yaw = math.sqrt(self.k * self.l**2 / self.I)
        return 2.0 / max(w_translation, w_yaw)


def param_unit(name: str) -> str:
    """The SI unit of RobotParams field ``name`` as its docstring gives it (``"kg"``, ``"N/m"``; ``"1"`` for the
    dimensionless ones), or ``""`` for an unknown name."""
    import re

    for line in (RobotParams.__doc__ or "").splitlines():
        m = re.match(rf"\s+{re.escape(name)}: .*?\[([^\]]+)\]", line)
        if m:
            return "1" if m.group(1) == "-" else m.group(1)
    return ""
