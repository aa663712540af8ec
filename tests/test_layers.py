"""The package's layers (docs/architecture.md): each imports only the layers below it, and no
module imports a module that imports it back, counting imports inside functions too."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import deformbench

PACKAGE = Path(deformbench.__file__).resolve().parent

#: The layers, lowest first: a module may import its own layer and those below.
LAYERS = (
    ("foundation", {"errors", "registry", "blas", "seeds", "quaternion", "signals", "rundir", "loop", "collector"}),
    ("core", {"shape", "measures", "noise", "control", "laws", "msm", "dynamics", "world", "recordings"}),
    ("config", {"config", "catalog", "timeseries"}),
    ("records", {"recorder", "metrics", "figures"}),
    ("physics", {"physics", "testbed"}),
    ("simulators", {"sim"}),
    ("environment", {"env"}),
    ("runs", {"kinematic", "runner"}),
    ("many runs", {"sweep", "compare", "bench", "replay", "calibrate"}),
    ("interfaces", {"cli", "gym", "docs", "__main__", "deformbench"}),
)
LAYER = {top: rank for rank, (_, tops) in enumerate(LAYERS) for top in tops}
#: The core: the mathematics and the laws, which no simulator, environment or CLI may reach.
CORE = LAYERS[1][1]


def _imports(path: Path, name: str, modules: set[str]) -> set[str]:
    """The package modules ``name`` (at ``path``) imports anywhere in its code, with the packages
    on the way (importing a.b.c runs a and a.b), but not its own enclosing packages."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[:len(package.split(".")) - node.level + 1] if node.level else []
            module = ".".join(base + [node.module] if node.module else base)
            found |= {module} | {f"{module}.{a.name}" for a in node.names}
    out = set()
    for target in found:
        parts = target.split(".")
        out |= {p for p in (".".join(parts[:i]) for i in range(2, len(parts) + 1))
                if p in modules and p != name and not name.startswith(p + ".")}
    return out


def _cycle_through(graph: dict[str, set[str]], start: str) -> list[str] | None:
    """A path of imports from ``start`` back to it, or None."""
    stack, seen = [(start, [start])], set()
    while stack:
        node, path = stack.pop()
        for nxt in graph[node]:
            if nxt == start:
                return path + [start]
            if nxt not in seen:
                seen.add(nxt)
                stack.append((nxt, path + [nxt]))
    return None


def _top(module: str) -> str:
    """The top-level module or package of a module of the package ("deformbench" for itself)."""
    return module.split(".")[1] if "." in module else module


@pytest.fixture(scope="module")
def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports (module level or inside functions)."""
    files = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return {n: _imports(p, n, set(files)) for n, p in files.items()}


def test_every_top_level_module_has_a_layer(import_graph):
    assert {_top(m) for m in import_graph} == set(LAYER)


def test_no_module_imports_a_module_that_imports_it_back(import_graph):
    cycles = {m: c for m in import_graph if (c := _cycle_through(import_graph, m)) is not None}
    assert cycles == {}


def test_each_layer_imports_only_itself_and_the_layers_below(import_graph):
    upward = sorted(f"{m} ({LAYERS[LAYER[_top(m)]][0]}) imports {t} ({LAYERS[LAYER[_top(t)]][0]})"
                    for m, targets in import_graph.items() for t in targets if LAYER[_top(t)] > LAYER[_top(m)])
    assert upward == []


def test_the_core_imports_no_simulator_environment_or_interface(import_graph):
    reached = {_top(t) for m, targets in import_graph.items() if _top(m) in CORE for t in targets}
    assert reached <= set().union(*(tops for _, tops in LAYERS[:2]))


def test_the_import_graph_sees_lazy_imports():
    """The graph the tests walk holds the edges it should, imports inside functions included."""
    build = _imports(PACKAGE / "env" / "build.py", "deformbench.env.build",
                     {"deformbench.sim", "deformbench.env", "deformbench.env.task"})
    mujoco = _imports(PACKAGE / "sim" / "mujoco.py", "deformbench.sim.mujoco",
                      {"deformbench.sim", "deformbench.physics", "deformbench.physics.log"})
    assert build == {"deformbench.sim", "deformbench.env.task"}
    assert mujoco == {"deformbench.physics", "deformbench.physics.log"}


def test_the_tests_folders_mirror_the_package_folders():
    """tests/X/ exists for each subpackage deformbench/X/ and for nothing else, so a module's
    tests are found where the module is."""
    tests = Path(__file__).resolve().parent
    subpackages = {p.parent.name for p in PACKAGE.glob("*/__init__.py")}
    test_folders = {p.name for p in tests.iterdir() if p.is_dir() and any(p.glob("test_*.py"))}
    assert test_folders == subpackages
    assert all((tests / name / "__init__.py").is_file() for name in test_folders)
