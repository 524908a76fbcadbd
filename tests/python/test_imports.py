"""No import cycles among the modules of sphwall and experiments.

Every import counts, at the top of a module or inside a function: one hidden
in a function is still a cycle, only deferred to when the function runs.
"""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = {"sphwall": ROOT / "bindings" / "sphwall", "experiments": ROOT / "experiments"}


def _module_name(package: str, path: Path) -> str:
    parts = [package, *path.relative_to(PACKAGES[package]).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(module: str, is_package: bool, tree: ast.AST, known: set[str]) -> set[str]:
    """The modules of `known` that `module` imports, anywhere in its code."""
    out = set()
    here = module if is_package else module.rpartition(".")[0]  # what a relative import starts from
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = here.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            # `from pkg import mod` imports the module pkg.mod; `from mod import name`, mod itself
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
        else:
            continue
        for name in names:
            # the module itself, or its nearest enclosing module that is one of ours
            while name and name not in known:
                name = name.rpartition(".")[0]
            # a module's own packages have started importing before it runs: no edge back to them
            if name and name != module and not module.startswith(name + "."):
                out.add(name)
    return out


def import_graph() -> dict[str, set[str]]:
    files = {}
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            if "runs" not in path.relative_to(folder).parts:
                files[_module_name(package, path)] = path
    known = set(files)
    return {m: _imports(m, p.name == "__init__.py", ast.parse(p.read_text(), str(p)), known)
            for m, p in files.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle [a, b, ..., a] of the graph, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        path.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                return path[path.index(n):] + [n]
            if n not in state and (c := visit(n)):
                return c
        path.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (c := visit(m)):
            return c
    return None


def test_the_graph_sees_both_packages_and_imports_in_functions():
    graph = import_graph()
    assert "sphwall.driver" in graph["sphwall.runner"]
    assert "experiments.calibration_report" in graph["experiments.__main__"]  # imported inside a function
    assert "sphwall.sweep" in graph["experiments.calibration"]


def test_find_cycle_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycles():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)
