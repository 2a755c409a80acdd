"""The layering of docs/architecture.md as a test: no package imports one above it, and the
light layers load neither torch nor mujoco (imports inside functions count too)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "equivdp3"
BASE = {"spec", "geometry", "io", "records", "layout", "machine", "stamp", "__version__"}
ALLOWED = {
    **{name: BASE for name in BASE},
    "perception": BASE,
    "encoders": BASE,
    "data": BASE,
    "robot": BASE,
    "analysis": BASE,
    "policy": BASE | {"encoders"},
    "sim": BASE | {"robot", "perception", "data"},
    "train": BASE | {"policy", "encoders", "data"},
    "experts": BASE | {"sim", "robot"},
    "mimicgen": BASE | {"experts", "sim", "data", "robot"},
    "eval": BASE | {"sim", "experts", "policy", "perception", "robot"},
    "sweep": BASE | {"data", "eval", "mimicgen", "train", "analysis"},
}
LIGHT = {
    *("spec", "geometry", "io", "records", "layout", "machine", "stamp"),
    *("perception", "data", "analysis"),
}
NEVER = {  # third-party stacks a layer must not load
    "torch": LIGHT | {"robot", "sim", "experts"},
    "mujoco": LIGHT | {"encoders", "policy", "train"},
}


def _imports(path: Path) -> set[str]:
    """Top-level names of every module ``path`` imports, ``equivdp3.x`` as ``x``."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
            if node.module == "equivdp3":
                names = [f"equivdp3.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            parts = name.split(".")
            out.add(parts[1] if parts[0] == "equivdp3" and len(parts) > 1 else f"<{parts[0]}>")
    return out


def _layer(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


MODULES = sorted(p for p in PACKAGE.rglob("*.py") if _layer(p) not in ("cli", "__init__"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_module_imports_only_layers_below_it(path):
    layer = _layer(path)
    assert layer in ALLOWED, f"{layer} is not in the layer map; add it (and to architecture.md)"
    found = _imports(path)
    upward = {m for m in found if not m.startswith("<") and m != layer} - ALLOWED[layer]
    assert not upward, f"{layer} imports {sorted(upward)}, above it in docs/architecture.md"
    heavy = {lib for lib, layers in NEVER.items() if layer in layers and f"<{lib}>" in found}
    assert not heavy, f"{layer} must not import {sorted(heavy)}"


def test_the_rule_catches_an_upward_import(tmp_path):
    bad = tmp_path / "render.py"
    bad.write_text("from equivdp3 import experts\nfrom equivdp3.policy.planner import DP3Planner\n")
    assert {"experts", "policy"} <= _imports(bad) and not {"experts", "policy"} <= ALLOWED["sim"]
