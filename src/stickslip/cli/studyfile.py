"""Study files: a run or a sweep written in TOML, run by ``stickslip run --config FILE``: reading and checking.

A study file holds exactly what the command line can say, under the same names, so that every option of
``stickslip run`` and ``stickslip sweep`` can be written there::

    experiment = "translate"        # NAME (a list of names, or "all", for several experiments; run only)
    out = "results/translate"       # --out DIR (relative to the current directory, as on the command line)
    quick = false                   # --quick
    phase_mismatch = 0.0            # --phase-mismatch RAD (run only)
    resume = false                  # --resume
    force = false                   # --force

    [robot]                         # --set FIELD=VALUE: RobotParams fields, SI units
    mu = 0.3

    [options]                       # --opt NAME=VALUE: the experiment's options (stickslip list)
    t_end = 20.0
    allocation = "phase"

    [sweep]                         # stickslip sweep: a file with this table is a sweep
    seeds = 2                       # --seeds N, or a list [3, 5, 9]
    n = 64                          # --n
    sample_seed = 0                 # --sample-seed
    workers = 2                     # --workers (or scheduler = "tcp://host:8786", --scheduler)
    [sweep.grid]                    # --grid P=SPEC: "start:stop:count[:log]", a list [a, b] or one value
    mu = [0.25, 0.36]
    [sweep.sample]                  # --sample P=DIST
    k = "loguniform:1e4:1e5"

The file is checked on its own first: malformed TOML, an unknown key (named with the closest valid one), a wrong
type or a value out of range is refused in one line naming the file, the line where known, the key, the value
and the allowed range (:class:`~stickslip.common.validation.ParameterError`, exit code 2, before any work). It is
then turned into the command line it stands for, with the flags actually given on the command line overriding it
name by name (``--set mu`` replaces ``robot.mu``, and any axis of mu; ``--opt seed`` replaces ``options.seed``;
``--quick`` / ``--no-quick`` replace ``quick``; NAME replaces ``experiment``, ``--out`` replaces ``out``), and
that command line goes through the usual checks. The run's manifest records the file (path, SHA-256, text) and the
command it became.
"""

from __future__ import annotations

import difflib
import hashlib
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stickslip.common.validation import ParameterError
from stickslip.robot.params import RobotParams

__all__ = ["RUN_KEYS", "SWEEP_KEYS", "Study", "load"]

RUN_KEYS = ("experiment", "out", "quick", "phase_mismatch", "resume", "force", "robot", "options", "sweep")
"""Top-level keys of a study file."""
SWEEP_KEYS = ("grid", "sample", "n", "sample_seed", "seeds", "workers", "scheduler")
"""Keys of its ``[sweep]`` table."""

_HEADER = re.compile(r"^\s*\[\s*([^\[\]#]+?)\s*\]\s*(#.*)?$")
_KEY = re.compile(
    r"^\s*((?:[A-Za-z0-9_\-]+|\"[^\"]*\"|'[^']*')(?:\s*\.\s*(?:[A-Za-z0-9_\-]+|\"[^\"]*\"|'[^']*'))*)\s*="
)


def _dotted(text: str) -> str:
    parts = re.findall(r"\"[^\"]*\"|'[^']*'|[A-Za-z0-9_\-]+", text)
    return ".".join(p.strip("\"'") for p in parts)


def _key_lines(text: str) -> dict[str, int]:
    """Line (1-based) of each key ``table.key`` written as ``key = ...`` under a ``[table]`` header (best effort:
    tomllib gives no positions of keys)."""
    lines: dict[str, int] = {}
    table = ""
    for number, line in enumerate(text.splitlines(), 1):
        m = _HEADER.match(line)
        if m and not line.lstrip().startswith("[["):
            table = _dotted(m.group(1))
            lines.setdefault(table, number)
            continue
        m = _KEY.match(line)
        if m:
            key = _dotted(m.group(1))
            lines.setdefault(f"{table}.{key}" if table else key, number)
    return lines


@dataclass(frozen=True)
class Study:
    """A parsed study file.

    Attributes:
        path: the file as given on the command line.
        text: its text.
        data: the TOML document.
        lines: line of each key (best effort; see :func:`_key_lines`).
        command: the command line it stands for (filled by :func:`resolve_run` / :func:`resolve_sweep`).
    """

    path: Path
    text: str
    data: dict[str, Any]
    lines: dict[str, int] = field(default_factory=dict)
    command: list[str] = field(default_factory=list)

    @property
    def is_sweep(self) -> bool:
        """Whether the file describes a sweep (it has a ``[sweep]`` table)."""
        return "sweep" in self.data

    def loc(self, key: str) -> str:
        """``FILE:LINE`` of ``key`` (its table's line when the key's own is not known), or ``FILE``."""
        probe = key
        while probe:
            if probe in self.lines:
                return f"{self.path}:{self.lines[probe]}"
            probe = probe.rpartition(".")[0]
        return str(self.path)

    def where(self, key: str) -> str:
        """``FILE:LINE: key``, the start of a refusal."""
        return f"{self.loc(key)}: {key}"

    def refuse(self, key: str, message: str) -> ParameterError:
        """A :class:`ParameterError` for ``key``: ``FILE:LINE: key: message``."""
        return ParameterError(f"{self.where(key)}: {message}")

    def record(self) -> dict[str, Any]:
        """What the manifest says about the file: its path, SHA-256, text and the command it stood for."""
        return {
            "file": str(self.path.resolve()),
            "sha256": hashlib.sha256(self.text.encode()).hexdigest(),
            "text": self.text,
            "command": list(self.command),
        }


def load(path: str | Path) -> Study:
    """Read and parse a study file; refuse (one line) an unreadable file, malformed TOML or an unknown top-level
    key (with the closest valid name)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise ParameterError(f"--config {path}: cannot read it ({err.strerror or err})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ParameterError(f"--config {path}: not UTF-8 text (byte {err.start}); allowed: a TOML file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        msg = str(err)
        m = re.search(r"\s*\(at line (\d+), column (\d+)\)$", msg)
        if m:
            raise ParameterError(f"{path}:{m.group(1)}:{m.group(2)}: malformed TOML: {msg[: m.start()]}") from None
        raise ParameterError(f"{path}: malformed TOML: {msg}") from None
    study = Study(path, text, data, _key_lines(text))
    _known(study, "", data, RUN_KEYS)
    for table in ("robot", "options", "sweep"):
        if table in data and not isinstance(data[table], dict):
            raise study.refuse(table, f"= {data[table]!r}: expected a table ([{table}])")
    if "sweep" in data:
        _known(study, "sweep.", data["sweep"], SWEEP_KEYS)
        for table in ("grid", "sample"):
            if table in data["sweep"] and not isinstance(data["sweep"][table], dict):
                raise study.refuse(
                    f"sweep.{table}", f"= {data['sweep'][table]!r}: expected a table ([sweep.{table}])"
                )
    return study


def _known(study: Study, prefix: str, table: Mapping[str, Any], valid: Sequence[str], what: str = "") -> None:
    """Refuse the first key of ``table`` not in ``valid``, naming the closest valid one."""
    for key in table:
        if key in valid:
            continue
        full = f"{prefix}{key}"
        close = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.6)
        listed = ", ".join(valid) or "(none)"
        hint = f" (did you mean '{prefix}{close[0]}'?)" if close else f"; valid {what}keys: {listed}"
        raise ParameterError(f"{study.loc(full)}: unknown key '{full}'{hint}")


def _bool(study: Study, key: str) -> bool | None:
    value = study.data.get(key)
    if value is None or isinstance(value, bool):
        return value
    raise study.refuse(key, f"= {value!r} is not true or false; allowed: true, false")


def _string(study: Study, key: str, value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise study.refuse(key, f"= {value!r} is not a non-empty string; allowed: a quoted text")
    return value


def _number_text(value: Any) -> str:
    """A TOML number as the command line writes it, exactly (repr round-trips a float)."""
    return repr(value) if isinstance(value, float) else str(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _experiments(study: Study, names: Sequence[str]) -> list[str]:
    """The experiment names: the command line's if any, else the file's ``experiment``."""
    from stickslip.runs.experiment import load_catalogues

    REGISTRY = load_catalogues()

    if "experiment" not in study.data and names:
        return list(names)
    if "experiment" not in study.data:
        raise ParameterError(f"{study.path}: no experiment; allowed: experiment = \"NAME\" in the file (stickslip "
                             "list), or NAME on the command line")  # fmt: skip
    value = study.data["experiment"]
    listed = value if isinstance(value, list) else [value]
    if not listed or not all(isinstance(v, str) and v.strip() for v in listed):
        raise study.refuse("experiment", f'= {value!r}; allowed: a name ("translate") or a list of names')
    valid = [*REGISTRY, "all"]
    for name in listed:
        if name not in valid:
            close = difflib.get_close_matches(name, valid, n=1, cutoff=0.6)
            hint = f" (did you mean '{close[0]}'?)" if close else f"; valid names: {', '.join(valid)}"
            raise study.refuse("experiment", f"unknown experiment '{name}'{hint}")
    if "all" in listed and len(listed) > 1:
        raise study.refuse("experiment", f"= {value!r}: 'all' runs every experiment; allowed: 'all' alone")
    return list(names) or listed  # the file's names are checked even when the command line replaces them


def _robot(study: Study) -> dict[str, str]:
    """``[robot]`` checked field by field (RobotParams' own messages), as ``--set`` texts."""
    table = study.data.get("robot", {})
    _known(study, "robot.", table, RobotParams.field_names(), "RobotParams ")
    out: dict[str, str] = {}
    for name, value in table.items():
        try:
            RobotParams().replace(**{name: value})
        except ParameterError as err:
            raise study.refuse(f"robot.{name}", str(err)) from None
        out[name] = _number_text(value)
    try:
        RobotParams().replace(**dict(table))
    except ParameterError as err:  # pragma: no cover - the fields are independent today
        raise study.refuse("robot", str(err)) from None
    return out


def _option_value(study: Study, key: str, name: str, opt: Any, value: Any) -> Any:
    """One option value from the file, checked by the option itself (a number must be a TOML number)."""
    if opt.text and not isinstance(value, str):
        raise study.refuse(key, f"option {name} = {value!r} is not text; allowed: a quoted string")
    if not opt.choices and not opt.text and not _is_number(value):
        kind = "an integer" if isinstance(opt.default, int) else "a number"
        raise study.refuse(key, f"option {name} = {value!r} is not {kind}; allowed: {kind} (unquoted)")
    try:
        return opt.parse(name, value)
    except ParameterError as err:
        raise study.refuse(key, str(err)) from None


def _options(study: Study, experiments: Sequence[str]) -> dict[str, str]:
    """``[options]`` checked against the experiment's declared options, as ``--opt`` texts."""
    from stickslip.runs.experiment import get

    table = study.data.get("options", {})
    if not table:
        return {}
    if len(experiments) != 1 or experiments == ["all"]:
        raise study.refuse("options", "options apply to one experiment at a time; allowed: one experiment")
    exp = get(experiments[0])
    _known(study, "options.", table, list(exp.options), f"{exp.name} option ")
    out: dict[str, str] = {}
    for name, value in table.items():
        opt = exp.options[name]
        _option_value(study, f"options.{name}", name, opt, value)
        if value == "" and opt.default == "" and opt.quick is None:
            continue  # the default; the command line has no way to write an empty value, nor needs one
        if opt.file and isinstance(value, str) and value.strip():  # a file the study names: next to the study
            value = str((study.path.parent / Path(value.strip()).expanduser()).resolve())
        out[name] = value if isinstance(value, str) else _number_text(value)
    return out


def _sweep_table(study: Study, experiment: str) -> dict[str, Any]:
    """``[sweep]`` checked key by key; the values as the command line writes them."""
    from stickslip.runs.executors import MAX_WORKERS
    from stickslip.runs.experiment import get
    from stickslip.runs.grid import parse_axis, parse_distribution, parse_seeds

    exp = get(experiment)
    table = study.data.get("sweep", {})
    names = [*RobotParams.field_names(), *(n for n in exp.options if n != "seed")]
    out: dict[str, Any] = {"grid": {}, "sample": {}}
    for kind in ("grid", "sample"):
        sub = table.get(kind, {})
        _known(study, f"sweep.{kind}.", sub, names, "parameter or option ")
        for name, spec in sub.items():
            key = f"sweep.{kind}.{name}"
            opt = exp.options.get(name)
            if kind == "sample":
                try:
                    parse_distribution(name, _string(study, key, spec))
                except ParameterError as err:
                    raise study.refuse(key, str(err)) from None
                out["sample"][name] = spec
                continue
            items = spec if isinstance(spec, list) else [spec]
            if not items or not all(_is_number(v) or isinstance(v, str) for v in items):
                allowed = '"start:stop:count[:log]", a list [a, b, c] or one value'
                raise study.refuse(key, f"= {spec!r}; allowed: {allowed}")
            if isinstance(spec, list):
                for v in spec:
                    if opt is not None:
                        _option_value(study, key, name, opt, v)
                    elif not _is_number(v):
                        raise study.refuse(key, f"RobotParams.{name} = {v!r} is not a number")
                text = ",".join(v if isinstance(v, str) else _number_text(v) for v in spec)
            else:
                text = spec if isinstance(spec, str) else _number_text(spec)
                if opt is None or not opt.choices:
                    try:
                        parse_axis(name, text)
                    except ParameterError as err:
                        raise study.refuse(key, str(err)) from None
                else:
                    for v in text.split(","):
                        _option_value(study, key, name, opt, v.strip())
            out["grid"][name] = text
    for key in ("n", "sample_seed", "workers"):
        if key in table:
            value = table[key]
            if isinstance(value, bool) or not isinstance(value, int):
                raise study.refuse(f"sweep.{key}", f"= {value!r} is not an integer; allowed: a whole number")
            if key == "workers" and not 1 <= value <= MAX_WORKERS:
                raise study.refuse("sweep.workers", f"= {value}; allowed: a whole number 1 ... {MAX_WORKERS}")
            out[key] = str(value)
    if "seeds" in table:
        seeds = table["seeds"]
        if isinstance(seeds, bool) or not isinstance(seeds, int | str | list):
            raise study.refuse("sweep.seeds", f'= {seeds!r}; allowed: a count N, a list [a, b, c] or "a,b,c"')
        try:
            parse_seeds(seeds)
        except ParameterError as err:
            raise study.refuse("sweep.seeds", str(err)) from None
        out["seeds"] = ",".join(str(s) for s in seeds) if isinstance(seeds, list) else str(seeds)
    if "scheduler" in table:
        out["scheduler"] = _string(study, "sweep.scheduler", table["scheduler"])
    if "workers" in out and "scheduler" in out:
        raise study.refuse(
            "sweep.workers", "with sweep.scheduler: the Dask cluster's workers run the cases; give one"
        )
    return out
