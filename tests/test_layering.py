"""The packages' layering, read off every module's imports (parsed with ``ast``, not run).

Each package may import only the packages below it:

    ontology  <-  credal  <-  perception
                        <-  mapping      (never perception)
    api: everything above; nothing outside api imports api.

Inside, ``api.service`` (the service's domain) imports no web framework and nothing else
of ``api``, and the bounded sub-packages (``mapping.language``, ``mapping.dataset``,
``api.labeling``) are entered only through their ``__init__``: code outside one imports
the names its ``__all__`` declares, never its inner modules. No import circle joins two
modules. Every import counts, including those inside functions and under
``TYPE_CHECKING``: each is a dependency someone reading or moving the module has to know
about.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

from tests.support import ROOT

PACKAGES = ("ontology", "credal", "perception", "mapping", "api")
MAY_IMPORT = {
    "ontology": frozenset(),
    "credal": frozenset({"ontology"}),
    "perception": frozenset({"ontology", "credal"}),
    "mapping": frozenset({"ontology", "credal"}),
    "api": frozenset({"ontology", "credal", "perception", "mapping"}),
}
BOUNDED = ("mapping.language", "mapping.dataset", "api.labeling")
WEB_FRAMEWORKS = frozenset({"fastapi", "starlette", "pydantic"})
SERVICE = "api.service"


@dataclass(frozen=True)
class Import:
    """One import statement's target: ``module``, and the ``names`` taken from it."""

    module: str
    names: tuple[str, ...]
    line: int


@cache
def modules() -> dict[str, Path]:
    """Every module of the project's packages, by dotted name (a package by its own)."""
    found: dict[str, Path] = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


def _is_package(name: str) -> bool:
    return modules()[name].name == "__init__.py"


@cache
def imports_of(name: str) -> tuple[Import, ...]:
    """The imports of module ``name``, relative ones resolved to absolute names (each
    module parsed once: every check reads them all)."""
    tree = ast.parse(modules()[name].read_text(encoding="utf-8"))
    package = name if _is_package(name) else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [Import(alias.name, (), node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            found.append(Import(base, tuple(a.name for a in node.names), node.lineno))
    return tuple(found)


def targets(item: Import) -> list[str]:
    """The project modules an import loads: the module, or the names taken from it that
    are modules themselves (``from mapping.language import parser`` loads the inner
    ``mapping.language.parser``). The package ``__init__`` every import of an inner
    module loads on the way is not counted: it is no dependency of the importer's own."""
    inner = [f"{item.module}.{n}" for n in item.names if f"{item.module}.{n}" in modules()]
    takes_from_module = not item.names or len(inner) < len(item.names)
    own = [item.module] if item.module in modules() and takes_from_module else []
    return own + inner


def _package_of(name: str) -> str:
    return name.split(".")[0]


def _inside(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def test_the_scanner_sees_the_imports_it_checks() -> None:
    """The checks below are only as good as the import scanner: it must find modules of
    every package, a plain import, a ``from`` import and an import inside a function."""
    assert {_package_of(m) for m in modules()} == set(PACKAGES)
    assert len(modules()) > 100
    classify = {i.module for i in imports_of("credal.classify")}
    assert "ontology.model" in classify
    check = imports_of("api.cli.check")  # its imports are all inside functions
    assert any(i.module == "ontology.errors" and "OntologyError" in i.names for i in check)


@pytest.mark.parametrize("package", PACKAGES)
def test_a_package_imports_only_the_packages_below_it(package: str) -> None:
    allowed = MAY_IMPORT[package] | {package}
    wrong = [
        f"{modules()[name].relative_to(ROOT)}:{item.line}: imports {item.module}"
        for name in modules() if _package_of(name) == package
        for item in imports_of(name)
        if _package_of(item.module) in PACKAGES and _package_of(item.module) not in allowed
    ]
    assert not wrong, f"{package} may import only {sorted(MAY_IMPORT[package])}:\n" + \
        "\n".join(wrong)


def test_the_service_domain_imports_no_web_framework() -> None:
    """``api.service`` imports neither a web framework nor the rest of ``api`` (the web
    side, the command line, labeling, the sample), which all build on it."""
    assert any(_inside(name, SERVICE) for name in modules()), f"{SERVICE} is missing"
    wrong = [
        f"{modules()[name].relative_to(ROOT)}:{item.line}: imports {item.module}"
        for name in modules() if _inside(name, SERVICE)
        for item in imports_of(name)
        if item.module.split(".")[0] in WEB_FRAMEWORKS
        or (_package_of(item.module) == "api" and not _inside(item.module, SERVICE))
    ]
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("bounded", BOUNDED)
def test_a_bounded_package_is_entered_through_its_init(bounded: str) -> None:
    """Outside ``bounded``, imports name the package, never an inner module, and take
    from it only what its ``__all__`` declares."""
    init = ast.parse(modules()[bounded].read_text(encoding="utf-8"))
    public = next(
        (ast.literal_eval(node.value) for node in init.body if isinstance(node, ast.Assign)
         and any(isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets)),
        None,
    )
    assert public, f"{bounded}/__init__.py declares no __all__"
    wrong = []
    for name in modules():
        if _inside(name, bounded):
            continue
        for item in imports_of(name):
            where = f"{modules()[name].relative_to(ROOT)}:{item.line}"
            inner = [t for t in targets(item) if t != bounded and _inside(t, bounded)]
            wrong += [f"{where}: imports the inner module {t}" for t in inner]
            if item.module == bounded:
                wrong += [f"{where}: {bounded}.{n} is not in its __all__"
                          for n in item.names if n not in public and f"{bounded}.{n}" not in inner]
    assert not wrong, "\n".join(wrong)


def test_no_import_circle_joins_two_modules() -> None:
    graph = {name: sorted({t for item in imports_of(name) for t in targets(item)} - {name})
             for name in modules()}
    circles = []
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(name: str) -> None:
        state[name] = 1
        path.append(name)
        for target in graph[name]:
            if state.get(target) == 1:
                circles.append(" -> ".join([*path[path.index(target):], target]))
            elif target not in state:
                visit(target)
        path.pop()
        state[name] = 2

    for name in graph:
        if name not in state:
            visit(name)
    assert not circles, "import circles:\n" + "\n".join(circles)
