"""The package's layers: imports flow only downwards, and no module imports itself back."""

from __future__ import annotations

import ast
from pathlib import Path

import hexagait

PACKAGE = Path(hexagait.__file__).parent
#: From the bottom up; a module may import its own layer and the layers below it.
LAYERS = (
    "infra",
    "model",
    "sim",
    "methods",
    "analysis",
    "study",
    "gym",
    "benchmark",
    "checks",
    "figures",
    "cli",
)


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {m for m in found if m.startswith("hexagait.")}


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


def _imported_roots(path: Path) -> set[str]:
    """Top-level packages a module imports anywhere: at module level, in functions, under
    ``TYPE_CHECKING``."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module.split(".")[0])
        elif isinstance(node, ast.Import):
            found.update(a.name.split(".")[0] for a in node.names)
    return found


def test_only_figures_imports_matplotlib():
    drawing = [
        name
        for name, path in _modules().items()
        if not (name == "hexagait.figures" or name.startswith("hexagait.figures."))
        and "matplotlib" in _imported_roots(path)
    ]
    assert not drawing, f"matplotlib imported outside hexagait.figures: {sorted(drawing)}"


def test_no_library_module_names_a_flag():
    """Library messages and docs name the library's parameters; only cli/ names --flags
    (cli.options.in_flags translates)."""
    import re

    flag = re.compile(r"(?<![\w-])--[a-z][a-z-]*")
    named = []
    for name, path in _modules().items():
        if name == "hexagait.cli" or name.startswith("hexagait.cli."):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                named += [f"{name}: {m}" for m in flag.findall(node.value)]
    assert not named, named


def test_every_module_is_in_a_layer():
    loose = [m for m in _modules() if m != "hexagait" and _layer(m) is None]
    assert not loose, f"modules outside the layers {LAYERS}: {loose}"


def test_imports_flow_only_downwards():
    upward = []
    for name, path in _modules().items():
        own = _layer(name)
        for imported in _imports(path):
            theirs = _layer(imported)
            if own is not None and theirs is not None and theirs > own:
                upward.append(f"{name} imports {imported}")
    assert not upward, "\n".join(sorted(upward))


def test_no_import_cycles_between_modules():
    modules = _modules()
    graph = {
        name: {
            m for m in _imports(path) if m in modules and m != name and not name.startswith(m + ".")
        }  # a package's own __init__ is its face, not a cycle
        for name, path in modules.items()
    }
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(node: str, stack: list[str]) -> bool:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle.extend(stack[stack.index(nxt) :] + [nxt] if nxt in stack else [node, nxt])
                return True
            if nxt not in state and visit(nxt, stack + [nxt]):
                return True
        state[node] = 2
        return False

    for start in sorted(graph):
        if start not in state and visit(start, [start]):
            break
    assert not cycle, " -> ".join(cycle)


def test_every_subpackage_has_a_public_face():
    import importlib

    for name in (
        *(f"hexagait.{layer}" for layer in LAYERS if layer != "cli"),
        "hexagait.methods.evolution",
        "hexagait.methods.ite",
        "hexagait.methods.miguel",
    ):
        package = importlib.import_module(name)
        names = getattr(package, "__all__", None)
        assert names, f"{name} has no __all__"
        assert [n for n in names if not hasattr(package, n)] == [], name


def test_no_module_pickles_a_file():
    """Checkpoints are data (JSON): a pickle from another's directory could run code. (Process
    pools pickle their tasks; that is the executor's business, not a module's.)"""
    users = [name for name, path in _modules().items() if _imports_any(path, ("pickle", "dill"))]
    assert not users, users


def _imports_any(path: Path, names: tuple[str, ...]) -> bool:
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] in names for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in names:
            return True
    return False


def _method_name_uses(tree: ast.AST, methods: set[str]) -> list[tuple[int, str]]:
    """Where a module compares with or lists a registered method's name (see the test)."""
    found = []

    def named(node: ast.AST) -> str | None:
        ok = isinstance(node, ast.Constant) and isinstance(node.value, str)
        return node.value if ok and node.value in methods else None  # type: ignore[attr-defined,no-any-return]

    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
        elif isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            operands = list(node.elts)
        else:
            continue
        found += [(node.lineno, name) for name in map(named, operands) if name is not None]
    return found


def test_no_module_outside_the_registry_compares_or_lists_a_method_name():
    """Which methods a figure draws, a finding judges or a budget compares are facts of the
    registry (``hexagait.study.methods``: roles, figure families, combines, online...), so no
    other module names a method to decide something.

    The rule, over every module's AST but the registry's: a string constant equal to a
    registered method's name may not be an operand of a comparison (``==``, ``!=``, ``in``,
    ``not in``, on either side), nor an element of a tuple, list or set literal. Everything else
    is a name used as a key or a label and stays allowed: dict keys and values (a config's
    ``params["adapt"]``, a sidecar's ``"command": "adapt"``), subscripts, call arguments
    (``run_dir("adapt", ...)``, ``run_seed(seed, "evolve", ...)``, a command's name), default
    arguments, docstrings and f-strings."""
    from hexagait.study.methods import METHODS

    registry = PACKAGE / "study" / "methods.py"
    bad = [
        f"{path.relative_to(PACKAGE.parent)}:{line}: {name!r}"
        for path in sorted(PACKAGE.rglob("*.py"))
        if path != registry
        for line, name in _method_name_uses(ast.parse(path.read_text()), set(METHODS))
    ]
    assert not bad, "method names compared or listed outside the registry:\n" + "\n".join(bad)


def test_the_method_name_rule_catches_what_it_names():
    """The scan's rule on a few lines: comparisons and literals caught, keys and calls not."""
    code = (
        "a = m == 'adapt'\nb = 'ite' in names\nc = ('evolve', 'x')\nd = ['miguel']\n"
        "e = {'adapt': 1}\nf = run_dir('adapt')\ng = params['ite']\nh = m == 'tripod'\n"
    )
    lines = [
        line for line, _ in _method_name_uses(ast.parse(code), {"adapt", "ite", "evolve", "miguel"})
    ]
    assert lines == [1, 2, 3, 4]


def test_cross_layer_imports_go_through_faces():
    """A module reaches another layer only through a package's face (its ``__init__``: the
    layer's, or a subpackage's such as ``hexagait.methods.ite``), never into that layer's
    modules: a layer may then rearrange its modules without its users noticing. Within a layer,
    modules import each other directly."""
    modules = _modules()
    faces = {name for name, path in modules.items() if path.name == "__init__.py"}
    bypass = []
    for name, path in modules.items():
        own = _layer(name)
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                targets = [node.module]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            bypass += [
                f"{name}:{node.lineno} imports {t}"
                for t in targets
                if t.startswith("hexagait.") and _layer(t) != own and t not in faces
            ]
    assert not bypass, "\n".join(sorted(bypass))


def test_every_faces_names_load():
    """Each face's ``__all__`` names load (a lazy face imports their owners on first use)."""
    import importlib

    missing = []
    for name, path in _modules().items():
        if path.name != "__init__.py" or name == "hexagait":
            continue
        package = importlib.import_module(name)
        missing += [
            f"{name}.{n}" for n in getattr(package, "__all__", ()) if not hasattr(package, n)
        ]
    assert not missing, missing
