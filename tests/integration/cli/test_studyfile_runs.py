"""Study files end to end: an example run and a real sweep file, their manifests."""

import json

from stickslip.cli.main import main
from tests import helpers

EXAMPLES = helpers.EXAMPLES


def test_the_manifest_records_the_file_and_resume_sees_the_same_run(tmp_path, capsys):
    """One example end to end in its quick form; its command line is the same run (--resume keeps it)."""
    example = EXAMPLES / "drive.toml"
    out = tmp_path / "drive"
    assert main(["run", "--config", str(example), "--quick", "--out", str(out)]) == 0
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["status"] == "complete"
    assert manifest["command"] == ["stickslip", "run", "--config", str(example), "--quick", "--out", str(out)]
    study = manifest["study"]
    assert study["file"] == str(example) and study["text"] == example.read_text()
    assert len(study["sha256"]) == 64
    assert manifest["config"]["options"]["t_end"] == 0.5 and manifest["config"]["params"]["mu"] == 0.25
    assert {"drive.nc", "run.json"} <= {p.name for p in out.iterdir()}
    capsys.readouterr()
    assert main([*study["command"][1:], "--resume"]) == 0  # the very same settings, written out as flags
    assert f"[drive] complete in {out}, kept (--resume)" in capsys.readouterr().out


def test_a_real_sweep_file_records_the_study_in_its_manifest(tmp_path):
    out = tmp_path / "sw"
    argv = ["sweep", "--config", str(EXAMPLES / "sweep-drive.toml"), "--quick", "--workers", "1", "--grid",
            "mu=0.3", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["status"] == "complete" and manifest["study"]["file"] == str(EXAMPLES / "sweep-drive.toml")
    assert "--grid mu=0.3" in " ".join(manifest["study"]["command"])
    assert len(list((out / "cases").glob("*.json"))) == 2  # mu = 0.3 × M = 7.2, 9 g
