"""Prognosis of a case breach (paper Sec. 7; docs/model.md 'Prognostics'): growth models of the
hole area, their posterior from the pressure increments (Eq. 20), the posterior predictive forward
pass, and the scores of a prediction against what happened. :func:`.predict.predict_series` is
the whole prediction; ``srbfdp predict`` is :mod:`srbfdp.commands.predict`.
"""
