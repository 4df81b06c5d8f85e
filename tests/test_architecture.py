"""The import graph of ``src/ccik``: no circles, and the layers of ``pyproject.toml`` kept.

The layers contracts themselves are checked by import-linter (``lint-imports``, part of
the README's test command); this test finds every circle, which a layers contract only
reports where it crosses a layer.
"""

from __future__ import annotations

import grimp


def strongly_connected(graph: grimp.ImportGraph) -> list[list[str]]:
    """Tarjan's strongly connected components of more than one module (the circles)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.find_modules_directly_imported_by(v)):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return found


def test_no_module_of_ccik_imports_itself_through_others() -> None:
    graph = grimp.build_graph("ccik")
    # the package's __init__ files re-export their modules; a module importing
    # ``ccik`` itself (the public names) is not a circle of the implementation
    for init in [m for m in graph.modules if graph.find_children(m)]:
        for importer in list(graph.find_modules_that_directly_import(init)):
            graph.remove_import(importer=importer, imported=init)
    assert strongly_connected(graph) == []


def test_the_circle_finder_finds_a_circle() -> None:
    graph = grimp.ImportGraph()
    for name in ("a", "b", "c"):
        graph.add_module(name)
    graph.add_import(importer="a", imported="b")
    graph.add_import(importer="b", imported="a")
    graph.add_import(importer="b", imported="c")
    assert strongly_connected(graph) == [["a", "b"]]
