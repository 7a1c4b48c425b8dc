"""``stickslip example``: the example study files installed with the package, listed, printed, written out,
and each one a study file that ``stickslip run --config`` (or ``sweep --config``) accepts."""

from __future__ import annotations

import pytest

from stickslip.cli import studyfile
from stickslip.cli.example import example_names, example_text
from stickslip.cli.main import main
from tests import helpers


def test_every_file_of_the_package_is_an_example_and_the_list_names_them(capsys):
    names = example_names()
    assert names == sorted(p.stem for p in helpers.EXAMPLES.glob("*.toml")) and "translate" in names
    assert main(["example"]) == 0
    listed = capsys.readouterr().out
    for name in names:
        assert f"\n{name} " in f"\n{listed}", name
    assert "x_d = 20 mm, phi_d = 0" in listed  # translate's first line


def test_an_example_prints_verbatim_and_writes_to_a_file_that_runs_as_a_study(tmp_path, capsys):
    assert main(["example", "translate"]) == 0
    assert capsys.readouterr().out == (helpers.EXAMPLES / "translate.toml").read_text()
    out = tmp_path / "mine.toml"
    assert main(["example", "sweep-drive.toml", "--out", str(out)]) == 0
    assert out.read_text() == example_text("sweep-drive")
    assert "stickslip sweep --config" in capsys.readouterr().out
    assert studyfile.load(out).is_sweep


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["example", "nope"], "example 'nope' is not one of the installed examples; allowed: circle,"),
        (["example", "--out", "x.toml"], "--out FILE needs an example NAME"),
        (["example", "translate", "--out", "{tmp}"], "is a folder"),
        (["example", "translate", "--out", "{tmp}/no/such/x.toml"], "does not exist"),
    ],
)
def test_bad_names_and_files_are_one_line_refusals(tmp_path, capsys, argv, message):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err


def test_an_existing_file_is_kept_unless_force(tmp_path, capsys):
    out = tmp_path / "t.toml"
    out.write_text("mine")
    assert main(["example", "translate", "--out", str(out)]) == 2
    assert out.read_text() == "mine" and "exists; use --force" in capsys.readouterr().err
    assert main(["example", "translate", "--out", str(out), "--force"]) == 0
    assert out.read_text() == example_text("translate")
