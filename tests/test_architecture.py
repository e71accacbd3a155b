"""The package's shape: no import cycles, no upward imports, a light ``import stablefuzzy``, size limits.

The layers (lowest first) follow ``../shared/STYLE.md``: a module may import only modules of its own or of a
lower layer. The graph is read from the source (module-level and deferred imports alike) with ``ast``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "stablefuzzy"

#: Layer of each top-level part of the package (lower may not import higher).
LAYERS = {
    "errors": 0, "_checks": 0, "_jit": 0, "_version": 0, "_atomic": 0, "_pool": 0, "_constants": 0, "cache": 0,
    "_arrays": 0,
    "fuzzy": 1, "references": 1, "plant": 1,
    "io": 2, "metrics": 2, "excitation": 2,
    "controllers": 3,
    "io.c_controller": 3,  # exports controllers, so it reads them; certificates reach it as text (provenance)
    "stability": 4,
    "synthesis": 5, "identify": 5, "log_windows": 2,
    "simulate": 5,
    "suite": 6, "tightest": 6, "regions": 6, "witness": 6, "tracking": 6, "datasheet": 6, "provenance": 7, "tuning": 7,
    "_compile": 7, "__init__": 7, "interop": 7,
    "app": 8,
}


def _module(path: Path) -> str:
    rel = path.relative_to(SRC).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(("stablefuzzy", *parts))


def _layer(module: str) -> int:
    rest = module.removeprefix("stablefuzzy").lstrip(".") or "__init__"
    for key in sorted(LAYERS, key=len, reverse=True):
        if rest == key or rest.startswith(key + "."):
            return LAYERS[key]
    raise AssertionError(f"{module}: not in any layer of tests/test_architecture.py")


def _runtime_nodes(tree: ast.AST) -> list[ast.AST]:
    """Every node but those under ``if TYPE_CHECKING:`` (annotations only: not an import at run time)."""
    out, stack = [], [tree]
    while stack:
        node = stack.pop()
        out.append(node)
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and ast.unparse(child.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING"):
                stack.extend(child.orelse)
                continue
            stack.append(child)
    return out


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = set()
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("stablefuzzy"):
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("stablefuzzy"))
    return out


def _graph() -> dict[str, set[str]]:
    mods = {_module(p): p for p in SRC.rglob("*.py")}
    graph = {}
    for name, path in mods.items():
        deps = set()
        for imp in _imports(path):
            # "from stablefuzzy.fuzzy import x" names the package; resolve to the module when it exists.
            deps.add(imp if imp in mods else imp.rsplit(".", 1)[0] if imp.rsplit(".", 1)[0] in mods else imp)
        graph[name] = {d for d in deps if d in mods and d != name}
    return graph


def test_no_upward_imports() -> None:
    bad = [
        f"{m} (layer {_layer(m)}) imports {d} (layer {_layer(d)})"
        for m, deps in _graph().items()
        for d in deps
        if _layer(d) > _layer(m) and not (m == "stablefuzzy" and _layer(d) <= LAYERS["__init__"])
    ]
    assert bad == []



def test_report_is_imported_only_by_the_cli() -> None:
    users = {m for m, deps in _graph().items() for d in deps
             if d.startswith("stablefuzzy.app.report") and not m.startswith("stablefuzzy.app.report")}
    assert users <= {"stablefuzzy.app.cli", "stablefuzzy.app.cli_study"}


def test_no_import_cycles() -> None:
    graph = _graph()
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for dep in sorted(graph[node]):
            # a package's __init__ re-exporting its own submodules is not a cycle of concepts
            if dep.startswith(node + "."):
                continue
            if state.get(dep) == 1:
                cycles.append([*path[path.index(dep):], dep] if dep in path else [node, dep])
            elif dep not in state:
                visit(dep, [*path, dep])
        state[node] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n, [n])
    assert cycles == []


def test_import_stablefuzzy_loads_no_application_library() -> None:
    code = ("import sys, stablefuzzy; print(','.join(m for m in ('pydantic', 'click', 'rich', 'matplotlib', "
            "'scipy.optimize', 'dask', 'control') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == ""


#: Functions still over the limits (issue 9 is not finished for them); each fails strictly once it is fixed.
KNOWN_OVERSIZE: set[str] = set()


def _body_length(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of the function without its docstring."""
    first = node.body[0]
    doc = (first.end_lineno or first.lineno) - first.lineno + 1 if (
        isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str)
    ) else 0
    return (node.end_lineno or node.lineno) - node.lineno + 1 - doc


def _too_big(path: Path) -> list[str]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        if any("njit" in ast.unparse(d) or "vectorize" in ast.unparse(d) for d in node.decorator_list):
            continue  # compiled kernels take flat arguments
        args = [a.arg for a in (*node.args.posonlyargs, *node.args.args) if a.arg not in ("self", "cls")]
        if _body_length(node) > 80 or len(args) > 8:
            out.append(f"{path.relative_to(SRC)}:{node.name}")
    return out


def _size_cases() -> list:
    cases = []
    for path in sorted(SRC.rglob("*.py")):
        known = [k for k in KNOWN_OVERSIZE if k.startswith(str(path.relative_to(SRC)) + ":")]
        marks = [pytest.mark.xfail(strict=True, reason=f"known oversize: {known}")] if known else []
        cases.append(pytest.param(path, id=str(path.relative_to(SRC)), marks=marks))
    return cases


@pytest.mark.parametrize("path", _size_cases())
def test_module_and_function_sizes(path: Path) -> None:
    assert path.read_text(encoding="utf-8").count("\n") <= 600, f"{path.name}: over 600 lines"
    assert _too_big(path) == []
