"""The engine (core, io) imports numpy and the standard library only -- never a UI library."""

import subprocess
import sys


def test_engine_modules_import_no_ui_library():
    code = (
        "import sys, pkgutil, importlib, bgtui.core, bgtui.io\n"
        "for pkg in (bgtui.core, bgtui.io):\n"
        "    for m in pkgutil.iter_modules(pkg.__path__):\n"
        "        importlib.import_module(pkg.__name__ + '.' + m.name)\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
        "('textual', 'rich', 'plotext', 'textual_plotext') or m.startswith('bgtui.tui'))\n"
        "print(bad)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]"
