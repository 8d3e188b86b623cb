"""The package's modules import each other without cycles, so each layer can be read (and loaded)
without the ones above it.

Counted: every `import` and `from ... import` statement anywhere in a module of `bsb_explorer` (at
module level, inside functions and under `if TYPE_CHECKING`), relative ones resolved, that names a
module of the package; `from package import name` counts as importing the submodule `name` where
there is one. Not counted: a package's `__init__` that Python runs before a submodule (they import
nothing eagerly), and the "module:function" paths a family or a job kind names, which are resolved
only where the job runs.
"""

import ast
from pathlib import Path

import bsb_explorer

ROOT = Path(bsb_explorer.__file__).parent


def module_names() -> dict[str, Path]:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = ("bsb_explorer", *path.relative_to(ROOT).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            found.add(base)
            found |= {f"{base}.{alias.name}" for alias in node.names}
    return {m for m in found if m in modules and m != name}


def graph() -> dict[str, set[str]]:
    modules = module_names()
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 on the current path, 2 finished
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(edges[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for start in sorted(edges):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


def test_the_graph_sees_relative_absolute_and_function_level_imports():
    edges = graph()
    assert "bsb_explorer.registry" in edges["bsb_explorer.engine"]  # from . import registry
    assert "bsb_explorer.models.op3" in edges["bsb_explorer.problems.op3_bsb"]  # from bsb_explorer.models import op3
    assert "bsb_explorer.server" in edges["bsb_explorer.cli"]  # inside cmd_serve
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_the_package_has_no_import_cycles():
    assert find_cycle(graph()) is None



def test_problem_modules_reach_no_layer_above_them():
    above = ("bsb_explorer.sweeps", "bsb_explorer.store", "bsb_explorer.engine", "bsb_explorer.jobs",
             "bsb_explorer.registry", "bsb_explorer.precompute", "bsb_explorer.api")
    for name, targets in graph().items():
        if name.startswith("bsb_explorer.problems."):
            assert not {t for t in targets if t.startswith(above)}, name
