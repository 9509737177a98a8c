"""Import cycles inside algebra/ and proofs/ (every import statement, also those inside functions).

Run from the repository root: ``python notes/algclean_import_cycles.py``; prints each package's module
graph size and any cycle (strongly connected component of more than one module, or a self-import),
exit 1 if there is one.  (The general test over every package is tests/test_packaging.py's.)
"""
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def edges(pkg):
    mods = {p.stem: p for p in (ROOT / pkg).glob("*.py")}
    out = {m: set() for m in mods}
    for m, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets = []
            if isinstance(node, ast.ImportFrom):
                if node.level == 1:
                    targets = [node.module.split(".")[0]] if node.module else [a.name for a in node.names]
                elif node.level == 0 and node.module and node.module.split(".")[0] == pkg:
                    parts = node.module.split(".")
                    targets = [parts[1]] if len(parts) > 1 else [a.name for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name.split(".")[1] for a in node.names
                           if a.name.split(".")[0] == pkg and "." in a.name]
            out[m] |= {t for t in targets if t in mods and t != "__init__"}
    return out


def cycles(graph):
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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
            if len(comp) > 1 or v in graph[v]:
                comps.append(sorted(comp))
    for v in graph:
        if v not in index:
            visit(v)
    return comps


bad = False
for pkg in ("algebra", "proofs"):
    g = edges(pkg)
    c = cycles(g)
    print(f"{pkg}: {len(g)} modules, {sum(len(v) for v in g.values())} imports, cycles: {c or 'none'}")
    bad |= bool(c)
sys.exit(1 if bad else 0)
