"""What each figure of the report shows, in a sentence: from the kind of figure its file name says (the part
after the experiment's name) and the experiment's own summary."""

from __future__ import annotations

from pathlib import Path

__all__ = ["caption"]

_KINDS = {
    "tracking": "The main loop's reference and response, x and its error e_t, the lateral drift Y, φ and its "
    "error e_r against time, for each controller on the same robot (shaded: the bands that count as arrived, "
    "±0.2 mm and ±0.01 rad; a vertical line: when a controller enters its band for good).",
    "gains": "The PID gains Kp, Ki, Kd of the translation (left) and rotation (right) loops against time: the "
    "neural PID's as it tunes them, the fixed PID's constant.",
    "identifier": "The neural identifiers: each loop's Jacobian estimate J_m = ∂ŷ/∂u and its one-step prediction "
    "error against time.",
    "voltages": "The controllers' outputs u_t and u_r, and the motor voltages V_e and V_d they become, against "
    "time.",
    "plane": "The robot seen from above: its centre's trace for each controller, the path or goal, where it "
    "started and ended, and the robot drawn at a few instants with their times.",
    "3V": "X, Y and φ against time for each value swept, both motors at 3 V.",
    "455p6rad_s": "X, Y and φ against time for each value swept, both motors at 455.6 rad/s.",
    "speed": "The steady forward speed against the value swept, at 455.6 rad/s and at 3 V.",
    "phase-map": "The phase map's best rates against the value swept: the top forward and backward speeds and "
    "yaw rate over every spin, voltage and phase relation, and the relation where each occurs.",
    "friction": "The phase map's rates against the phase relation at several friction coefficients μ.",
    "limit_ratio": "Each controller variant's IAE over the robot's own limit, per test robot, against the "
    "robot's top speed: 1 is the best any controller could do on that robot.",
}

_FILES = {
    "premise": "The premise of eq 16: the share of checks, over motor phases, in which the plant's one-sample "
    "gain dx(k+1)/du(k) has its steady sign, per voltage and μ, at each sampling of the controller.",
}
"""Figures whose file is not named after their experiment."""


def caption(experiment: str, file_name: str, summary: str = "") -> str:
    """The caption of figure ``file_name`` of ``experiment``: what it shows, or the experiment's ``summary``
    when its only figure is the experiment itself (then with the file's name)."""
    stem = Path(file_name).stem
    if stem in _FILES:
        return _FILES[stem]
    kind = stem[len(experiment) + 1 :] if stem.startswith(f"{experiment}_") else ""
    if kind in _KINDS:
        return _KINDS[kind]
    what = summary[:1].upper() + summary[1:] if summary else stem.replace("-", " ").replace("_", " ")
    what = what.rstrip(".")
    return f"{what}: the {kind.replace('-', ' ')} case." if kind else f"{what}."
