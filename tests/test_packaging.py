"""Layout rules of DESIGN.md section 2: who may import whom, and CI = README."""
import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# package -> packages it must never import
FORBIDDEN = {
    "algebra": {"numeric", "proofs", "qmm"},
    "numeric": {"algebra", "proofs", "qmm"},
    "proofs": {"numeric", "qmm"},
}


def _imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


def test_import_rules():
    bad = []
    for pkg, forbidden in FORBIDDEN.items():
        for path in sorted((ROOT / pkg).rglob("*.py")):
            for mod in _imports(path):
                if mod in forbidden:
                    bad.append(f"{path.relative_to(ROOT)} imports {mod}")
    assert not bad, "\n".join(bad)


def _module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _import_targets(name: str, is_pkg: bool, tree: ast.AST, modules: set):
    """Every module of ``modules`` that ``name`` imports, wherever the import
    statement stands (inside functions too), with the packages Python runs on
    the way (``from .a.b import x`` also runs ``a/__init__``), except those
    ``name`` lies in (they are running already)."""
    here = name if is_pkg else name.rpartition(".")[0]
    own = {".".join(name.split(".")[:k]) for k in range(1, name.count(".") + 1)}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")[:len(here.split(".")) - (node.level - 1)]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in modules:          # an attribute, or outside the tree
                t = t.rpartition(".")[0]
            if not t or t == name:
                continue
            parts = t.split(".")
            for k in range(1, len(parts) + 1):
                anc = ".".join(parts[:k])
                if anc in modules and anc not in own and anc != name:
                    yield anc


def import_graph(root: Path, package: str) -> dict:
    """Module -> modules of the same top-level ``package`` it imports (module names)."""
    paths = {_module_name(root, p): p for p in sorted((root / package).rglob("*.py"))}
    modules = set(paths)
    graph = {}
    for name, path in paths.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        graph[name] = set(_import_targets(name, path.name == "__init__.py", tree, modules))
    return graph


def import_cycles(graph: dict) -> list:
    """The strongly connected components with more than one module (Tarjan),
    each as a sorted list: every import cycle lies in one of them."""
    index, low, on, stack, out = {}, {}, set(), [], []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _describe(graph: dict, comp: list) -> str:
    """One cycle through the component, as ``a -> b -> a``."""
    start, path, seen = comp[0], [comp[0]], {comp[0]}
    while True:
        nxt = sorted(w for w in graph[path[-1]] if w in comp)
        back = [w for w in nxt if w == start]
        if back and len(path) > 1:
            return " -> ".join(path + [start])
        step = next((w for w in nxt if w not in seen), None)
        if step is None:
            return " <-> ".join(comp)
        path.append(step)
        seen.add(step)


@pytest.mark.parametrize("package", [
    "numeric",
    "algebra",
    "proofs",
    "qmm",
])
def test_no_import_cycles_inside_a_package(package):
    """No module of a package imports, directly or through others, a module
    that imports it back, counting imports inside functions (issue 11)."""
    graph = import_graph(ROOT, package)
    assert len(graph) > 1
    cycles = import_cycles(graph)
    assert not cycles, "import cycles: " + "; ".join(
        f"{_describe(graph, c)} (modules of the cycle: {', '.join(c)})" for c in cycles)


def test_cycle_check_sees_imports_hidden_in_functions(tmp_path):
    """The check itself: a cycle closed by an import inside a function, one
    through a relative ``from . import``, and one through a package's
    ``__init__`` are found; a clean package passes."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("from .b import g\ndef f():\n    return g()\n")
    (pkg / "b.py").write_text("def g():\n    from .a import f\n    return f\n")
    (pkg / "c.py").write_text("from . import d\n")
    (pkg / "d.py").write_text("import pkg.c\n")
    (pkg / "sub" / "__init__.py").write_text("from ..e import h\n")
    (pkg / "sub" / "x.py").write_text("X = 1\n")
    (pkg / "e.py").write_text("def h():\n    from .sub.x import X\n    return X\n")
    (pkg / "clean.py").write_text("from .sub.x import X\n")
    cycles = import_cycles(import_graph(tmp_path, "pkg"))
    assert sorted(cycles) == [["pkg.a", "pkg.b"], ["pkg.c", "pkg.d"], ["pkg.e", "pkg.sub"]]
    (pkg / "b.py").write_text("def g():\n    return 1\n")
    (pkg / "d.py").write_text("X = 2\n")
    (pkg / "e.py").write_text("def h():\n    return 3\n")
    assert import_cycles(import_graph(tmp_path, "pkg")) == []


def test_ci_runs_readme_test_command():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```(?:bash|sh)?\n(.*?)```", readme, flags=re.S)
    assert len(blocks) >= 2, "README must start with the two set-up commands"
    test_cmd = blocks[1].strip().splitlines()[0].strip()
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    core = test_cmd.replace("--quiet ", "").replace(" -q", "")
    ci_core = ci.replace("--quiet ", "").replace(" -q", "")
    assert core in ci_core, f"README test command {test_cmd!r} not in .ci/run"
    assert "qmm demo" in blocks[0]
