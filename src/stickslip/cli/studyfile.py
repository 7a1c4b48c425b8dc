"""Study files: a run or a sweep written in TOML, run by ``stickslip run --config FILE``.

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

import argparse
import difflib
import hashlib
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stickslip.common.validation import ParameterError, check_real
from stickslip.robot.params import RobotParams

__all__ = ["RUN_KEYS", "SWEEP_KEYS", "Study", "load", "resolve_run", "resolve_sweep"]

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
    if not opt.choices and not _is_number(value):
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


def _split(items: Sequence[str]) -> dict[str, str]:
    """``NAME=VALUE`` items of the command line by name (malformed ones are left to the usual checks)."""
    return {item.partition("=")[0].strip(): item for item in items if "=" in item}


def _merge(file_values: Mapping[str, str], cli_items: Sequence[str], drop: set[str]) -> list[str]:
    """The file's ``NAME=VALUE`` items for the names the command line does not give, then the command line's."""
    given = set(_split(cli_items)) | drop
    return [f"{k}={v}" for k, v in file_values.items() if k not in given] + list(cli_items)


def _common(
    study: Study, args: argparse.Namespace, experiments: list[str]
) -> tuple[dict[str, str], dict[str, str]]:
    """Check the file's keys shared by run and sweep and fill ``args`` (command line first)."""
    robot = _robot(study)
    options = _options(study, experiments)
    out = _string(study, "out", study.data["out"]) if "out" in study.data else None
    if args.out is None:
        if out is None:
            raise ParameterError(f'{study.path}: no output folder; allowed: out = "DIR" in the file, or --out DIR')
        args.out = Path(out)
    quick = _bool(study, "quick")
    if args.quick is None:
        args.quick = bool(quick)
    resume, force = _bool(study, "resume"), _bool(study, "force")
    if not args.resume and not args.force:  # either flag on the command line replaces both keys
        args.resume, args.force = bool(resume), bool(force)
    return robot, options


def _command(kind: str, args: argparse.Namespace, names: Sequence[str]) -> list[str]:
    cmd = ["stickslip", kind, *names, "--out", str(args.out)]
    cmd += [f for item in args.set for f in ("--set", item)]
    cmd += [f for item in args.opt for f in ("--opt", item)]
    cmd += ["--quick"] if args.quick else []
    cmd += ["--resume"] if args.resume else []
    cmd += ["--force"] if args.force else []
    return cmd


def resolve_run(args: argparse.Namespace) -> Study | None:
    """Fill ``args`` of ``stickslip run`` from ``args.config`` (command line first); None without a file.

    Without ``--config`` this only supplies the defaults (``quick`` False, ``phase_mismatch`` 0) and refuses a
    missing NAME or ``--out``.
    """
    if args.config is None:
        if not args.names:
            raise ParameterError("run: no experiment; allowed: NAME ... (stickslip list), 'all', or --config FILE")
        if args.out is None:
            raise ParameterError('run: no output folder; allowed: --out DIR (or out = "DIR" in a --config file)')
        args.quick = bool(args.quick)
        args.phase_mismatch = 0.0 if args.phase_mismatch is None else args.phase_mismatch
        return None
    study = load(args.config)
    if study.is_sweep:
        return study  # the caller runs it as a sweep (resolve_sweep)
    names = _experiments(study, args.names)
    robot, options = _common(study, args, names)
    args.names = names
    args.set = _merge(robot, args.set, set())
    args.opt = _merge(options, args.opt, set())
    try:
        phase = check_real("--phase-mismatch", study.data.get("phase_mismatch", 0.0))
    except ParameterError as err:
        raise study.refuse("phase_mismatch", str(err)) from None
    if args.phase_mismatch is None:
        args.phase_mismatch = phase
    cmd = _command("run", args, names)
    if args.phase_mismatch:
        cmd += ["--phase-mismatch", _number_text(float(args.phase_mismatch))]
    study.command[:] = cmd
    return study


def sweep_namespace(run_args: argparse.Namespace) -> argparse.Namespace:
    """The ``stickslip sweep`` arguments of a ``stickslip run --config`` whose file is a sweep."""
    if run_args.phase_mismatch is not None:
        raise ParameterError(f"--phase-mismatch with --config {run_args.config}: the file is a sweep ([sweep]), "
                             "and a sweep has no phase mismatch; drop --phase-mismatch")  # fmt: skip
    if len(run_args.names) > 1:
        raise ParameterError(f"--config {run_args.config} is a sweep ([sweep]): it sweeps one experiment; "
                             "allowed: one NAME")  # fmt: skip
    return argparse.Namespace(
        command="sweep", name=run_args.names[0] if run_args.names else None, out=run_args.out, grid=[], sample=[],
        n=None, sample_seed=None, seeds=None, set=run_args.set, opt=run_args.opt, quick=run_args.quick,
        workers=None, scheduler=None, resume=run_args.resume, force=run_args.force, config=run_args.config,
        argv=run_args.argv,
    )  # fmt: skip


def resolve_sweep(args: argparse.Namespace, study: Study | None = None) -> Study | None:
    """Fill ``args`` of ``stickslip sweep`` from ``args.config`` (command line first); None without a file.

    A name given on the command line (``--set``, ``--opt``, ``--grid`` or ``--sample``) replaces everything the
    file says about it (its ``[robot]`` or ``[options]`` value and its axis); ``--workers`` and ``--scheduler``
    replace both of the file's.
    """
    if args.config is None:
        if args.name is None:
            raise ParameterError("sweep: no experiment; allowed: NAME (stickslip list), or --config FILE")
        if args.out is None:
            raise ParameterError('sweep: no output folder; allowed: --out DIR (or out = "DIR" in a --config file)')
        args.quick = bool(args.quick)
        args.sample_seed = 0 if args.sample_seed is None else args.sample_seed
        return None
    study = study if study is not None else load(args.config)
    if "phase_mismatch" in study.data:
        raise study.refuse("phase_mismatch", "a sweep has no phase mismatch; allowed: no phase_mismatch key")
    if isinstance(study.data.get("experiment"), list) and args.name is None:
        raise study.refuse("experiment", "a sweep sweeps one experiment; allowed: one name")
    (name,) = _experiments(study, [args.name] if args.name else [])
    if name == "all":
        raise study.refuse("experiment", "a sweep sweeps one experiment; allowed: one name, not 'all'")
    robot, options = _common(study, args, [name])
    sweep = _sweep_table(study, name)
    cli = set(_split(args.set)) | set(_split(args.opt)) | set(_split(args.grid)) | set(_split(args.sample))
    if args.seeds is not None:  # --seeds replaces the file's seed option; --opt seed the file's seeds
        cli.add("seed")
    if "seed" in cli:
        sweep.pop("seeds", None)
    args.name = name
    args.set = _merge(robot, args.set, cli)
    args.opt = _merge(options, args.opt, cli)
    args.grid = _merge(sweep["grid"], args.grid, cli)
    args.sample = _merge(sweep["sample"], args.sample, cli)
    if args.n is None and "n" in sweep:
        args.n = int(sweep["n"])
    if args.sample_seed is None:
        args.sample_seed = int(sweep.get("sample_seed", 0))
    if args.seeds is None and "seeds" in sweep:
        args.seeds = sweep["seeds"]
    if args.workers is None and args.scheduler is None:
        args.workers = int(sweep["workers"]) if "workers" in sweep else None
        args.scheduler = sweep.get("scheduler")
    cmd = _command("sweep", args, [name])
    cmd += [f for item in args.grid for f in ("--grid", item)]
    cmd += [f for item in args.sample for f in ("--sample", item)]
    for flag, value in (("--n", args.n), ("--seeds", args.seeds), ("--workers", args.workers),
                        ("--scheduler", args.scheduler)):  # fmt: skip
        if value is not None:
            cmd += [flag, str(value)]
    if args.sample_seed:
        cmd += ["--sample-seed", str(args.sample_seed)]
    study.command[:] = cmd
    return study
