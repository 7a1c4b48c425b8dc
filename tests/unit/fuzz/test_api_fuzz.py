"""The Python API under random input (hypothesis): each public constructor and entry point either refuses with a
one-line ParameterError naming the parameter, or accepts a value that lies in its documented range."""

from __future__ import annotations

import dataclasses
import math
from numbers import Real

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import stickslip as ss
from stickslip.common.validation import ParameterError

WILD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**64), max_value=2**64),
    st.sampled_from(
        [
            0,
            1,
            -1,
            0.5,
            1e-300,
            1e300,
            "1",
            "",
            "nan",
            None,
            True,
            False,
            [],
            [1.0, 2.0],
            (1, 2, 3),
            np.nan,
            np.float32(2.0),
            np.int64(3),
            np.array([1.0]),
            np.zeros((2, 2)),
            1j,
        ]
    ),
    st.text(max_size=6),
)
pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")  # an overflow or invalid cast is a failure too

FAST = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
DEEP = settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _one_line(err: ParameterError, *names: str) -> None:
    text = str(err)
    assert "\n" not in text and text.strip(), repr(text)
    assert any(n in text for n in names), (names, text)


ROBOT_FIELDS = ss.RobotParams.field_names()


ROBOT = dict(field=st.sampled_from(ROBOT_FIELDS), value=WILD)


def _robot_params(field, value) -> None:
    try:
        p = dataclasses.replace(ss.RobotParams(), **{field: value})
    except ParameterError as err:
        _one_line(err, f"RobotParams.{field}")
        return
    got = getattr(p, field)
    assert isinstance(got, float) and math.isfinite(got)
    assert not isinstance(value, bool | str) and value is not None


def _config_fields(cls) -> list[str]:  # type: ignore[no-untyped-def]
    return [f.name for f in dataclasses.fields(cls)]


REQUIRED = {ss.NeuralPIDConfig: {"kp_max": 600.0, "ki_max": 300.0, "kd_max": 50.0},
            ss.FixedPIDConfig: {"kp": 600.0, "ki": 300.0, "kd": 50.0}, ss.NeuralIdentifierConfig: {}}  # fmt: skip


CONFIGS = dict(
    cls=st.sampled_from([ss.NeuralPIDConfig, ss.FixedPIDConfig, ss.NeuralIdentifierConfig]), data=st.data()
)


def _configs(cls, data) -> None:
    field = data.draw(st.sampled_from(_config_fields(cls)))
    value = data.draw(WILD)
    try:
        cfg = cls(**{**REQUIRED[cls], field: value})
    except ParameterError as err:
        _one_line(err, field)
        return
    got = getattr(cfg, field)
    assert not isinstance(value, str) or isinstance(got, str), (field, value, got)  # text is not a number
    if isinstance(got, float):
        assert math.isfinite(got), (field, got)


SIMULATE = dict(
    t_end=st.one_of(WILD, st.floats(min_value=1e-5, max_value=2e-3)),
    voltages=st.one_of(WILD, st.tuples(WILD, WILD), st.just((3.0, -3.0))),
    phases=st.one_of(st.just((0.0, 0.0)), st.tuples(WILD, WILD)),
)


def _simulate(t_end, voltages, phases) -> None:
    try:
        r = ss.simulate(voltages=voltages, t_end=t_end, phases=phases, max_memory=64e6)
    except ParameterError as err:
        _one_line(err, "t_end", "voltages", "phases", "record_every", "max_memory", "sample_period")
        return
    assert isinstance(t_end, Real) and not isinstance(t_end, bool) and 0 < t_end <= 1e6
    assert np.all(np.isfinite(r.t)) and r.t[-1] <= t_end + 0.5e-5 + 1e-12  # t_end rounded to whole steps


ENVIRONMENT = dict(
    field=st.sampled_from(
        [
            "ts",
            "horizon",
            "v_limit",
            "x_tol",
            "phi_tol",
            "x_scale",
            "effort_weight",
            "pos_limit",
            "goal_x",
            "goal_phi",
            "randomize",
            "render_mode",
            "random_phases",
        ]
    ),
    value=WILD,
)


RELATED = {"ts": ("horizon",), "pos_limit": ("goal_x",)}
"""Arguments whose bounds come from another one: a refusal may name either."""


def _environment(field, value) -> None:
    from stickslip.envs import StickSlipEnv

    try:
        env = StickSlipEnv(**{field: value})
    except ParameterError as err:
        _one_line(err, field, *RELATED.get(field, ()))
        return
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)


SPEC_TEXT = st.one_of(st.text(max_size=16), st.sampled_from(
    ["0.2:0.5:4", "0.2:0.5:0", "0.5:0.2:3", "0:1:1e9", "1,2,3", "1,,2", "nan:1:3", "0.1:inf:3", "a:b:c", ":", ",",
     "0.1:0.2:3:4", "1e308:1e309:2", "uniform(0,1)", "loguniform(1,10)", "uniform(1,0)", "normal(0,1)", "3", "-1",
     "0..4", "5", "1,2,2", "2**40", "1e6"]))  # fmt: skip
GRID = dict(spec=SPEC_TEXT, which=st.sampled_from(["mu", "k", "ve", "t_end", "seeds", "sample", "set"]))


def _grid(spec, which) -> None:
    """A sweep planned from a random --grid (a robot field or an option), --seeds or --sample, and the command
    line's --set: refused in one line, or every case valid (its robot checked, its options parsed)."""
    from stickslip.cli.main import parse_overrides
    from stickslip.runs.sweep_plan import plan_sweep

    try:
        if which == "set":
            params, names = parse_overrides([f"mu={spec}"])
            assert names == ("mu",) and math.isfinite(params.mu) and params.mu >= 0
            return
        if which == "seeds":
            plan = plan_sweep("translate", {"mu": "0.3"}, seeds=spec)
        elif which == "sample":
            plan = plan_sweep("drive", sample={"mu": spec}, n=3)
        else:
            plan = plan_sweep("drive", {which: spec})
    except ParameterError as err:
        _one_line(err, which, "mu", "--grid", "--sample", "--seeds", "seed")
        return
    assert 0 < len(plan.cases) <= 100_000
    for case in plan.cases:
        assert isinstance(case.params, ss.RobotParams)
        assert all(isinstance(v, str) or math.isfinite(float(v)) for v in case.options.values()), case.options


# The default layer runs each property on 100 inputs; the slow layer on 1000 more each.
def _layers(body, strategies):  # type: ignore[no-untyped-def]
    return FAST(given(**strategies)(body)), pytest.mark.slow(DEEP(given(**strategies)(body)))


test_robot_params, test_robot_params_at_length = _layers(_robot_params, ROBOT)
test_configs, test_configs_at_length = _layers(_configs, CONFIGS)
test_simulate, test_simulate_at_length = _layers(_simulate, SIMULATE)
test_environment, test_environment_at_length = _layers(_environment, ENVIRONMENT)
test_grid, test_grid_at_length = _layers(_grid, GRID)
