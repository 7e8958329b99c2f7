"""Prognosis of a case breach (paper Sec. 7; MODEL.md 'Prognostics'): growth models of the hole
area, their posterior from the pressure increments (Eq. 20), the posterior predictive forward
pass, and the scores of a prediction against what happened.

``run_predict`` (in :mod:`.run`) is the library entry point of ``srbfdp predict``.
"""

from __future__ import annotations

__all__ = ["run_predict"]


def __getattr__(name):
    if name == "run_predict":
        from ..commands.predict import run_predict

        return run_predict
    raise AttributeError(name)
