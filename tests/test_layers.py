"""Imports go down the layer order written in the README's layout section, and no modules import
each other in a cycle. Every import counts, a function's own included (read with `ast`).

An import added against the order fails; the one kept is listed below with its reason, and a listed
one that is gone fails too (so that the list only shrinks)."""

import ast
from collections import defaultdict
from pathlib import Path

CHARLI = Path(__file__).resolve().parents[1] / "charli"

# lowest first; the packages (and top-level modules) of one layer may import each other, acyclically
ORDER = [
    {"errors", "fileio", "colour"},
    {"types"},
    {"scene"},
    {"lang"},
    {"motion"},
    {"kernel"},
    {"render", "export"},
    {"reference"},
    {"lsp", "studio"},
    {"notebook"},
    {"cli", "demo", "__init__"},
]

# The one import kept against the order, and why: `Kernel.render(output, ...)` is the one-call render
# of a notebook (docs/jupyter.md, README); the kernel hands over to the renderers there, importing them
# only when it is called, and taking the method off the kernel would break what users write.
UPWARD_DEBT = {
    ("charli.kernel.kernel", "charli.render"),
}
CYCLE_DEBT: list[set[str]] = []


def modules() -> dict[str, Path]:
    found = {}
    for path in CHARLI.rglob("*.py"):
        parts = list(path.relative_to(CHARLI.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def imports() -> dict[str, set[str]]:
    """Module -> the Charli modules it imports (`from pkg import mod` counts mod, not pkg)."""
    mods = modules()
    graph = defaultdict(set)
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[:len(package.split(".")) - node.level + 1]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                targets = [f"{module}.{a.name}" if f"{module}.{a.name}" in mods else module for a in node.names]
            else:
                continue
            for target in targets:
                if target.split(".")[0] != "charli":
                    continue
                while target not in mods:
                    target = target.rpartition(".")[0]
                if target != name:
                    graph[name].add(target)
    return graph


def layer(module: str) -> int:
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else "__init__"
    return next(i for i, names in enumerate(ORDER) if top in names)


def cycles(graph: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index, low, on, stack, found = {}, {}, set(), [], []
    for root in list(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    component = set()
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        component.add(w)
                        if w == v:
                            break
                    if len(component) > 1:
                        found.append(component)
    return found


def test_every_package_has_its_place_in_the_order():
    tops = {m.split(".")[1] if "." in m else "__init__" for m in modules()}
    assert tops <= set().union(*ORDER)


def test_imports_run_down_the_order():
    graph = imports()
    upward = {(a, b) for a, bs in graph.items() for b in bs if layer(b) > layer(a)}
    assert upward - UPWARD_DEBT == set(), "imports up the layer order (README, Layout)"
    assert UPWARD_DEBT - upward == set(), "debts paid: take them off UPWARD_DEBT"


def test_no_modules_import_each_other_in_a_cycle():
    found = cycles(imports())
    assert [c for c in found if c not in CYCLE_DEBT] == []
    assert [c for c in CYCLE_DEBT if c not in found] == [], "cycles broken: take them off CYCLE_DEBT"


def test_the_readme_writes_the_order():
    readme = (CHARLI.parent / "README.md").read_text()
    assert "errors, fileio, colour → types → scene → lang → motion → kernel → render, export" \
           " → reference → lsp, studio → notebook → cli, demo" in " ".join(readme.split())


PRIVATE_DEBT: set[tuple[str, str]] = set()


def test_no_module_imports_a_private_name_from_another():
    found = set()
    for name, path in modules().items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("charli")):
                found |= {(name, a.name) for a in node.names if a.name.startswith("_") and not a.name.startswith("__")}
    assert found - PRIVATE_DEBT == set()
    assert PRIVATE_DEBT - found == set(), "debts paid: take them off PRIVATE_DEBT"
