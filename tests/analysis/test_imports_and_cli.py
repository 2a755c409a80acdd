import pkgutil
import subprocess
import sys

from typer.testing import CliRunner

import equivdp3.analysis
from equivdp3.cli import app


def test_analysis_imports_neither_torch_nor_mujoco():
    modules = [
        m.name for m in pkgutil.iter_modules(equivdp3.analysis.__path__, "equivdp3.analysis.")
    ]
    assert "equivdp3.analysis.report" in modules and "equivdp3.analysis.figures" in modules
    code = (
        "import importlib, sys\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        "bad = [m for m in ('torch', 'mujoco') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_cli_report_prints_the_report_path(tree, tmp_path):
    tree.add_eval("pick_place", "equivdp3", 5, 0, "id", 7, 10)
    out = tmp_path / "out"
    result = CliRunner().invoke(
        app, ["report", "--runs", str(tree.root), "--out", str(out), "--no-figures"]
    )
    assert result.exit_code == 0, result.output
    assert result.output.strip().endswith("report.md")
    assert (out / "report.md").is_file()
    missing = CliRunner().invoke(app, ["report", "--runs", str(tmp_path / "x"), "--out", str(out)])
    assert missing.exit_code != 0
