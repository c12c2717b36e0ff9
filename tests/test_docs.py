"""Every relative link and image in README.md and docs/**/*.md points to a tracked file."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# [text](target) and ![alt](target), and HTML src="..."/href="..."
LINK = re.compile(r"\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)|(?:src|href)=\"([^\"]+)\"")
EXTERNAL = re.compile(r"^(?:[a-z][a-z0-9+.-]*:|#)", re.IGNORECASE)


def _tracked() -> set[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: cannot tell which files are tracked")
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True)
    return set(out.stdout.splitlines())


def _documents() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def relative_links(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8")
    text = re.sub(r"```.*?```", "", text, flags=re.DOTALL)  # code blocks are not links
    targets = [a or b for a, b in LINK.findall(text)]
    return [t for t in targets if not EXTERNAL.match(t)]


def test_the_link_pattern_finds_links_images_and_html_sources():
    sample = '[a](docs/x.md#part) ![b](img/y.png "title") <img src="z.gif"> [c](https://e.org) [d](#top)'
    found = [a or b for a, b in LINK.findall(sample)]
    assert [t for t in found if not EXTERNAL.match(t)] == ["docs/x.md#part", "img/y.png", "z.gif"]


@pytest.mark.parametrize("doc", _documents(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_points_to_a_tracked_file(doc):
    tracked = _tracked()
    dead = []
    for target in relative_links(doc):
        rel = (doc.parent / target.split("#")[0]).resolve().relative_to(ROOT).as_posix()
        is_file = rel in tracked
        is_dir = any(name.startswith(rel.rstrip("/") + "/") for name in tracked)
        if not (is_file or is_dir):
            dead.append(target)
    assert not dead, f"{doc.relative_to(ROOT)} links to untracked or missing paths: {dead}"
