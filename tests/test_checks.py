"""The README's one test command also runs the linters: ruff, and import-linter's contracts
(the layers core < io < front ends < cli, and no UI library in the engine)."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def tool(name: str) -> str:
    """A console script installed beside this Python (the test extra installs both)."""
    beside = Path(sys.executable).parent / name
    found = str(beside) if beside.exists() else shutil.which(name)
    assert found, f"{name} is not installed: pip install -e '.[test]'"
    return found


def test_ruff_finds_nothing():
    p = subprocess.run([tool("ruff"), "check", "bgtui", "tests", "benchmarks", "scripts"],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr


def test_import_contracts_are_kept():
    p = subprocess.run([tool("lint-imports"), "--no-cache", "--no-logo"], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "Layers: core < io" in p.stdout and "KEPT" in p.stdout
    assert "BROKEN" not in p.stdout
