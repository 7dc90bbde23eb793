"""The import rules of the package: the import-linter contracts, and no circles.

The contracts (``[tool.importlinter]`` in ``pyproject.toml``) say which layer may
import which, that repetitive control and ILC are independent and that the numeric
layers draw and show only through the delegations named there. On top of them,
no two modules of ``src/`` import each other, directly or through others: the
module-level graph (every import statement, also those inside functions) has no
strongly connected component of more than one module.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[2]


def import_circles(package: str) -> list[list[str]]:
    """Modules of ``package`` that import each other, one sorted list per circle.

    Tarjan's strongly connected components on grimp's module graph, which counts
    every import statement of a module (at the top and inside functions) and
    resolves ``from pkg import name`` to the module ``pkg.name`` when it is one.
    """
    graph = grimp.build_graph(package, cache_dir=None)
    modules = sorted(graph.modules)
    succ = {m: sorted(graph.find_modules_directly_imported_by(m) & graph.modules) for m in modules}
    index, low, on_stack, stack, circles = {}, {}, set(), [], []
    counter = 0
    for root in modules:
        if root in index:
            continue
        # iterative Tarjan: (node, iterator over its successors)
        work = [(root, iter(succ[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, it = work[-1]
            nxt = next(it, None)
            if nxt is not None:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(succ[nxt])))
                elif nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    m = stack.pop()
                    on_stack.discard(m)
                    comp.append(m)
                    if m == node:
                        break
                if len(comp) > 1:
                    circles.append(sorted(comp))
    return circles


def test_no_two_modules_import_each_other():
    circles = import_circles("repetita")
    assert not circles, "modules that import each other: " + "; ".join(
        " <-> ".join(c) for c in circles
    )


def test_circle_finder_finds_circles(tmp_path, monkeypatch):
    # The check above must be able to fail: a package with a direct pair, a
    # three-module circle through a function-level import, and a clean module.
    pkg = tmp_path / "circ_pkg"
    pkg.mkdir()
    files = {
        "__init__.py": "",
        "a.py": "from circ_pkg import b\n",
        "b.py": "import circ_pkg.a\n",
        "c.py": "def f():\n    from circ_pkg.d import g\n",
        "d.py": "from circ_pkg.e import h\ng = 1\n",
        "e.py": "from circ_pkg import c\nh = 2\n",
        "clean.py": "from circ_pkg import a\n",
    }
    for name, text in files.items():
        (pkg / name).write_text(textwrap.dedent(text))
    monkeypatch.syspath_prepend(str(tmp_path))
    circles = import_circles("circ_pkg")
    assert sorted(circles) == [
        ["circ_pkg.a", "circ_pkg.b"],
        ["circ_pkg.c", "circ_pkg.d", "circ_pkg.e"],
    ]


def test_import_linter_contracts_pass():
    exe = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    if not Path(exe).exists():
        pytest.fail("lint-imports is not installed: pip install -e '.[test]'")
    run = subprocess.run(
        [exe, "--no-cache", "--config", str(ROOT / "pyproject.toml")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    # all four contracts were read and kept (a renamed table would check nothing)
    assert run.stdout.count(" KEPT") == 4, run.stdout[-4000:]
