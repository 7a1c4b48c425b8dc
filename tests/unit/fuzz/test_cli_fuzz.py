"""The command line under random arguments (hypothesis, in process, every check run but the work stubbed): it
exits 0 or 2, never with a traceback, and a refusal writes nothing. The real command in a subprocess:
tests/system/cli/test_cli_refusals.py."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ODD = st.one_of(st.sampled_from(["", " ", "nan", "inf", "-1", "0", "1e309", "1e6", "abc", "٣", "1,2", "0:1:3",
                                 "=", "mu", "--quick", "-", "[]", "\x7f"]),
                st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
                        max_size=8))  # fmt: skip
EXPERIMENTS = ["drive", "friction", "translate", "motion-map", "benchmark", "goto", "nope"]
FIELDS = ["mu", "k", "M", "h", "tau_m", "nope"]
OPTIONS = ["t_end", "seed", "grid", "robots", "ts", "nope"]
FLAGS = [
    "--set",
    "--opt",
    "--grid",
    "--seeds",
    "--phase-mismatch",
    "--workers",
    "--sample",
    "--n",
    "--quick",
    "--resume",
    "--force",
    "--config",
]


@st.composite
def command_lines(draw):  # type: ignore[no-untyped-def]
    # not reproduce: its steps run on worker processes, where the stubs of no_work do not reach (the real
    # command's refusals are in REAL below, its runs in tests/system/report)
    kind = draw(st.sampled_from(["run", "sweep", "summary", "animate", "params", "list", "odd"]))
    exp = draw(st.sampled_from(EXPERIMENTS))
    extra: list[str] = []
    for _ in range(draw(st.integers(0, 3))):
        flag = draw(st.sampled_from(FLAGS))
        if flag in ("--quick", "--resume", "--force"):
            extra.append(flag)
        elif flag in ("--set", "--grid", "--sample"):
            extra += [flag, f"{draw(st.sampled_from(FIELDS))}={draw(ODD)}"]
        elif flag == "--opt":
            extra += [flag, f"{draw(st.sampled_from(OPTIONS))}={draw(ODD)}"]
        else:
            extra += [flag, draw(ODD)]
    if kind == "run":
        return ["run", exp, *extra]
    if kind == "sweep":
        return ["sweep", exp, *extra]
    if kind in ("summary", "animate"):
        return [kind, draw(ODD) or ".", *extra[:2]]
    if kind == "odd":
        return [draw(ODD), *extra]
    return [kind]


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])  # fmt: skip
@given(argv=command_lines())
def test_the_command_line_exits_0_or_2_and_never_with_a_traceback(argv, no_work, capsys) -> None:
    """In process, every check run but no experiment or case (``no_work``): exit 0 or 2 (argparse's SystemExit
    included), a one-line error, nothing written on a refusal; any other exception fails the test."""
    from stickslip.cli.main import main

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        full = [*argv, "--out", str(out)] if argv[0] in ("run", "sweep", "animate") else argv
        if "reproduce" in full or ("--config" in full and "-" in full):
            return  # a reproduce (its workers are real) or a study file read from stdin: not for this test
        cwd = os.getcwd()
        os.chdir(tmp)
        try:
            code = main(full)
        except SystemExit as stop:
            code = stop.code
        finally:
            os.chdir(cwd)
        err = capsys.readouterr().err
        assert "Traceback" not in err, (full, err[-1500:])
        assert code in (0, 2), (full, code, err[-800:])
        if code == 2:
            assert not out.exists() or not any(out.iterdir()), (full, sorted(out.iterdir()))
            assert sorted(os.listdir(tmp)) in ([], ["out"]), (full, os.listdir(tmp))
