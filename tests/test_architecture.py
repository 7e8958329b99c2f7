"""The layering of the package (docs/architecture.md), checked on the source with ``ast``.

Every ``import`` and ``from ... import`` of every module under ``srbfdp/`` counts, at any depth
(module level, inside functions, under ``if TYPE_CHECKING``), relative or absolute. Nothing is
imported: the test reads the files.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "srbfdp"

#: The layers, bottom first. A module may import its own layer and the layers of the rows below
#: it, nothing above; the layers of one row are peers that may not import one another. A layer
#: is a top-level module or package of ``srbfdp`` (``srbfdp`` itself: the package's ``__init__``).
#: The same table as docs/architecture.md.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("srbfdp", "errors"),
    ("units",),
    ("motor", "results"),
    ("physics", "numerics"),
    ("model", "validation"),
    ("diagnose",),
    ("inference",),
    ("prognose",),
    ("io",),
    ("report",),
    ("commands",),
    ("cli",),
)
RANK = {layer: i for i, row in enumerate(LAYERS) for layer in row}

#: Where ``rich`` (the screen) may be imported: the CLI and the commands' display code.
RICH_LAYERS = {"commands", "cli"}

#: The only modules at the top of ``srbfdp/``; everything else there is a package.
TOP_LEVEL_MODULES = {"__init__.py", "cli.py", "motor.py", "results.py", "errors.py", "units.py"}

#: Imports against the layering that are known and not fixed yet, with what is left to do. The
#: test fails on any other; it is an xfail while one of these is still there.
PENDING: dict[tuple[str, str], str] = {}


# ---------------------------------------------------------------------------------------------- graph
def _modules() -> dict[str, tuple[Path, bool]]:
    """Dotted module name -> (file, is a package ``__init__``)."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        out[".".join(parts)] = (path, is_pkg)
    return out


MODULES = _modules()


def _owner(name: str) -> str:
    """The module that defines ``name`` (a dotted path that may end in an attribute)."""
    while name not in MODULES and "." in name:
        name = name.rsplit(".", 1)[0]
    return name


def _imports(module: str) -> list[tuple[str, str | None, int]]:
    """(imported module, imported name or None, line) of every srbfdp import in ``module``."""
    path, is_pkg = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, None, node.lineno) for a in node.names if a.name.split(".")[0] == "srbfdp"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_pkg else module.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "srbfdp":
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                found.append((sub, None, node.lineno) if sub in MODULES else (target, a.name, node.lineno))
    return found


def _third_party(module: str) -> set[str]:
    """Top-level names of the non-srbfdp packages ``module`` imports."""
    path, _ = MODULES[module]
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names.add(node.module.split(".")[0])
    return names - {"srbfdp"}


IMPORTS = {m: _imports(m) for m in MODULES}
EDGES: dict[str, set[str]] = defaultdict(set)
for _m, _found in IMPORTS.items():
    for _target, _name, _line in _found:
        _t = _owner(_target)
        if _t != _m:
            EDGES[_m].add(_t)


def layer_of(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


# ---------------------------------------------------------------------------------------------- tests
def test_the_graph_is_read():
    """A sanity check of the reader itself: known imports are found, relative and function-level."""
    assert "srbfdp.commands.common" in EDGES["srbfdp.commands.analyze"]  # from .common import ...
    assert "srbfdp.io.design" in EDGES["srbfdp.commands.common"]  # inside load_motor
    assert "srbfdp.errors" in EDGES["srbfdp.units"]
    assert len(MODULES) > 50


def test_every_module_has_a_layer():
    unknown = sorted({layer_of(m) for m in MODULES} - set(RANK))
    assert not unknown, (f"packages or modules of srbfdp in no layer: {unknown}; place them in LAYERS "
                         "(and docs/architecture.md)")


def test_no_import_from_a_lower_layer_to_a_higher_one():
    upward = []
    for m, found in sorted(IMPORTS.items()):
        for target, _name, line in found:
            t = _owner(target)
            lm, lt = layer_of(m), layer_of(t)
            if lm != lt and lt in RANK and lm in RANK and not RANK[lt] < RANK[lm]:
                upward.append((m, t, line))
    unexpected = [f"{m}:{line} imports {t} ({layer_of(m)} may not import {layer_of(t)})"
                  for m, t, line in upward if (m, t) not in PENDING]
    assert not unexpected, "imports against the layering:\n" + "\n".join(unexpected)
    left = sorted({(m, t) for m, t, _ in upward})
    if left:
        pytest.xfail("left to do: " + "; ".join(f"{m} -> {t}: {PENDING[(m, t)]}" for m, t in left))


def test_no_import_cycle_between_modules():
    """No strongly connected component of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    cycles = []
    counter = 0
    for root in sorted(MODULES):
        if root in index:
            continue
        work = [(root, iter(sorted(EDGES.get(root, ()))))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in MODULES:
                    continue
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(EDGES.get(w, ())))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    x = stack.pop()
                    on_stack.discard(x)
                    comp.append(x)
                    if x == v:
                        break
                if len(comp) > 1:
                    cycles.append(sorted(comp))
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_no_private_name_imported_from_another_module():
    """``from .x import _helper`` reaches into another module; what it needs should be public.
    Dunder names (``__version__``) are public."""
    bad = [f"{m}:{line} imports {name} from {target}"
           for m, found in sorted(IMPORTS.items()) for target, name, line in found
           if name is not None and name.startswith("_") and not (name.startswith("__") and name.endswith("__"))
           and _owner(target) != m]
    bad += [f"{m}:{line} imports the private module {target}"
            for m, found in sorted(IMPORTS.items()) for target, name, line in found
            if name is None and any(p.startswith("_") and not p.startswith("__") for p in target.split("."))]
    assert not bad, "\n".join(bad)


def test_rich_only_in_the_commands_and_the_cli():
    bad = sorted(m for m in MODULES if "rich" in _third_party(m) and layer_of(m) not in RICH_LAYERS)
    assert not bad, f"rich (the screen) imported outside {sorted(RICH_LAYERS)}: {bad}"


def test_the_top_level_holds_only_the_core_types_the_cli_and_packages():
    stray = sorted(p.name for p in PACKAGE.iterdir()
                   if p.name != "__pycache__"
                   and not (p.is_file() and p.name in TOP_LEVEL_MODULES)
                   and not (p.is_dir() and (p / "__init__.py").is_file()))
    assert not stray, f"srbfdp/ should hold only {sorted(TOP_LEVEL_MODULES)} and packages, not {stray}"
