"""Analysis options from a YAML file (``srbfdp analyze --options FILE``).

``configs/analysis-defaults.yaml`` holds the built-in defaults in this form; copy it and edit it
to keep a campaign's settings with its data. Unknown keys are errors (they are typos).
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any

from ..errors import OptionError, short_repr
from .limits import MAX_OPTIONS_BYTES, MAX_QUANTITY_CHARS
from ..units import to_si

#: key in the file -> (field of AnalyzeOptions, how to read it)
_TOP = {"method", "storage_coefficient", "calibrate_until", "web_calibration", "detector"}
_DETECTOR = {"min_breach_fraction_of_throat", "threshold_sigma"}


def _unknown(key: str, known: set[str], source: str, where: str):
    near = difflib.get_close_matches(key, sorted(known), n=1) if len(key) <= 100 else []
    hint = f"; did you mean {near[0]!r}?" if near else f"; known: {', '.join(sorted(known))}"
    shown = key if len(key) <= 60 and key.isprintable() else short_repr(key, 60)
    raise OptionError(f"unknown key{hint}", source=source, field=f"{where}{shown}")


def _number(v, source: str, field: str, lo: float, hi: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise OptionError(f"expected a number, got {short_repr(v)}", source=source, field=field)
    if not lo <= float(v) <= hi:
        raise OptionError(f"must be between {lo:g} and {hi:g}, got {v}", source=source, field=field)
    return float(v)


def load_analysis_options(path: str | Path) -> dict[str, Any]:
    """The AnalyzeOptions fields a YAML options file sets (a mapping of field -> value).

    Keys: ``method`` (dynamic | quasi-steady), ``storage_coefficient`` (``gamma`` or a number in
    [1, 2]: kappa of the storage term), ``calibrate_until`` (a time, or null),
    ``web_calibration`` (true | false), ``detector: {min_breach_fraction_of_throat, threshold_sigma}``.
    """
    from .design_yaml import read_design_text, read_yaml

    source = str(path)
    text = read_design_text(path, limit=MAX_OPTIONS_BYTES, what="options file", error=OptionError)
    data = read_yaml(text, source=source) if text.strip() else {}
    if not isinstance(data, dict):
        raise OptionError("expected a mapping of option names to values", source=source)
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key not in _TOP:
            _unknown(str(key), _TOP, source, "")
        if key == "method":
            from ..diagnose.analysis import METHODS

            if value not in METHODS:
                raise OptionError(f"must be dynamic or quasi-steady, got {short_repr(value)}", source=source, field="method")
            out["method"] = value
        elif key == "storage_coefficient":
            out["kappa"] = None if value in (None, "gamma") else _number(value, source, "storage_coefficient", 1.0, 2.0)
        elif key == "calibrate_until":
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float, str))
                                      or (isinstance(value, str) and len(value) > MAX_QUANTITY_CHARS)):
                raise OptionError(f"expected a time such as '2.5 s', got {short_repr(value)}", source=source,
                                  field="calibrate_until")
            if value is not None:
                try:
                    out["calibrate_until"] = to_si(value, "time", what="calibrate_until")
                except Exception as exc:  # a UnitError: say where
                    raise OptionError(str(exc), source=source, field="calibrate_until") from None
        elif key == "web_calibration":
            if not isinstance(value, bool):
                raise OptionError(f"must be true or false, got {short_repr(value)}", source=source, field="web_calibration")
            out["web_calibration"] = value
        elif key == "detector":
            if not isinstance(value, dict):
                raise OptionError("expected a mapping", source=source, field="detector")
            for k, v in value.items():
                if k not in _DETECTOR:
                    _unknown(str(k), _DETECTOR, source, "detector.")
                if k == "min_breach_fraction_of_throat":
                    out["delta"] = _number(v, source, "detector.min_breach_fraction_of_throat", 1e-4, 1.0)
                else:
                    out["threshold"] = _number(v, source, "detector.threshold_sigma", 1.0, 1e3)
    return out
