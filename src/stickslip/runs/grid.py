"""What a sweep runs: grid axes and random populations, parsed and checked before any work.

A grid axis is written ``NAME=SPEC`` (``--grid`` on the command line, a value of ``grid={...}`` in the API):

    mu=0.1:0.5:9          9 values from 0.1 to 0.5, ends included (linear)
    k=1e3:1e5:5:log       5 values from 1e3 to 1e5, evenly spaced in log10
    k=1e3,1e4,1e5         a list (numbers, or names for an option with choices: allocation=phase,mixer)
    mu=0.3                one value

A random population is written ``NAME=DIST`` (``--sample``; ``sample={...}`` in the API) with ``n`` draws:

    mu=uniform:0.15:0.45      uniform on [low, high]
    k=loguniform:1e3:1e5      log10 uniform on [low, high] (low > 0)
    m=normal:0.0101:0.0005    normal with mean and standard deviation (> 0)

The draws come from NumPy's PCG64 generator seeded with ``sample_seed``: the same seed gives the same robots on
any machine. Every sampled parameter is drawn for every one of the ``n`` population members.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from stickslip.common.validation import ParameterError

__all__ = ["DISTRIBUTIONS", "Distribution", "parse_axis", "parse_distribution", "parse_seeds"]

DISTRIBUTIONS = ("uniform", "loguniform", "normal")
"""Names of the distributions a ``--sample`` may draw from."""

MAX_CASES = 1_000_000
"""Refuse sweeps of more cases than this (a typo like ``mu=0:1:1e9`` should not start)."""
MAX_SEED = 2**31 - 1
"""Largest seed (seeds are stored as 32-bit integers in the sweep's NetCDF)."""


def _number(name: str, text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(f"{name}: {what} {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ParameterError(f"{name}: {what} {text!r} is not finite; allowed: a finite number")
    return value


def _tidy(value: float) -> float:
    """A range's value rounded to 12 significant digits: 0.1:0.5:9 gives 0.15 and 0.3, not 0.15000000000000002
    (so that ``.sel(mu=0.3)`` finds it and the same values written as a list are the same sweep)."""
    return float(f"{float(value):.12g}")


def parse_axis(name: str, spec: str | float | Sequence[Any], *, flag: str = "--grid") -> list[Any]:
    """The values of grid axis ``name`` from ``spec`` (see the module docstring), or a list given in Python.

    Values are floats, or strings where a list item is not a number (an option with choices checks them
    later). Raises :class:`ParameterError` (one line, naming the axis) for an empty or malformed range.
    """
    where = f"{flag} {name}"
    if isinstance(spec, bool):
        raise ParameterError(f"{where}={spec!r}: expected numbers or a range start:stop:count")
    if isinstance(spec, int | float | np.number):
        return [float(spec)]
    if not isinstance(spec, str):
        values = list(spec)
        if not values:
            raise ParameterError(f"{where}: empty list; allowed: one value or more")
        return [float(v) if isinstance(v, int | float | np.number) and not isinstance(v, bool) else v
                for v in values]  # fmt: skip
    text = spec.strip()
    if not text:
        raise ParameterError(f"{where}=: empty; allowed: start:stop:count[:log], a,b,c or one value")
    if ":" in text:
        parts = [p.strip() for p in text.split(":")]
        log = len(parts) == 4 and parts[3].lower() == "log"
        if len(parts) not in (3, 4) or (len(parts) == 4 and not log):
            raise ParameterError(f"{where}={text}: expected start:stop:count or start:stop:count:log")
        start = _number(where, parts[0], "start")
        stop = _number(where, parts[1], "stop")
        try:
            count = int(parts[2])
        except ValueError:
            raise ParameterError(f"{where}={text}: count {parts[2]!r} is not a whole number >= 1") from None
        if count < 1 or count > MAX_CASES:
            raise ParameterError(f"{where}={text}: count = {count}; allowed: 1 ... {MAX_CASES}")
        if count > 1 and start == stop:
            raise ParameterError(f"{where}={text}: start = stop with {count} values; allowed: start != stop")
        if log:
            if start <= 0 or stop <= 0:
                raise ParameterError(f"{where}={text}: a log range needs start > 0 and stop > 0")
            return [_tidy(v) for v in np.logspace(math.log10(start), math.log10(stop), count)]
        return [_tidy(v) for v in np.linspace(start, stop, count)]
    items = [p.strip() for p in text.split(",")]
    if any(not p for p in items):
        raise ParameterError(f"{where}={text}: an empty item in the list; allowed: a,b,c")
    out: list[Any] = []
    for item in items:
        try:
            out.append(float(item))
        except ValueError:
            out.append(item)
    if len(set(map(str, out))) != len(out):
        raise ParameterError(f"{where}={text}: a value is listed twice; allowed: each value once")
    return out


@dataclass(frozen=True)
class Distribution:
    """A distribution to draw one parameter of a random population from (see the module docstring)."""

    kind: str
    a: float
    b: float

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` draws from ``rng``."""
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b, n)
        if self.kind == "loguniform":
            return 10.0 ** rng.uniform(math.log10(self.a), math.log10(self.b), n)
        return rng.normal(self.a, self.b, n)

    def text(self) -> str:
        """The spec this distribution was parsed from, normalised."""
        return f"{self.kind}:{self.a!r}:{self.b!r}"


def parse_distribution(name: str, spec: str | Distribution) -> Distribution:
    """Parse ``uniform:low:high``, ``loguniform:low:high`` or ``normal:mean:sd`` for parameter ``name``.

    Raises :class:`ParameterError` for an unknown distribution, a malformed spec or inverted bounds.
    """
    if isinstance(spec, Distribution):
        spec = spec.text()
    where = f"--sample {name}"
    parts = [p.strip() for p in str(spec).split(":")]
    if len(parts) != 3 or parts[0] not in DISTRIBUTIONS:
        raise ParameterError(
            f"{where}={spec}: expected DIST:A:B with DIST one of {', '.join(DISTRIBUTIONS)} "
            "(uniform:low:high, loguniform:low:high, normal:mean:sd)"
        )
    kind = parts[0]
    a = _number(where, parts[1], "low" if kind != "normal" else "mean")
    b = _number(where, parts[2], "high" if kind != "normal" else "sd")
    if kind == "normal":
        if b <= 0:
            raise ParameterError(f"{where}={spec}: sd = {b:g}; allowed: sd > 0")
    elif not a < b:
        raise ParameterError(f"{where}={spec}: low = {a:g} is not below high = {b:g}; allowed: low < high")
    elif kind == "loguniform" and a <= 0:
        raise ParameterError(f"{where}={spec}: low = {a:g}; allowed: low > 0 for loguniform")
    return Distribution(kind, a, b)


def parse_seeds(seeds: int | str | Sequence[int]) -> list[int]:
    """Seeds from a count (``10`` -> 0 … 9) or a list (``"3,5,9"`` or ``[3, 5, 9]``); each a whole number ≥ 0."""
    if isinstance(seeds, str):
        text = seeds.strip()
        if "," not in text:
            try:
                seeds = int(text)
            except ValueError:
                raise ParameterError(f"--seeds {text!r}: expected a count N or a list a,b,c of seeds") from None
        else:
            try:
                seeds = [int(p) for p in text.split(",")]
            except ValueError:
                raise ParameterError(f"--seeds {text!r}: every seed must be a whole number >= 0") from None
    if isinstance(seeds, bool):
        raise ParameterError(f"--seeds {seeds!r}: expected a count or a list of seeds")
    if isinstance(seeds, int | np.integer):
        if seeds < 1 or seeds > min(MAX_CASES, MAX_SEED):
            raise ParameterError(f"--seeds {seeds}: allowed: a count 1 ... {MAX_CASES}, or a list of seeds")
        return list(range(int(seeds)))
    out = []
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, int | np.integer) or not 0 <= s <= MAX_SEED:
            raise ParameterError(f"--seeds: seed {s!r}; allowed: whole numbers 0 ... {MAX_SEED}")
        out.append(int(s))
    if not out:
        raise ParameterError("--seeds: empty list; allowed: a count >= 1 or one seed or more")
    if len(set(out)) != len(out):
        raise ParameterError(f"--seeds {out}: a seed is listed twice; allowed: each seed once")
    return out


def draw_population(sample: Mapping[str, Distribution], n: int, seed: int) -> dict[str, list[float]]:
    """``n`` draws of every sampled parameter, in the order given, from one PCG64 generator seeded ``seed``."""
    rng = np.random.Generator(np.random.PCG64(seed))
    return {name: [float(v) for v in dist.draw(rng, n)] for name, dist in sample.items()}
