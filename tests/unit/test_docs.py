"""Docs a user meets: every public name has a docstring, and every image the README shows exists."""

import importlib
import inspect
import pkgutil
import re

import stickslip
from tests import helpers

ROOT = helpers.ROOT


def test_every_public_function_and_class_has_a_docstring():
    missing = []
    for info in pkgutil.walk_packages(stickslip.__path__, "stickslip."):
        if info.name.endswith(".__main__"):  # ``python -m`` entry points run the command line when imported
            continue
        if info.name.startswith("stickslip.envs") or info.name.startswith("stickslip.interop"):
            try:
                mod = importlib.import_module(info.name)
            except ImportError:  # an optional extra not installed
                continue
        else:
            mod = importlib.import_module(info.name)
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name)
            target = getattr(obj, "py_func", obj)  # a compiled function's Python original
            if (inspect.isfunction(target) or inspect.isclass(target)) and not inspect.getdoc(target):
                missing.append(f"{info.name}.{name}")
    assert not missing, f"public names without a docstring: {missing}"


def test_every_image_in_the_readme_is_committed_and_small():
    text = (ROOT / "README.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert images, "the README shows no figure"
    for rel in images:
        path = ROOT / rel
        assert path.is_file(), f"README shows {rel}, which is not in the repository"
        assert path.stat().st_size < 400_000, f"{rel} is {path.stat().st_size} bytes; keep gallery images small"


def test_version_is_printed_by_the_command_line(capsys):
    import pytest

    from stickslip.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"stickslip {stickslip.__version__}"
