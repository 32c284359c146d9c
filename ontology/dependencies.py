"""Walks of the "uses" graph of concepts (a concept -> the concepts its axioms mention),
shared by validation (naming a cycle) and the OWL import (keeping cycles out, ordering).

Both are iterative: an ontology of thousands of concepts must not exhaust the stack.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping


def path(uses: Mapping[str, Collection[str]], start: str, goal: str) -> list[str] | None:
    """A path start -> ... -> goal along the arcs of ``uses``, or None (depth first)."""
    came_from: dict[str, str | None] = {start: None}
    stack = [start]
    while stack:
        node = stack.pop()
        if node == goal:
            found = [node]
            while (previous := came_from[found[-1]]) is not None:
                found.append(previous)
            return found[::-1]
        for successor in uses.get(node, ()):
            if successor not in came_from:
                came_from[successor] = node
                stack.append(successor)
    return None


def parents_first(uses: Mapping[str, Collection[str]], names: Iterable[str]) -> list[str]:
    """``names`` and everything they use, each after what it uses (a depth-first post
    order, names and parents taken alphabetically). An arc back onto the current path
    (a cycle) is not followed."""
    order: list[str] = []
    done: set[str] = set()
    for name in sorted(names):
        if name in done:
            continue
        stack = [(name, iter(sorted(uses.get(name, ()))))]
        on_path = {name}
        while stack:
            node, parents = stack[-1]
            parent = next(parents, None)
            if parent is None:
                stack.pop()
                on_path.discard(node)
                done.add(node)
                order.append(node)
            elif parent not in done and parent not in on_path:
                on_path.add(parent)
                stack.append((parent, iter(sorted(uses.get(parent, ())))))
    return order


def is_acyclic(uses: Mapping[str, Collection[str]]) -> bool:
    """Kahn's algorithm: the graph is a DAG iff repeatedly removing nodes that use nothing
    (still present) removes every node. Linear, so a valid ontology costs little."""
    nodes = set(uses) | {p for parents in uses.values() for p in parents}
    pending = {node: len(set(uses.get(node, ()))) for node in nodes}
    used_by: dict[str, list[str]] = {}
    for child, parents in uses.items():
        for parent in set(parents):
            used_by.setdefault(parent, []).append(child)
    ready = [node for node, count in pending.items() if count == 0]
    removed = 0
    while ready:
        node = ready.pop()
        removed += 1
        for child in used_by.get(node, ()):
            pending[child] -= 1
            if pending[child] == 0:
                ready.append(child)
    return removed == len(nodes)
