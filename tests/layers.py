"""What a layer of hvff_gym imports: the checks behind "nothing below imports what is above it".

Shared by the layers' tests (``tests/planning/test_scene.py``, ``tests/sim/test_sim_scene.py``);
``tests/`` is on ``sys.path`` through its ``conftest.py``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import hvff_gym

PACKAGE = Path(hvff_gym.__file__).parent
"""The hvff_gym package folder."""


def modules_pulled_in(imports: str, prefixes: tuple[str, ...]) -> list[str]:
    """The modules whose names start with one of ``prefixes`` that ``import <imports>`` loads
    in a fresh interpreter, under a bare ``hvff_gym`` package (its ``__init__`` registers the
    envs and so imports gymnasium: this sees what the named modules pull in themselves)."""
    code = (
        "import sys, types\n"
        f"pkg = types.ModuleType('hvff_gym'); pkg.__path__ = [{str(PACKAGE)!r}]\n"
        "sys.modules['hvff_gym'] = pkg\n"
        f"import {imports}\n"
        f"print('\\n'.join(sorted(m for m in sys.modules if m.startswith({prefixes!r}))))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    return out.stdout.split()


def foreign_imports(layer: str, allowed: tuple[str, ...]) -> list[str]:
    """``"<file> imports <module>"`` for every import of an ``hvff_gym`` module in
    ``hvff_gym/<layer>/*.py`` whose name starts with none of ``allowed``."""
    found = []
    for path in sorted((PACKAGE / layer).glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            found += [
                f"{path.name} imports {name}"
                for name in names
                if name.startswith("hvff_gym") and not name.startswith(allowed)
            ]
    return found
