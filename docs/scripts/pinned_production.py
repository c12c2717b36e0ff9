"""Fingerprint the production path at the pinned points, under the current MODEL_VERSION.

Writes ``tests/data/pinned_production.json``: ``D``, the mode and the end alignment that
:func:`magfil.simulate` gives at default settings at every point of
``tests/data/pinned_reference.json`` (the independent route), labelled with
:data:`magfil.model.version.MODEL_VERSION`. ``tests/test_pinned.py`` then holds the
production path to these numbers, so any change of the physics fails the suite until the
version is bumped and this script rerun. It refuses to overwrite a fingerprint of the same
version whose numbers moved: a change of physics must come with a new version.

Run: ``python docs/scripts/pinned_production.py [--force]`` (about 20 s).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from magfil import FilamentParams, simulate
from magfil.model.version import MODEL_VERSION
from magfil.observables import classify_mode, end_alignment, last_cycle_angles

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "tests" / "data" / "pinned_reference.json"
OUT = ROOT / "tests" / "data" / "pinned_production.json"
FINGERPRINT_TOL = 1e-8  # |D - D_pinned| allowed without a version bump (tests/test_pinned.py)
PARAM_KEYS = ("sperm_number", "m0_fraction", "polarity", "n_links", "mason_number", "drag_ratio")


def params_of(point: dict) -> FilamentParams:
    return FilamentParams(**{k: point[k] for k in PARAM_KEYS})


def fingerprint(point: dict) -> dict:
    result = simulate(params_of(point))
    return {k: point[k] for k in PARAM_KEYS} | {
        "D": result.displacement_per_cycle(),
        "mode": classify_mode(result),
        "end_alignment": end_alignment(last_cycle_angles(result)),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="overwrite even if the version did not change")
    args = parser.parse_args()
    rows = [fingerprint(p) for p in json.loads(REFERENCE.read_text())["points"]]
    if OUT.exists() and not args.force:
        old = json.loads(OUT.read_text())
        if old["model_version"] == MODEL_VERSION:
            moved = [
                (o["sperm_number"], o["m0_fraction"], o["polarity"], o["D"], n["D"])
                for o, n in zip(old["points"], rows, strict=True)
                if abs(o["D"] - n["D"]) > FINGERPRINT_TOL
            ]
            if moved:
                print(
                    f"D moved at {len(moved)} pinned point(s) (first: {moved[0]}) but MODEL_VERSION is still "
                    f"{MODEL_VERSION!r}: bump it in src/magfil/model/version.py, then rerun.",
                    file=sys.stderr,
                )
                return 1
    for r in rows:
        print(json.dumps(r))
    doc = {
        "what": "production D (magfil.simulate, default settings) at the pinned points",
        "script": "docs/scripts/pinned_production.py",
        "model_version": MODEL_VERSION,
        "fingerprint_tol": FINGERPRINT_TOL,
        "points": rows,
    }
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
