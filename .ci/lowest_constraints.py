"""Write pip constraints that pin every direct dependency to its declared lower bound.

``pip install -c <this output> ".[test]"`` then builds the oldest environment that
``pyproject.toml`` claims to support (transitive dependencies resolve as usual), so a lower
bound that the code does not really work with fails CI (``.ci/run``).

Usage: ``python .ci/lowest_constraints.py [EXTRA ...] > constraints.txt``
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

BOUND = re.compile(r"^\s*([A-Za-z0-9_.-]+)(\[[^\]]*\])?\s*>=\s*([0-9][^,;\s]*)")


def lowest(requirements: list[str]) -> dict[str, str]:
    pins = {}
    for req in requirements:
        match = BOUND.match(req)
        if match is None:
            raise SystemExit(f"dependency {req!r} has no '>=' lower bound to pin")
        name, _, version = match.groups()
        pins[name.lower()] = version
    return pins


def main(extras: list[str]) -> None:
    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"]
    reqs = list(project["dependencies"])
    for extra in extras:
        reqs += project["optional-dependencies"][extra]
    for name, version in sorted(lowest(reqs).items()):
        print(f"{name}=={version}")


if __name__ == "__main__":
    main(sys.argv[1:])
