"""The import layering of DESIGN.md: imports run downward only, no cycles, no module over 600 lines,
no update or output method of a block over 60 lines.

The checker parses the sources with :mod:`ast` (nothing is imported), so it also sees function-local,
class-local and conditional imports; its own behaviour is pinned on synthetic packages at the end.
"""

import ast
import textwrap
from collections import defaultdict
from pathlib import Path
from typing import NamedTuple

PACKAGE = "coman_drake"
PKG_DIR = Path(__file__).resolve().parents[1] / PACKAGE

#: (module, level, kind): a module may import only modules of its own or a lower level. Layers that
#: share a level (runs, analysis) must not import each other. The top ``__init__`` is exempt as an importer.
LAYERS = (
    ("coman_drake._internal", 0, "package"),
    ("coman_drake.robot", 1, "package"),
    ("coman_drake.stabilizer", 2, "package"),
    ("coman_drake.extensions", 3, "package"),
    ("coman_drake.scenario", 4, "module"),
    ("coman_drake.controllers", 5, "package"),
    ("coman_drake.diagram", 6, "module"),
    ("coman_drake.runs", 7, "package"),
    ("coman_drake.analysis", 7, "package"),
    ("coman_drake.bench", 8, "package"),
    ("coman_drake.plotting", 9, "package"),
    ("coman_drake.cli", 10, "package"),
)
LEVEL = {name: level for name, level, _ in LAYERS}
MAX_LINES = 600  # the hard ceiling per module
#: The longest update or output method of a block, lines (a method whose name says it computes a
#: tick, an output, a cache entry or an update: see ``UPDATE_OR_OUTPUT``).
MAX_METHOD_LINES = 60
#: Name prefixes of the methods that compute a block's tick, outputs, caches or updates.
UPDATE_OR_OUTPUT = ("_CalcTick", "_Calc", "_calc", "_update", "_Update", "_output", "_Output",
                    "_sample", "_shift", "_fill", "_kinematics", "_support", "_truth", "_sensed",
                    "_initialize", "DoCalc")


class Edge(NamedTuple):
    """One import of a package module by a package module."""

    importer: str
    imported: str
    lineno: int

    def __str__(self):
        return f"{self.importer} imports {self.imported} (line {self.lineno})"


def module_files(pkg_dir):
    """Map every module under ``pkg_dir`` to its file (a package is named by its ``__init__.py``)."""
    out = {}
    for path in sorted(pkg_dir.rglob("*.py")):
        parts = path.relative_to(pkg_dir.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def exists(root, dotted):
    """Whether ``dotted`` is a module or package on disk under ``root``."""
    path = root.joinpath(*dotted.split("."))
    return path.with_name(path.name + ".py").is_file() or path.is_dir()


def collect_imports(pkg_dir):
    """All imports of package modules, anywhere in each file, resolved to absolute module names."""
    root, edges = pkg_dir.parent, set()
    for module, path in module_files(pkg_dir).items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parts = module.split(".")[: None if is_pkg else -1]
                    parts = parts[: len(parts) - (node.level - 1)]
                    base = ".".join(parts + ([base] if base else []))
                targets = [f"{base}.{a.name}" if exists(root, f"{base}.{a.name}") else base for a in node.names]
            else:
                continue
            for target in targets:
                if (target == PACKAGE or target.startswith(PACKAGE + ".")) and target != module:
                    edges.add(Edge(module, target, node.lineno))
    return sorted(edges)


def layer_of(module):
    """The entry of LAYERS that ``module`` belongs to, or None."""
    return next((name for name in LEVEL if module == name or module.startswith(name + ".")), None)


def upward_imports(edges):
    """The imports of a higher level, or of the top package itself, by a non-top module."""
    bad = []
    for e in edges:
        src, dst = layer_of(e.importer), layer_of(e.imported)
        if e.importer == PACKAGE:
            continue
        if e.imported == PACKAGE or (src and dst and LEVEL[dst] > LEVEL[src]):
            bad.append(e)
    return bad


def sibling_imports(edges):
    """The imports between two different layers of the same level (runs <-> analysis)."""
    pairs = ((e, layer_of(e.importer), layer_of(e.imported)) for e in edges)
    return [e for e, src, dst in pairs if src and dst and src != dst and LEVEL[src] == LEVEL[dst]]


def find_cycle(edges):
    """One import cycle as a path ``[a, b, ..., a]``, or None if the graph is acyclic."""
    graph = defaultdict(set)
    for e in edges:
        graph[e.importer].add(e.imported)
    state, stack = {}, []  # state: 1 = on the DFS stack, 2 = finished

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def missing_layers(pkg_dir):
    """The entries of LAYERS that do not exist on disk as the kind the table says."""
    root = pkg_dir.parent.joinpath
    return [name for name, _, kind in LAYERS
            if not (root(*name.split("."), "__init__.py").is_file() if kind == "package"
                    else root(*name.split(".")[:-1], name.split(".")[-1] + ".py").is_file())]


def unassigned_modules(pkg_dir):
    """The modules under ``pkg_dir`` (other than the top package) that no layer covers."""
    return [m for m in module_files(pkg_dir) if m != PACKAGE and layer_of(m) is None]


def long_update_methods(pkg_dir):
    """The update/output methods (``UPDATE_OR_OUTPUT``) over MAX_METHOD_LINES lines."""
    long = {}
    for module, path in module_files(pkg_dir).items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and node.name.startswith(UPDATE_OR_OUTPUT):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_METHOD_LINES:
                    long[f"{module}.{node.name}"] = n
    return long


def oversized_modules(pkg_dir):
    """The modules over MAX_LINES lines, with their line counts."""
    counts = {m: len(p.read_text().splitlines()) for m, p in module_files(pkg_dir).items()}
    return {m: n for m, n in counts.items() if n > MAX_LINES}


def _report(title, edges):
    return title + ":\n  " + "\n  ".join(map(str, edges))


# ---- the rule, on the real package -------------------------------------------------------------------------


def test_every_layer_exists_and_every_module_has_a_level():
    """Each layer of the table exists on disk and each module under coman_drake/ belongs to a layer."""
    assert not missing_layers(PKG_DIR), f"layers missing on disk (renamed?): {missing_layers(PKG_DIR)}"
    assert not unassigned_modules(PKG_DIR), (
        f"modules with no level: {unassigned_modules(PKG_DIR)}; add them to the layering table LAYERS "
        "in tests/test_layering.py")


def test_no_upward_imports():
    """No module imports a module of a higher level, nor the top package coman_drake itself."""
    edges = collect_imports(PKG_DIR)
    assert edges, "no imports collected: the checker is broken"
    assert not (bad := upward_imports(edges)), _report("upward imports", bad)


def test_runs_and_analysis_do_not_import_each_other():
    """coman_drake.runs and coman_drake.analysis (same level) do not import each other."""
    assert not (bad := sibling_imports(collect_imports(PKG_DIR))), _report("imports between runs/analysis", bad)


def test_import_graph_is_acyclic():
    """The import graph between package modules, function-local imports included, has no cycle."""
    cycle = find_cycle(collect_imports(PKG_DIR))
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_no_update_or_output_method_exceeds_sixty_lines():
    """No block's tick, output, cache or update method is over 60 lines."""
    long = long_update_methods(PKG_DIR)
    assert not long, f"methods over {MAX_METHOD_LINES} lines: " + ", ".join(
        f"{m} ({n})" for m, n in long.items())


def test_no_module_exceeds_line_ceiling():
    """No module under coman_drake/ has more than 600 lines."""
    over = oversized_modules(PKG_DIR)
    assert not over, f"modules over {MAX_LINES} lines: " + ", ".join(f"{m} ({n})" for m, n in over.items())


# ---- self-tests of the checker, on synthetic packages ------------------------------------------------------


def make_package(tmp_path, sources):
    """Write a skeleton coman_drake (every layer, empty) plus ``sources`` under ``tmp_path``."""
    files = {f"{PACKAGE}/__init__.py": ""}
    for name, _, kind in LAYERS:
        files[name.replace(".", "/") + ("/__init__.py" if kind == "package" else ".py")] = ""
    for rel, text in {**files, **sources}.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(textwrap.dedent(text))
    return tmp_path / PACKAGE


def test_checker_flags_upward_imports(tmp_path):
    """Upward imports are flagged: module-level, function-local, relative and through the top package."""
    pkg = make_package(tmp_path, {
        "coman_drake/stabilizer/gait.py": "",
        "coman_drake/robot/model.py": "from coman_drake.stabilizer.gait import Pattern\n",
        "coman_drake/_internal/rows.py": "class Rows:\n    def Load(self):\n        import coman_drake.cli\n",
        "coman_drake/robot/sensors.py": "from ..stabilizer import gait\nif gait:\n    from .. import plotting\n",
        "coman_drake/scenario.py": "from coman_drake import Push\n",
    })
    assert set(upward_imports(collect_imports(pkg))) == {
        Edge("coman_drake.robot.model", "coman_drake.stabilizer.gait", 1),
        Edge("coman_drake._internal.rows", "coman_drake.cli", 3),
        Edge("coman_drake.robot.sensors", "coman_drake.stabilizer.gait", 1),
        Edge("coman_drake.robot.sensors", "coman_drake.plotting", 3),
        Edge("coman_drake.scenario", "coman_drake", 1),
    }


def test_checker_flags_runs_analysis_imports(tmp_path):
    """Imports between runs and analysis are flagged in both directions, absolute and relative."""
    pkg = make_package(tmp_path, {
        "coman_drake/runs/metrics.py": "def f():\n    from coman_drake import analysis\n",
        "coman_drake/analysis/state.py": "from ..runs.metrics import NetCop\n",
    })
    assert set(sibling_imports(collect_imports(pkg))) == {
        Edge("coman_drake.runs.metrics", "coman_drake.analysis", 2),
        Edge("coman_drake.analysis.state", "coman_drake.runs.metrics", 1),
    }


def test_checker_finds_two_module_cycle(tmp_path):
    """A cycle of two modules of one level, closed by a function-local relative import, is found."""
    pkg = make_package(tmp_path, {
        "coman_drake/stabilizer/a.py": "from coman_drake.stabilizer import b\n",
        "coman_drake/stabilizer/b.py": "def f():\n    from . import a\n",
    })
    cycle = find_cycle(collect_imports(pkg))
    assert cycle is not None and cycle[0] == cycle[-1]
    assert set(cycle) == {"coman_drake.stabilizer.a", "coman_drake.stabilizer.b"}


def test_checker_accepts_clean_downward_imports(tmp_path):
    """Downward and same-layer imports resolve correctly and are not flagged."""
    pkg = make_package(tmp_path, {
        "coman_drake/_internal/rows.py": "",
        "coman_drake/robot/model.py": "from coman_drake._internal import rows\n",
        "coman_drake/stabilizer/filters.py": "import coman_drake.robot.model\n",
        "coman_drake/stabilizer/gait.py": "from ..robot.model import X\nfrom . import filters\n",
        "coman_drake/cli/__init__.py": ("from coman_drake import analysis\n"
                                        "from coman_drake.robot import CONSTANT\n"),
        "coman_drake/__init__.py": "from coman_drake.cli import main\n",
    })
    edges = collect_imports(pkg)
    assert {(e.importer, e.imported) for e in edges} == {
        ("coman_drake.robot.model", "coman_drake._internal.rows"),
        ("coman_drake.stabilizer.filters", "coman_drake.robot.model"),
        ("coman_drake.stabilizer.gait", "coman_drake.robot.model"),
        ("coman_drake.stabilizer.gait", "coman_drake.stabilizer.filters"),
        ("coman_drake.cli", "coman_drake.analysis"),
        ("coman_drake.cli", "coman_drake.robot"),
        ("coman_drake", "coman_drake.cli"),
    }
    assert upward_imports(edges) == [] and sibling_imports(edges) == [] and find_cycle(edges) is None


def test_checker_flags_missing_layers_unassigned_and_oversized_modules(tmp_path):
    """A layer missing on disk, a module not in the table and a 601-line module are all reported."""
    pkg = make_package(tmp_path, {"coman_drake/extra.py": "", "coman_drake/diagram.py": "x = 1\n" * 601})
    (pkg / "scenario.py").unlink()
    assert missing_layers(pkg) == ["coman_drake.scenario"]
    assert unassigned_modules(pkg) == ["coman_drake.extra"]
    assert oversized_modules(pkg) == {"coman_drake.diagram": 601}


def test_checker_flags_a_long_update_method(tmp_path):
    """An update or output method over 60 lines is reported; a long helper of another name is not."""
    body = "".join(f"    x{i} = {i}\n" for i in range(61))
    pkg = make_package(tmp_path, {"coman_drake/stabilizer/block.py":
                                  f"def _CalcTick(context):\n{body}\ndef Table():\n{body}"})
    assert long_update_methods(pkg) == {"coman_drake.stabilizer.block._CalcTick": 62}
