"""The part map of docs/architecture.md, enforced: every import between parts runs down the
floors, no modules import each other in a circle, learners import no web or database code, and
the transport imports no domain. The map is read from the document, so the two cannot drift."""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
APP = ROOT / "app"
ARCHITECTURE = ROOT / "docs" / "architecture.md"
# Learners: small, pure, fast (STYLE.md). Their store and service are the only database doors.
LEARNING_DOORS = {"app.learning.models", "app.learning.service"}
WEB_OR_DATABASE = ("sqlalchemy", "fastapi", "starlette", "asyncpg", "aiosqlite", "app.db")
# Each scenario's task as a pure state machine: methods take the time and return events.
STATE_MACHINES = (
    "app.scenarios.c25k.coaching",
    "app.scenarios.nonogram.tutor",
    "app.scenarios.companion.session",
)
WAITING_OR_TELLING = ("asyncio", "redis", "httpx", "websockets", "app.realtime", "app.robot.base")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def part_of(module: str, parts: set[str]) -> str:
    """The longest part named in the map that holds `module` (app.scenarios.c25k, app.kit)."""
    bits = module.split(".")
    for n in range(len(bits), 1, -1):  # `app` itself is a part only as the package's version
        if ".".join(bits[:n]) in parts:
            return ".".join(bits[:n])
    if module == "app" and "app" in parts:
        return "app"
    raise AssertionError(f"{module} is in no part of docs/architecture.md")


def type_only(tree: ast.Module) -> set[ast.AST]:
    """The import statements under `if TYPE_CHECKING:`, which never run."""
    found: set[ast.AST] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            found.update(n for stmt in node.body for n in ast.walk(stmt))
    return found


def imports(path: Path, *, run_time_only: bool = False) -> Iterator[tuple[int, str]]:
    """Every module `path` imports, at any depth (a function's lazy import is an arrow too)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skipped = type_only(tree) if run_time_only else set()
    for node in ast.walk(tree):
        if node in skipped:
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.lineno, node.module
            for alias in node.names:  # `from app.sessions import leases` imports a module
                yield node.lineno, f"{node.module}.{alias.name}"


def floors() -> dict[str, int]:
    """The table of docs/architecture.md: `| floor | parts |`, parts as `app.x` in backticks."""
    found: dict[str, int] = {}
    for line in ARCHITECTURE.read_text(encoding="utf-8").splitlines():
        row = re.match(r"^\|\s*(\d+)\s*\|(.*)\|", line)
        if row:
            for part in re.findall(r"`(app(?:\.\w+)*)`", row.group(2)):
                found[part] = int(row.group(1))
    return found


MODULES = {module_name(p): p for p in sorted(APP.rglob("*.py"))}


def arrows(*, run_time_only: bool = False) -> Iterator[tuple[str, int, str]]:
    """(importer, line, imported module) for every import of another module of app/."""
    for name, path in MODULES.items():
        for line, target in imports(path, run_time_only=run_time_only):
            if target in MODULES and target != name:
                yield name, line, target


class TestPartMap:
    def test_the_map_names_every_part(self):
        parts = set(floors())
        assert len(parts) > 20, "the part map table was not found in docs/architecture.md"
        for name in MODULES:
            part_of(name, parts)

    def test_every_arrow_between_parts_runs_down(self):
        floor = floors()
        up = []
        for importer, line, target in arrows():
            a, b = part_of(importer, set(floor)), part_of(target, set(floor))
            if a != b and floor[a] <= floor[b]:
                up.append(f"{importer}:{line} ({a}, floor {floor[a]}) -> {b} (floor {floor[b]})")
        assert up == []

    def test_no_modules_import_each_other_in_a_circle(self):
        graph: dict[str, set[str]] = {name: set() for name in MODULES}
        for importer, _, target in arrows(run_time_only=True):
            if MODULES[target].name != "__init__.py":  # a package's own __init__ is no arrow
                graph[importer].add(target)
        circles = []
        state: dict[str, int] = {}  # 1: on the path, 2: done
        path: list[str] = []

        def visit(node: str) -> None:
            state[node] = 1
            path.append(node)
            for nxt in sorted(graph[node]):
                if state.get(nxt) == 1:
                    circles.append([*path[path.index(nxt) :], nxt])
                elif nxt not in state:
                    visit(nxt)
            path.pop()
            state[node] = 2

        for node in sorted(graph):
            if node not in state:
                visit(node)
        assert circles == []


class TestPureParts:
    def test_learners_import_no_web_or_database_code(self):
        found = [
            f"{name}:{line} imports {target}"
            for name, path in MODULES.items()
            if name.startswith("app.learning.") and name not in LEARNING_DOORS
            for line, target in imports(path)
            if target.startswith(WEB_OR_DATABASE)
        ]
        assert found == []

    def test_the_transport_imports_no_domain(self):
        floor = floors()
        transport = floor["app.realtime"]
        found = [
            f"{importer}:{line} imports {target}"
            for importer, line, target in arrows()
            if importer.startswith("app.realtime")
            and floor[part_of(target, set(floor))] >= transport
            and not target.startswith("app.realtime")
        ]
        assert found == []

    def test_the_scenarios_do_not_import_one_another(self):
        found = [
            f"{importer}:{line} imports {target}"
            for importer, line, target in arrows()
            if importer.startswith("app.scenarios.")
            and target.startswith("app.scenarios.")
            and importer.split(".")[2] != target.split(".")[2]
        ]
        assert found == []

    def test_the_state_machines_wait_for_nothing_store_nothing_and_tell_no_one(self):
        """What a scenario's state machine imports at run time, at any remove, holds no
        database, web, transport, robot call or event loop; and it has no `await` itself."""
        found = []
        for machine in STATE_MACHINES:
            seen, todo = set(), [machine]
            while todo:
                name = todo.pop()
                if name in seen:
                    continue
                seen.add(name)
                for line, target in imports(MODULES[name], run_time_only=True):
                    if target.startswith(WEB_OR_DATABASE + WAITING_OR_TELLING):
                        found.append(f"{machine}: {name}:{line} imports {target}")
                    elif target in MODULES:
                        todo.append(target)
            tree = ast.parse(MODULES[machine].read_text(encoding="utf-8"))
            found += [
                f"{machine}:{node.lineno} {type(node).__name__}"
                for node in ast.walk(tree)
                if isinstance(node, ast.AsyncFunctionDef | ast.Await)
            ]
        assert found == []
