"""The house's layers: each room imports only those below it (import-linter's layers contract in
pyproject.toml), no import circle among modules or rooms, and at most ten floors. Every import
counts, a function-local one too (only ``if TYPE_CHECKING:`` imports are left out)."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "biped_slip"
#: The most floors (the longest chain of rooms, each importing the next) the house may have.
MAX_FLOORS = 10


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports() -> dict[str, set[str]]:
    """{module: the package's modules it imports}, function-local imports included."""
    files = {_module(p): p for p in PACKAGE.rglob("*.py")}

    def resolve(name: str):
        while name and name not in files:
            name = name.rpartition(".")[0]
        return name or None

    edges = {m: set() for m in files}
    for m, path in files.items():
        tree = ast.parse(path.read_text())
        guarded = {
            id(n)
            for node in ast.walk(tree)
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
            for b in node.body
            for n in ast.walk(b)
        }
        is_package = path.name == "__init__.py"
        for node in ast.walk(tree):
            if id(node) in guarded or not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = m.split(".") if is_package else m.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)] if node.level else []
                module = ".".join(base + [node.module] if node.module else base) if node.level else node.module or ""
                targets = [module] + [f"{module}.{a.name}" for a in node.names]
            for target in targets:
                r = resolve(target) if target.split(".")[0] == "biped_slip" else None
                if r and r != m and not m.startswith(r + ".") and not (is_package and r.startswith(m + ".")):
                    edges[m].add(r)
    return edges


def _circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    sys.setrecursionlimit(10000)

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in edges:
        if v not in index:
            visit(v)
    return out


def _rooms(edges):
    room = lambda m: ".".join(m.split(".")[:2])  # noqa: E731
    rooms: dict[str, set[str]] = {}
    for m, targets in edges.items():
        if m == "biped_slip":
            continue
        rooms.setdefault(room(m), set()).update(room(t) for t in targets if room(t) not in (room(m), "biped_slip"))
    return rooms


def test_function_local_imports_are_counted():
    edges = _imports()
    # the command line imports its backends inside its functions: those edges must be seen
    assert "biped_slip.studies.reproduce" in edges["biped_slip.cli.reproduce"]


def test_no_import_circle_among_modules_or_rooms():
    edges = _imports()
    assert not _circles(edges)
    assert not _circles(_rooms(edges))
    # the check finds a circle where there is one
    assert _circles({"a": {"b"}, "b": {"a"}, "c": set()}) == [["a", "b"]]


def test_at_most_ten_floors():
    rooms = _rooms(_imports())
    floors: dict[str, int] = {}

    def floor(r):
        if r not in floors:
            floors[r] = 1 + max((floor(t) for t in rooms.get(r, ())), default=0)
        return floors[r]

    top = max(floor(r) for r in rooms)
    assert top <= MAX_FLOORS, sorted(floors.items(), key=lambda x: -x[1])
    assert floors["biped_slip.cli"] == top and floors["biped_slip.errors"] == 1


def test_the_layers_contract_is_kept():
    exe = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))
    proc = subprocess.run([exe], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "1 kept, 0 broken" in proc.stdout
