"""Every experiment's options under random input (hypothesis): a clean refusal of the documented kind, or a value
that honours the option's declared range; never another exception, never an invalid value let through."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stickslip.common.validation import ParameterError
from stickslip.robot.params import RobotParams
from stickslip.runs import experiment as contract

REGISTRY = contract.load_catalogues()
OPTIONS = [(name, opt_name) for name, exp in REGISTRY.items() for opt_name in exp.options]

# Text the command line or a study file may carry: numbers written every way Python reads them and many it
# does not, with the edge values around them.
EDGE_TEXT = ["", " ", "nan", "NaN", "inf", "-inf", "+inf", "infinity", "1e309", "-1e309", "1e-320", "0", "-0",
             "0x10", "1_000", "3.0", "3.", ".5", "1e3", "٣", "½", "1,5", "true", "None", "[]", "{}", "2 3", "\x00",
             "9" * 400, "-1", "-2", "-3", "-4", "-5", "4097", "4096", "501", "1e6", "1e100"]  # fmt: skip
VALUES = st.one_of(
    st.sampled_from(EDGE_TEXT),
    st.text(max_size=12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.booleans(),
    st.none(),
    st.lists(st.integers(), max_size=3),
    st.floats(min_value=-10.0, max_value=10.0),
    st.integers(min_value=-5, max_value=600),
)


def _allowed(opt: contract.Option, value: object) -> bool:
    """Whether a parsed value honours the option's declaration."""
    if opt.choices:
        return value in opt.choices
    if opt.text:
        return isinstance(value, str) and len(value) <= contract.MAX_TEXT
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    if isinstance(opt.default, int) and not isinstance(value, int):
        return False
    if not math.isfinite(value):
        return False
    if value in opt.special:
        return True
    return (opt.low is None or value >= opt.low) and (opt.high is None or value <= opt.high)


def test_every_numeric_option_has_a_finite_range_and_its_defaults_lie_in_it() -> None:
    for name, exp in REGISTRY.items():
        for opt_name, opt in exp.options.items():
            where = f"{name} --opt {opt_name}"
            if not opt.choices and not opt.text:
                assert opt.low is not None and opt.high is not None, f"{where}: no range"
                assert math.isfinite(opt.low) and math.isfinite(opt.high) and opt.low <= opt.high, where
            for value in (opt.default, *(() if opt.quick is None else (opt.quick,))):
                assert opt.parse(opt_name, value) == value and _allowed(opt, value), (where, value)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(which=st.sampled_from(OPTIONS), value=VALUES)
def test_an_option_is_refused_cleanly_or_parsed_within_its_declaration(which, value) -> None:
    name, opt_name = which
    opt = REGISTRY[name].options[opt_name]
    try:
        parsed = opt.parse(opt_name, value)
    except ParameterError as err:
        text = str(err)
        assert "\n" not in text and f"option {opt_name}" in text and "allowed" in text, text
        return
    assert _allowed(opt, parsed), (name, opt_name, value, parsed)


@pytest.mark.slow
@settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(which=st.sampled_from(OPTIONS), value=VALUES)
def test_options_fuzzed_at_length(which, value) -> None:
    test_an_option_is_refused_cleanly_or_parsed_within_its_declaration.hypothesis.inner_test(which, value)


CHEAP = [n for n in REGISTRY if n not in ("benchmark", "reproduce")]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(CHEAP), data=st.data())
def test_an_experiments_checks_refuse_cleanly_or_return_an_estimate(name, data) -> None:
    """Random options (parsed as the command line would), then the experiment's checks without the deep ones
    (which may build a phase map): a one-line refusal or an estimate; never another exception."""
    exp = REGISTRY[name]
    picked = data.draw(st.lists(st.sampled_from(list(exp.options) or ["none"]), max_size=3, unique=True))
    given_opts = {k: data.draw(VALUES, label=k) for k in picked if k in exp.options}
    quick = data.draw(st.booleans())
    try:
        opts = exp.parse_options(given_opts, quick=quick)
        est = exp.check(RobotParams(), opts, quick=quick, deep=False)
    except ParameterError as err:
        assert "\n" not in str(err) and str(err).strip(), repr(str(err))
        return
    for k, v in given_opts.items():
        assert _allowed(exp.options[k], opts[k]), (name, k, v, opts[k])
    assert est is None or (math.isfinite(est.steps) and est.steps >= 0 and math.isfinite(est.memory))
