"""The report page's view of the ``nozzle`` block of ``summary.json``: what the load cell showed of
the throat (docs/model.md, *Throat steps* and *Throat growth*)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .values import finite_or_none as _num


def nozzle_view(nozzle: Mapping[str, Any] | None) -> list[tuple[str, str, str]] | None:
    """(label, value, meaning) rows for the throat's steps and its growth against the ablation law;
    None when the block says nothing (no load cell, or too short a burn)."""
    if not isinstance(nozzle, Mapping):
        return None
    rows: list[tuple[str, str, str]] = []
    for step in nozzle.get("throat_steps") or ():
        frac, sigma, t = (_num(step.get(k)) for k in ("fraction_of_throat", "sigma", "time_s"))
        if frac is None or t is None:
            continue
        width = _num(step.get("width_s")) or 0.0
        rows.append(("Throat step", f"{frac:+.1%} ± {sigma or 0.0:.1%} of the throat area at {t:.3f} s"
                     + (f" (over {width * 1e3:.0f} ms)" if width > 0 else ""),
                     ("an abrupt change of the load cell's throat under every jet hypothesis; the hole is read "
                      "against the throat with it")))
    growth = nozzle.get("throat_growth")
    if isinstance(growth, Mapping):
        d, tol, law = (_num(growth.get(k)) for k in ("departure_fraction", "tolerance_fraction", "law_growth_fraction"))
        span = growth.get("span_s") or (None, None)
        if d is not None and tol is not None:
            when = f" from {span[0]:.2f} to {span[1]:.2f} s" if all(_num(v) is not None for v in span) else ""
            verdict = "beyond" if growth.get("anomalous") else "within"
            law_text = f"; the law itself {law:+.1%}" if law is not None else ""
            rows.append(("Throat growth beyond the ablation law",
                         f"{d:+.1%} of the area{when} ({verdict} ±{tol:.1%}{law_text})",
                         ("the load cell's throat against the design's ablation law, mid-burn to the end; the "
                          "tolerance is the law's speed within 50 % and the transducers' drifts")))
    return rows or None
