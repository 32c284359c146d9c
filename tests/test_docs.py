"""The docs stay in step with the code: docs/architecture.md names the module of every
route of the app (read off ``app.routes``) and of every CLI command (read off the argparse
parser), every module path and dotted name it gives exists, every module of the packages
is named; and no file refers to a path outside the repository."""

from __future__ import annotations

import argparse
import importlib
import re
from functools import cache
from pathlib import Path

import pytest
from fastapi.routing import APIRoute
from starlette.routing import BaseRoute

from api.cli import build_parser
from api.service.settings import Settings
from api.web.app import create_app
from tests.support import ROOT

DOCS = ROOT / "docs"
ARCHITECTURE = DOCS / "architecture.md"
PACKAGES = ("ontology", "credal", "perception", "mapping", "api", "benchmarks")
SKIPPED_DIRS = {".git", ".venv", "var", "__pycache__", ".pytest_cache", ".ruff_cache",
                ".hypothesis", "build", "node_modules"}
TEXT_SUFFIXES = {".py", ".md", ".toml", ".cfg", ".txt", ".cralc", ".owl", ".html", ".js",
                 ".css", ".json", ".yml", ".yaml", ".sh", ""}
CODE = re.compile(r"`([^`\n]+)`")
LINK = re.compile(r"\]\(([^)\s]+)\)")


def text() -> str:
    return ARCHITECTURE.read_text(encoding="utf-8")


def section(title: str) -> str:
    """The text of architecture.md's ``## title`` section."""
    body = text().split(f"\n## {title}\n", 1)[1]
    return body.split("\n## ", 1)[0]


def table_rows(body: str) -> list[list[str]]:
    """The cells of every table row in ``body`` (header and rule rows left out)."""
    rows = []
    for line in body.splitlines():
        if line.startswith("| ") and not line.startswith("| ---"):
            rows.append([cell.strip() for cell in line.strip().strip("|").split(" | ")])
    return rows[1:] if rows else rows


def code_spans(cell: str) -> list[str]:
    return CODE.findall(cell)


def module_path(module_name: str) -> str:
    """``api.web.routers.maps`` -> ``api/web/routers/maps.py`` (a package: its __init__)."""
    path = ROOT.joinpath(*module_name.split("."))
    if path.is_dir():
        return str((path / "__init__.py").relative_to(ROOT))
    return str(path.with_suffix(".py").relative_to(ROOT))


# -- routes and commands ------------------------------------------------------------


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory):
    data = tmp_path_factory.mktemp("docs-app")
    application = create_app(Settings(data_dir=data, load_sample=False))
    yield application
    application.state.services.close()


def served_routes(routes: list[BaseRoute], prefix: str = "") -> list[tuple[str, BaseRoute]]:
    """Every route with its full path, convertors left out. FastAPI keeps an included
    router as one entry (``original_router``, with the prefix it was included at): its
    routes are inside."""
    found = []
    for route in routes:
        inner = getattr(route, "original_router", None)
        if inner is not None:
            context = getattr(route, "include_context", None)
            found += served_routes(inner.routes, prefix + getattr(context, "prefix", ""))
        else:
            # As the OpenAPI schema writes it: {map_id}, not {map_id:map_id}.
            path = re.sub(r"\{(\w+):\w+\}", r"{\1}", prefix + getattr(route, "path", ""))
            found.append((path, route))
    return found


def documented_routes() -> dict[tuple[str, str], list[str]]:
    """(method, path) -> the cells after them, from the routes table."""
    rows = table_rows(section("The REST service's routes"))
    found = {}
    for method, path, *rest in rows:
        key = (method, code_spans(path)[0])
        assert key not in found, f"architecture.md lists {key} twice"
        found[key] = rest
    return found


def ours(route: BaseRoute) -> bool:
    """A route one of the project's modules serves (the interactive docs' pages come from
    the fastapi-offline package)."""
    return (isinstance(route, APIRoute)
            and route.endpoint.__module__.split(".")[0] in PACKAGES)


def test_every_route_is_named_with_its_module(app) -> None:
    documented = documented_routes()
    served = set()
    for path, route in served_routes(app.routes):
        if not ours(route):
            continue
        for method in sorted(route.methods - {"HEAD"}):
            served.add((method, path))
            assert (method, path) in documented, (
                f"docs/architecture.md does not list {method} {path}")
            module, _call = documented[(method, path)]
            assert code_spans(module) == [module_path(route.endpoint.__module__)], (
                f"{method} {path} is served by {route.endpoint.__module__}")
    assert set(documented) == served, f"stale rows: {set(documented) - served}"
    # The public schema lists no path the walk above missed.
    assert set(app.openapi()["paths"]) <= {path for _method, path in served}


def test_every_other_route_is_named(app) -> None:
    """FastAPI's own pages and the static mounts have no module of ours, but are named."""
    named = set(code_spans(section("The REST service's routes")))
    others = [path for path, route in served_routes(app.routes) if not ours(route)]
    assert "/static" in others and "/openapi.json" in others
    for path in others:
        assert path in named, f"docs/architecture.md does not name {path}"


def command_modules() -> dict[str, str]:
    parser = build_parser()
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {name: sub.get_default("run").__module__ for name, sub in subparsers.choices.items()}


def test_every_command_is_named_with_its_module() -> None:
    documented = {}
    for command, module, *_ in table_rows(section("The command line")):
        documented[code_spans(command)[0]] = code_spans(module)
    commands = command_modules()
    assert set(documented) == set(commands)
    for name, module in commands.items():
        assert documented[name] == [module_path(module)], f"credalmap {name} runs in {module}"


def test_every_stage_names_a_module_and_an_entry_point() -> None:
    for title in ("One observation, stage by stage", "Offline labeling, stage by stage"):
        rows = table_rows(section(title))
        assert len(rows) >= 10, title
        for row in rows:
            assert code_spans(row[1]) and code_spans(row[2]), row


# -- everything architecture.md names exists -----------------------------------------


def is_repo_path(span: str) -> bool:
    first = span.split("/", 1)[0]
    return "/" in span and first in (*PACKAGES, "tests", "docs") and " " not in span


def is_dotted_name(span: str) -> bool:
    return (re.fullmatch(r"[a-z_]+(\.[A-Za-z_][A-Za-z0-9_]*)+", span) is not None
            and span.split(".")[0] in PACKAGES)


def resolve(dotted: str) -> object:
    """The object a dotted name names: the longest importable module, then attributes."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            found: object = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        for attribute in parts[cut:]:
            found = getattr(found, attribute)
        return found
    raise ModuleNotFoundError(dotted)


def test_every_named_path_exists() -> None:
    paths = [s for s in code_spans(text()) if is_repo_path(s)]
    assert len(paths) > 150
    missing = [p for p in paths if not (ROOT / p).exists()]
    assert not missing, f"docs/architecture.md names paths that do not exist: {missing}"


def test_every_dotted_name_resolves() -> None:
    names = sorted({s for s in code_spans(text()) if is_dotted_name(s)})
    assert len(names) > 40
    broken = []
    for name in names:
        try:
            resolve(name)
        except (ImportError, AttributeError):
            broken.append(name)
    assert not broken, f"docs/architecture.md names what does not exist: {broken}"


def test_every_module_is_named() -> None:
    named = set(code_spans(text()))
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            relative = path.relative_to(ROOT)
            if path.name == "__init__.py":
                if len(relative.parts) > 2:  # a sub-package: by its folder or its __init__
                    folder = f"{relative.parent}/"
                    assert folder in named or str(relative) in named, (
                        f"docs/architecture.md does not name {folder}")
                continue
            assert str(relative) in named, f"docs/architecture.md does not name {relative}"


# -- nothing refers outside the tree -------------------------------------------------


@cache
def repository_files() -> tuple[Path, ...]:
    found = []
    for path in sorted(ROOT.rglob("*")):
        relative = path.relative_to(ROOT)
        if any(part in SKIPPED_DIRS or part.endswith(".egg-info") for part in relative.parts):
            continue
        if path.is_file() and path.suffix in TEXT_SUFFIXES:
            found.append(path)
    return tuple(found)


# Built from pieces so that this file does not match itself.
OUTSIDE = ("DESIGN" + ".md", "../" + "shared", "/" + "work/")


def hits_of(needle: str) -> list[str]:
    return [f"{path.relative_to(ROOT)}:{number}"
            for path in repository_files()
            for number, line in enumerate(path.read_text(encoding="utf-8",
                                                         errors="replace").splitlines(), 1)
            if needle in line]


@pytest.mark.parametrize("needle", OUTSIDE)
def test_no_file_refers_outside_the_tree(needle: str) -> None:
    hits = hits_of(needle)
    assert not hits, f"{needle!r} refers outside the repository: {hits}"


def anchors_of(page: Path) -> set[str]:
    """The link targets inside ``page``: ``<a id>`` anchors and GitHub heading slugs."""
    content = page.read_text(encoding="utf-8")
    found = set(re.findall(r'<a id="([^"]+)"></a>', content))
    for heading in re.findall(r"^#+ (.+)$", content, flags=re.MULTILINE):
        slug = re.sub(r"[^\w\- ]", "", heading.lower().replace("`", "")).replace(" ", "-")
        found.add(slug)
    return found


def markdown_pages() -> list[Path]:
    return [p for p in repository_files() if p.suffix == ".md"]


def test_markdown_links_stay_inside_and_resolve() -> None:
    assert ROOT / "README.md" in markdown_pages() and ARCHITECTURE in markdown_pages()
    broken = []
    for page in markdown_pages():
        for target in LINK.findall(page.read_text(encoding="utf-8")):
            if re.match(r"[a-z]+:", target):
                continue  # https:, mailto:
            file_part, _, anchor = target.partition("#")
            linked = (page.parent / file_part).resolve() if file_part else page
            inside = linked.is_relative_to(ROOT) and linked.exists()
            if not inside or (anchor and linked.suffix == ".md"
                              and anchor not in anchors_of(linked)):
                broken.append(f"{page.relative_to(ROOT)}: {target}")
    assert not broken, f"links that leave the tree or lead nowhere: {broken}"


def test_the_readme_links_every_docs_page() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    linked = {target.partition("#")[0] for target in LINK.findall(readme)}
    for page in sorted(DOCS.glob("*.md")):
        assert f"docs/{page.name}" in linked, f"README.md does not link docs/{page.name}"


SECTION_REFERENCE = re.compile(r"design\.md\s+((?:§\d+(?:\.\d+)?(?:-\d+(?:\.\d+)?)?(?:,\s*)?)+)")


def test_every_design_section_cited_exists() -> None:
    """``docs/design.md §6.7`` anywhere in the tree names a section design.md has."""
    anchors = anchors_of(DOCS / "design.md")
    cited = {}
    for path in repository_files():
        content = path.read_text(encoding="utf-8", errors="replace")
        for group in SECTION_REFERENCE.findall(content):
            for number in re.findall(r"\d+(?:\.\d+)?", group):
                cited.setdefault("s" + number.replace(".", "-"), path.relative_to(ROOT))
    assert len(cited) > 30
    missing = {f"§{anchor[1:].replace('-', '.')}": str(where)
               for anchor, where in cited.items() if anchor not in anchors}
    assert not missing, f"sections cited that docs/design.md does not have: {missing}"
