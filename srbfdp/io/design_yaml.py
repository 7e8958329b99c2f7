"""YAML text of a design file to a mapping: the loader shared by the YAML schema and openMotor ``.ric``.

:class:`DesignLoader` is PyYAML's SafeLoader with one change, floats as people write them;
:func:`read_yaml` turns every way the text can fail into one :class:`srbfdp.errors.DesignError`.
"""

from __future__ import annotations

import re

import yaml

from ..errors import DesignError

_FLOAT_RE = re.compile(
    r"""^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[0-9][0-9_]*[eE][-+]?[0-9]+
    |\.(?:inf|Inf|INF)|[-+]\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


class DesignLoader(yaml.SafeLoader):
    """SafeLoader that reads ``4e-05``, ``1e5`` and ``7.0e-3`` as floats (YAML 1.1 wants a dot and a sign)."""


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
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise DesignError(f"not a valid YAML file{where}: {problem}", source=source) from None
    if data is None:
        raise DesignError("the design file is empty", source=source)
    if not isinstance(data, dict):
        raise DesignError(
            f"a design file must be a YAML mapping (name:, propellant:, grain:, nozzle: ...), got a {type(data).__name__}",
            source=source,
        )
    return data


def read_design_text(path) -> str:
    """The text of a design file, or a DesignError that names it."""
    from pathlib import Path

    from ..errors import DesignError

    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DesignError("file not found", source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DesignError(f"cannot read the file: {exc}", source=str(path)) from None
