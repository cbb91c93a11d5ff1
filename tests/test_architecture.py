"""The layout of the package: no import cycles, command lines only in ``cli/``.

The imports are read from the sources with ``ast`` (every ``import`` statement, those
inside functions included), so that a cycle is found whether or not it is hit at run
time.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "drillsweep"


def _module_name(path: Path, root: Path) -> str:
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(root: Path = PACKAGE) -> dict[str, set[str]]:
    """For every module of the package, the modules of the package it imports.

    ``from X import a`` is an edge to the module ``X.a`` where there is one (importing a
    submodule), else to ``X`` itself, whose namespace it reads: ``from . import
    __version__`` in a submodule is an edge into the package root. Edges of a package to
    its own submodules are kept, so that a submodule reading a name of a package whose
    ``__init__`` imports it (at any depth, in a function too) is a cycle.
    """
    modules = {_module_name(p, root): p for p in root.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")
                    anchor = anchor[: len(anchor) - node.level + 1]
                    base = ".".join([*anchor, base] if base else anchor)
                candidates = [
                    f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                    for alias in node.names
                ]
            elif isinstance(node, ast.Import):
                candidates = [alias.name for alias in node.names]
            else:
                continue
            targets |= {c for c in candidates if c in modules and c != name}
        graph[name] = targets
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` as a list of modules, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(module):
        state[module] = 1
        stack.append(module)
        for target in sorted(graph.get(module, ())):
            if state.get(target) == 1:
                return stack[stack.index(target) :] + [target]
            if target not in state:
                found = visit(target)
                if found:
                    return found
        stack.pop()
        state[module] = 2
        return None

    for module in sorted(graph):
        if module not in state:
            found = visit(module)
            if found:
                return found
    return None


def test_the_package_has_no_import_cycle():
    assert find_cycle(import_graph()) is None


def test_the_cycle_finder_finds_a_cycle_through_a_function_level_import(tmp_path):
    package = tmp_path / "drillsweep"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("from . import maps\n")
    (package / "maps.py").write_text("from .sub import theory\n")
    (package / "sub" / "__init__.py").write_text("")
    (package / "sub" / "theory.py").write_text("def f():\n    from ..plots import draw\n")
    (package / "plots.py").write_text("import drillsweep.maps\n")
    cycle = find_cycle(import_graph(package))
    assert cycle is not None and set(cycle) == {"drillsweep.maps", "drillsweep.sub.theory",
                                                "drillsweep.plots"}  # fmt: skip


def test_the_cycle_finder_sees_a_cycle_through_the_package_root(tmp_path):
    # the root imports the accessor, whose method imports maps, which reads a name of
    # the root: a cycle through ``__init__`` (a deferred import included)
    package = tmp_path / "drillsweep"
    package.mkdir()
    (package / "__init__.py").write_text("__version__ = '1'\nfrom . import accessor\n")
    (package / "accessor.py").write_text("def plot():\n    from .maps import draw\n")
    (package / "maps.py").write_text("from . import __version__\n\ndef draw():\n    pass\n")
    cycle = find_cycle(import_graph(package))
    assert cycle is not None
    assert set(cycle) == {"drillsweep", "drillsweep.accessor", "drillsweep.maps"}


def test_importing_a_sibling_module_through_the_package_is_no_edge_into_it(tmp_path):
    package = tmp_path / "drillsweep"
    package.mkdir()
    (package / "__init__.py").write_text("from . import solver\n")
    (package / "solver.py").write_text("from . import labels\n")
    (package / "labels.py").write_text("")
    graph = import_graph(package)
    assert graph["drillsweep.solver"] == {"drillsweep.labels"}
    assert find_cycle(graph) is None


def test_the_library_never_imports_the_command_lines():
    graph = import_graph()
    offenders = {
        module: sorted(t for t in targets if t.startswith("drillsweep.cli"))
        for module, targets in graph.items()
        if not module.startswith("drillsweep.cli") and module != "drillsweep.__main__"
    }
    assert {m: t for m, t in offenders.items() if t} == {}


def _is_main_guard(node) -> bool:
    return (
        isinstance(node, ast.If)
        and isinstance(node.test, ast.Compare)
        and isinstance(node.test.left, ast.Name)
        and node.test.left.id == "__name__"
    )


@pytest.mark.parametrize("path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: p.name)
def test_no_library_module_defines_a_main_or_runs_as_a_script(path):
    if "cli" in path.relative_to(PACKAGE).parts or path.name == "__main__.py":
        return
    tree = ast.parse(path.read_text())
    names = {node.name for node in tree.body if isinstance(node, ast.FunctionDef)}
    assert "main" not in names
    assert not any(_is_main_guard(node) for node in tree.body)


def test_the_numerics_never_import_the_sweep_maps_or_plots():
    graph = import_graph()
    upper = ("drillsweep.sweep", "drillsweep.maps", "drillsweep.plots", "drillsweep.storage")
    for module, targets in graph.items():
        if module.startswith(("drillsweep.numerics", "drillsweep.laws")):
            assert not {t for t in targets if t.startswith(upper)}, module


MAX_FUNCTION_LINES = 100  # docstring and decorators' own lines aside, the def to its end


def _long_functions(root: Path = PACKAGE, limit: int = MAX_FUNCTION_LINES) -> list[str]:
    """Every function (methods and nested functions included) of more than ``limit``
    lines, from its ``def`` to its last line, as "path:line name (lines)"."""
    found = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                if lines > limit:
                    where = path.relative_to(root.parent)
                    found.append(f"{where}:{node.lineno} {node.name} ({lines} lines)")
    return found


def test_no_function_is_longer_than_a_hundred_lines():
    assert _long_functions() == []


def test_the_length_check_counts_nested_functions_and_methods(tmp_path):
    def body(lines, indent):
        return "".join(f"{indent}x{k} = {k}\n" for k in range(lines))

    (tmp_path / "m.py").write_text(
        "def fits():\n" + body(99, "    ")  # 100 lines with its def
        + "class C:\n    def method(self):\n" + body(100, "        ")
        + "def outer():\n    def inner():\n" + body(100, "        ")
    )  # fmt: skip
    found = {entry.split()[1]: entry for entry in _long_functions(tmp_path)}
    assert set(found) == {"method", "inner", "outer"}
    assert found["method"].endswith("(101 lines)") and found["outer"].endswith("(102 lines)")


# ---- the sweep package: one module a stage, in the order its docstring states ---------

SWEEP = PACKAGE / "sweep"
MAX_SWEEP_MODULE_LINES = 300
MAX_SWEEP_FUNCTION_LINES = 80


def _upward_imports(graph: dict[str, set[str]], order: tuple[str, ...]) -> list[str]:
    """Every import of one stage of ``drillsweep.sweep`` from the same or a later stage
    of ``order``, as "importer -> imported"."""
    rank = {f"drillsweep.sweep.{name}": k for k, name in enumerate(order)}
    return sorted(
        f"{module} -> {target}"
        for module, targets in graph.items()
        if module in rank
        for target in targets
        if target in rank and rank[target] >= rank[module]
    )


def test_the_sweep_stages_import_only_downwards():
    from drillsweep.sweep import STAGES

    modules = {p.stem for p in SWEEP.glob("*.py")} - {"__init__"}
    assert set(STAGES) == modules  # every module is a stage of the stated order
    assert _upward_imports(import_graph(), STAGES) == []


def test_the_stage_order_check_finds_an_import_upwards():
    from drillsweep.sweep import STAGES

    graph = import_graph()
    graph["drillsweep.sweep.plan"] = graph["drillsweep.sweep.plan"] | {"drillsweep.sweep.runner"}
    assert _upward_imports(graph, STAGES) == ["drillsweep.sweep.plan -> drillsweep.sweep.runner"]


def test_the_sweep_modules_and_functions_are_short():
    long_modules = [
        p.name
        for p in SWEEP.glob("*.py")
        if len(p.read_text().splitlines()) > MAX_SWEEP_MODULE_LINES
    ]
    assert long_modules == []
    assert _long_functions(SWEEP, MAX_SWEEP_FUNCTION_LINES) == []
