"""Break the physics one line at a time and record which tests of the default suite fail.

Each mutation edits one copy of ``src/`` (never the tree itself), runs the test files
below against it (``PYTHONPATH`` first) and records the failing tests; the table goes to
``docs/pinned.md``. A mutation that no test catches is reported as such.

Run: ``python docs/scripts/mutations.py`` (about 10 minutes on 2 cores).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "pinned.md"
# The quick, direct checks first and the 25-period fingerprint next, so that pytest -x stops early.
TESTS = [
    "tests/test_pinned.py::test_spring_constant_is_A_N_over_L",
    "tests/test_pinned.py::test_the_two_moments_and_the_links_they_act_on",
    "tests/test_pinned.py::test_the_midpoint_is_the_centre_of_the_filament_and_moves_at_its_velocity",
    "tests/test_pinned.py::test_production_D_and_mode_are_those_pinned_for_this_model_version",
    "tests/test_pinned.py",
    "tests/test_simulation.py",
    "tests/test_model.py",
    "tests/test_observables.py",
]

# (what the issue or we call it, file, the exact original text, its mutant)
MUTATIONS = [
    (
        "spring constant k = (N - 1) / Sp^4",
        "src/magfil/groups.py",
        "return n_links / sperm_number**4",
        "return (n_links - 1) / sperm_number**4",
    ),
    (
        "default periods 24",
        "src/magfil/simulation.py",
        "    periods: int = 25,\n",
        "    periods: int = 24,\n",
    ),
    (
        "D from cycle periods - 2",
        "src/magfil/simulation.py",
        "            cycle = self.periods - 1\n",
        "            cycle = self.periods - 2\n",
    ),
    (
        "midpoint at s = 1/4",
        "src/magfil/simulation.py",
        "return geometry.point_at(self.states, 0.5)",
        "return geometry.point_at(self.states, 0.25)",
    ),
    (
        "midpoint velocity taken at s = 1/4",
        "src/magfil/simulation.py",
        "half, odd = divmod(n, 2)",
        "half, odd = divmod(n, 4)",
    ),
    (
        "left moment's sign flipped for opposite polarity",
        "src/magfil/params.py",
        'sign = 1.0 if self.polarity == "same" else -1.0',
        "sign = 1.0",
    ),
    (
        "Mn applied squared",
        "src/magfil/params.py",
        "return sign * self.mason_number * self.m0_fraction",
        "return sign * self.mason_number**2 * self.m0_fraction",
    ),
    (
        "Mn applied squared (right moment)",
        "src/magfil/params.py",
        "return self.mason_number * (1.0 - self.m0_fraction)",
        "return self.mason_number**2 * (1.0 - self.m0_fraction)",
    ),
    (
        "end torque on link N - 1 instead of N",
        "src/magfil/model/actuation.py",
        "return (LinkMoment(0, self.left, 0.0), LinkMoment(-1, self.right, 1.0))",
        "return (LinkMoment(0, self.left, 0.0), LinkMoment(-2, self.right, 1.0))",
    ),
    (
        "drag ratio inverted (xi_par = gamma)",
        "src/magfil/model/filament.py",
        "drag=ResistiveForceTheory(params.drag_ratio)",
        "drag=ResistiveForceTheory(1.0 / params.drag_ratio)",
    ),
]


def run(mutation) -> tuple[str, list[str]]:
    name, rel, old, new = mutation
    with tempfile.TemporaryDirectory(prefix="magfil-mutant-") as tmp:
        src = Path(tmp) / "src"
        shutil.copytree(ROOT / "src", src, ignore=shutil.ignore_patterns("__pycache__"))
        path = Path(tmp) / rel
        if not path.is_file():
            path = src / Path(rel).relative_to("src")
        text = path.read_text()
        if not old:  # the baseline: no change
            pass
        elif text.count(old) == 0:
            # pieces may have moved between files: look for the line anywhere in src/
            hits = [p for p in src.rglob("*.py") if old in p.read_text()]
            if len(hits) != 1:
                return "not applied (the original line was not found exactly once)", []
            path, text = hits[0], hits[0].read_text()
        if old:
            path.write_text(text.replace(old, new, 1))
        env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(Path(tmp) / "numba"))
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "pytest",
                "-q",
                "-p",
                "no:cacheprovider",
                "-x",
                "--no-header",
                "-rf",
                # what the table spans is a property of the data file, not of src/
                "--deselect",
                "tests/test_pinned.py::test_the_table_spans_what_it_must_pin",
                *TESTS,
            ],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
        )
        failed = re.findall(r"^FAILED (\S+)", done.stdout, flags=re.MULTILINE)
        status = (
            "caught" if done.returncode != 0 and failed else f"NOT caught (pytest exit {done.returncode})"
        )
        return status, failed


def main() -> None:
    only = (
        sys.argv[1] if len(sys.argv) > 1 else None
    )  # a substring of one mutation's name: just print its row
    if only is None:
        status, failed = run(("baseline", "src/magfil/params.py", "", ""))
        if failed or status != "NOT caught (pytest exit 0)":
            raise SystemExit(f"the unmutated tree does not pass {TESTS}: {failed or status}")
    rows = []
    for m in MUTATIONS:
        if only is not None and only not in m[0]:
            continue
        status, failed = run(m)
        first = failed[0].split("::", 1) if failed else ["", ""]
        cell = f"`{first[0]}::{first[1]}`" if failed else "—"
        rows.append(f"| {m[0]} | `{m[1]}` | {status} | {cell} |")
        print(rows[-1], flush=True)
    if only is not None:
        return
    table = "\n".join(
        ["| mutation | file | result | first failing test (pytest -x) |", "|---|---|---|---|", *rows]
    )
    text = OUT.read_text(encoding="utf-8")
    start, end = "<!-- mutations:start -->", "<!-- mutations:end -->"
    head, rest = text.split(start, 1)
    OUT.write_text(head + start + "\n" + table + "\n" + end + rest.split(end, 1)[1], encoding="utf-8")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
