"""Which lines that one version's tests covered are no longer covered in another: the check that a move of the
code lost no tested line.

Measure each version with coverage.py, every test layer and every subprocess included (the CLI's tests run the
command line in subprocesses; pyproject's ``[tool.coverage.run]`` sets ``patch = ["subprocess"]``), e.g.::

    python -m coverage run -m pytest -m "" --dist loadgroup   # every layer, in a checkout of each version
    python -m coverage combine && python -m coverage json -o new.json

then::

    python benchmarks/coverage_compare.py BASE.json BASE_CHECKOUT NEW.json NEW_CHECKOUT [--list lost.txt]

Lines are matched by their text (stripped), since a move renames files and shifts lines: a line covered before is
*lost* if its text is in the new code but no line with that text is covered; a text no longer in the code at all
(rewritten, renamed, or an import made absolute) is counted apart. Functions are matched by their (last) name the
same way. Prints the totals of both, the lost lines and functions, and the count of the texts that are gone.
"""

from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path


def _load(report: Path, root: Path) -> tuple[dict, dict[str, list], dict[str, list], dict[str, list]]:
    data = json.loads(report.read_text())
    covered: dict[str, list] = collections.defaultdict(list)
    uncovered: dict[str, list] = collections.defaultdict(list)
    functions: dict[str, list] = collections.defaultdict(list)
    for name, info in data["files"].items():
        lines = (root / name).read_text().splitlines()
        for n in info["executed_lines"]:
            covered[lines[n - 1].strip()].append((name, n))
        for n in info["missing_lines"]:
            uncovered[lines[n - 1].strip()].append((name, n))
        for fname, fi in info.get("functions", {}).items():
            if fname:
                functions[fname.split(".")[-1]].append((name, fi["summary"]["covered_lines"]))
    return data["totals"], covered, uncovered, functions


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", type=Path, help="coverage JSON report of the earlier version")
    ap.add_argument("base_root", type=Path, help="checkout of the earlier version (the report's paths are in it)")
    ap.add_argument("new", type=Path, help="coverage JSON report of the later version")
    ap.add_argument("new_root", type=Path, help="checkout of the later version")
    ap.add_argument("--list", type=Path, default=None, metavar="FILE", help="write every lost and gone line here")
    a = ap.parse_args()
    bt, bcov, _, bfun = _load(a.base, a.base_root)
    nt, ncov, nunc, nfun = _load(a.new, a.new_root)
    for label, t in (("before", bt), ("after", nt)):
        print(f"{label:6s}: {t['covered_lines']} of {t['num_statements']} statements covered "
              f"({t['percent_covered']:.2f} %)")  # fmt: skip
    lost = {t: w for t, w in bcov.items() if t not in ncov and t in nunc}
    gone = {t: w for t, w in bcov.items() if t not in ncov and t not in nunc}
    print(f"lines covered before: {len(bcov)} distinct texts; lost (in the code, no longer covered): {len(lost)} "
          f"texts, {sum(map(len, lost.values()))} lines; no longer in the code: {len(gone)} texts, "
          f"{sum(map(len, gone.values()))} lines")  # fmt: skip
    fun_before = {f for f, v in bfun.items() if any(c > 0 for _, c in v)}
    fun_lost = sorted(f for f in fun_before if f in nfun and not any(c > 0 for _, c in nfun[f]))
    fun_gone = sorted(f for f in fun_before if f not in nfun)
    print(f"functions covered before: {len(fun_before)}; lost: {len(fun_lost)} {fun_lost}; "
          f"no longer in the code by that name: {len(fun_gone)} {fun_gone}")  # fmt: skip
    if a.list is not None:
        with a.list.open("w") as out:
            out.write("# covered before, in the code after, not covered\n")
            for text, where in sorted(lost.items(), key=lambda kv: kv[1][0]):
                out.write(f"{where[0][0]}:{where[0][1]}  {text}\n")
            out.write("\n# covered before, no longer in the code\n")
            for text, where in sorted(gone.items(), key=lambda kv: kv[1][0]):
                out.write(f"{where[0][0]}:{where[0][1]}  {text}\n")


if __name__ == "__main__":
    main()
