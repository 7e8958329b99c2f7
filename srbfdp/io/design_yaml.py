"""YAML text of a design file to a mapping: the loader shared by the YAML schema and openMotor ``.ric``.

:class:`DesignLoader` is PyYAML's SafeLoader with floats as people write them and bounded work on
any document (the limits of :mod:`srbfdp.io.limits`: alias bombs, deep nesting, huge integers);
:func:`read_design_text` reads a regular file of bounded size; :func:`read_yaml` turns every way
the text can fail into one :class:`srbfdp.errors.DesignError`.
"""

from __future__ import annotations

import re

import yaml

from ..errors import DesignError
from .limits import MAX_DESIGN_BYTES, MAX_YAML_ALIASES, MAX_YAML_DEPTH, MAX_YAML_INT_DIGITS, MAX_YAML_NODES, read_bounded_bytes

_FLOAT_RE = re.compile(
    r"""^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[0-9][0-9_]*[eE][-+]?[0-9]+
    |\.(?:inf|Inf|INF)|[-+]\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class YamlLimitError(yaml.YAMLError):
    """A YAML document beyond a limit of :mod:`srbfdp.io.limits` (found while it is composed)."""

    def __init__(self, problem: str, mark=None):
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark


try:  # libyaml's event parser in C; the composer (where the limits are counted) stays in Python
    from yaml.cyaml import CParser as _EventParser
except ImportError:  # PyYAML built without libyaml
    _EventParser = None


class DesignLoader(*((_EventParser, yaml.composer.Composer, yaml.constructor.SafeConstructor, yaml.resolver.Resolver)
                     if _EventParser is not None else (yaml.SafeLoader,))):
    """SafeLoader that reads ``4e-05``, ``1e5`` and ``7.0e-3`` as floats (YAML 1.1 wants a dot and a sign),
    with bounded work on any document: at most :data:`~srbfdp.io.limits.MAX_YAML_DEPTH` levels of
    nesting, :data:`~srbfdp.io.limits.MAX_YAML_ALIASES` aliases and
    :data:`~srbfdp.io.limits.MAX_YAML_NODES` nodes with every alias expanded (an alias bomb is
    refused before anything is built from it), integers of at most
    :data:`~srbfdp.io.limits.MAX_YAML_INT_DIGITS` digits.

    The composer is PyYAML's Python one on purpose: it is where the limits are counted (libyaml's
    ``CSafeLoader`` composes in C, out of reach of these checks). The events it composes come from
    libyaml's C parser when PyYAML has it (the Python parser took 1.3 s of CPU for the largest
    document the limits allow, the C one 0.1 s), else from the Python parser.
    """

    def __init__(self, stream):
        if _EventParser is not None:
            _EventParser.__init__(self, stream)
            yaml.composer.Composer.__init__(self)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)
        else:
            super().__init__(stream)
        self._depth = 0
        self._nodes = 0
        self._aliases = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_YAML_ALIASES:
                raise YamlLimitError(f"more than {MAX_YAML_ALIASES} aliases (*name)", self.peek_event().start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        self._nodes += 1
        if self._depth > MAX_YAML_DEPTH:
            raise YamlLimitError(f"nested deeper than {MAX_YAML_DEPTH} levels", self.peek_event().start_mark)
        if self._nodes > MAX_YAML_NODES:
            raise YamlLimitError(f"more than {MAX_YAML_NODES} values", self.peek_event().start_mark)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def get_single_node(self):
        node = yaml.composer.Composer.get_single_node(self)  # not the C parser's own composer
        if node is not None:
            check_expanded_size(node)
        return node


def check_expanded_size(root) -> None:
    """Refuse a composed YAML node graph whose expansion (every alias replaced by what it names)
    holds more than MAX_YAML_NODES nodes or nests deeper than MAX_YAML_DEPTH, or that refers to
    itself. Counted with memoisation over the shared nodes, so the work is linear in the text."""
    memo: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded size, depth)
    entered: set[int] = set()

    def kids(node):
        if isinstance(node, yaml.SequenceNode):
            return node.value
        if isinstance(node, yaml.MappingNode):
            return [x for kv in node.value for x in kv]
        return ()

    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            entered.discard(key)
            ks = kids(node)
            size = 1 + sum(memo[id(k)][0] for k in ks)
            depth = 1 + max((memo[id(k)][1] for k in ks), default=0)
            if size > MAX_YAML_NODES:
                raise YamlLimitError(
                    f"more than {MAX_YAML_NODES} values once its aliases are expanded (an alias bomb?)", node.start_mark)
            if depth > MAX_YAML_DEPTH:
                raise YamlLimitError(f"nested deeper than {MAX_YAML_DEPTH} levels once its aliases are expanded",
                                     node.start_mark)
            memo[key] = (size, depth)
            continue
        if key in memo:
            continue
        entered.add(key)
        stack.append((node, True))
        for k in kids(node):
            if id(k) in entered:
                raise YamlLimitError("an alias refers to the value that contains it (a recursive structure)",
                                     k.start_mark)
            if id(k) not in memo:
                stack.append((k, False))


def _bounded_int(loader, node):
    digits = len(str(node.value).replace("_", "").lstrip("+-"))
    if digits > MAX_YAML_INT_DIGITS:
        raise YamlLimitError(f"an integer of {digits} digits (at most {MAX_YAML_INT_DIGITS})", node.start_mark)
    return yaml.constructor.SafeConstructor.construct_yaml_int(loader, node)


DesignLoader.add_constructor("tag:yaml.org,2002:int", _bounded_int)


DesignLoader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
for _first in list("-+0123456789."):
    DesignLoader.yaml_implicit_resolvers[_first] = [
        (tag, rx) for tag, rx in DesignLoader.yaml_implicit_resolvers.get(_first, []) if tag != "tag:yaml.org,2002:float"
    ]
DesignLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_RE, list("-+0123456789."))


def read_yaml(text: str, *, source: str = "", loader=DesignLoader) -> dict:
    """Parse YAML text into a mapping, or raise DesignError (not YAML, empty, not a mapping)."""
    try:
        data = yaml.load(text, Loader=loader)  # noqa: S506 - loader is a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or (str(exc).splitlines() or [type(exc).__name__])[0]
        if len(problem) > 200:  # PyYAML quotes the offending token (an alias or tag name of any length)
            problem = problem[:197] + "..."
        if "maximum nesting depth" in problem:  # libyaml's scanner, looking ahead past our own count
            exc, problem = YamlLimitError(problem), f"nested deeper than {MAX_YAML_DEPTH} levels"
        if isinstance(exc, YamlLimitError):
            raise DesignError(f"the YAML document exceeds a limit: {problem}{where}", source=source) from None
        raise DesignError(f"not a valid YAML file{where}: {problem}", source=source) from None
    except RecursionError:  # the limits above keep the reader well inside the recursion limit
        raise DesignError(f"the YAML document is nested too deeply (at most {MAX_YAML_DEPTH} levels)",
                          source=source) from None
    if data is None:
        raise DesignError("the design file is empty", source=source)
    if not isinstance(data, dict):
        raise DesignError(
            f"a design file must be a YAML mapping (name:, propellant:, grain:, nozzle: ...), got a {type(data).__name__}",
            source=source,
        )
    return data


def read_design_text(path, *, limit: int = MAX_DESIGN_BYTES, what: str = "design file", error=DesignError) -> str:
    """The text of a design file (UTF-8, a regular file of at most ``limit`` bytes), or an ``error``
    (a DesignError) that names it."""
    from pathlib import Path

    path = Path(path)
    data = read_bounded_bytes(path, error, limit=limit, what=what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"cannot read the file: {exc}", source=str(path)) from None
