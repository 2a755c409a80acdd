"""Nothing in the repository points to a file outside it.

Outside reference facts live in docs/reference.md, in the repository's own words; code and
docs cite its sections instead of a file elsewhere. A pure text scan, no imports of the package.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCANNED_DIRS = ("src", "tests", "benchmarks", "docs", "examples", "scripts")
SCANNED_FILES = ("README.md",)
EXCLUDED_DIRS = ("src/equivdp3.egg-info",)
SKIPPED_PARTS = {"__pycache__", ".pytest_cache", ".ruff_cache"}

# The old outside reference file, the shared folder beside the checkout, absolute paths into
# the workspace. Spelled in pieces so that a plain grep for them does not find this file.
_PATTERNS = ("facts" + ".md", "../" + "shared", "/" + "work/")
FORBIDDEN = re.compile("|".join(re.escape(s) for s in _PATTERNS))


def _scanned_files() -> list[Path]:
    this = Path(__file__).resolve()
    excluded = [ROOT / d for d in EXCLUDED_DIRS]
    files = [ROOT / f for f in SCANNED_FILES if (ROOT / f).is_file()]
    for d in SCANNED_DIRS:
        base = ROOT / d
        if not base.is_dir():
            continue
        for path in base.rglob("*"):
            if not path.is_file() or path.resolve() == this:
                continue
            if SKIPPED_PARTS.intersection(path.relative_to(ROOT).parts):
                continue
            if any(path.is_relative_to(e) for e in excluded):
                continue
            files.append(path)
    return files


def test_no_file_refers_outside_the_repository():
    offenders = []
    for path in _scanned_files():
        try:
            text = path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue  # binary data (images, arrays) carries no references
        for lineno, line in enumerate(text.splitlines(), 1):
            m = FORBIDDEN.search(line)
            if m:
                offenders.append(f"{path.relative_to(ROOT)}:{lineno}: {m.group(0)!r}")
    assert not offenders, "references outside the repository:\n" + "\n".join(offenders)


def test_the_scan_sees_the_reference_doc():
    assert ROOT / "docs" / "reference.md" in _scanned_files()
