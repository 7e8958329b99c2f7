"""A nozzle throat that grows unlike its ablation law, read from the load cell (docs/model.md, *Throat growth*).

The breach evidence takes any change of s_et smooth enough for the design's burning-area
uncertainty into its baseline, so a throat eroding several times faster than the design says reads
as a nominal firing from pressure alone. The load cell's throat s_t,F = F / (C_F,eff p) does not
depend on the grain: it grows as the real throat does. Its growth relative to the ablation law's,
from the middle of the burn to its end,

    D = median(s_t,F / s_t,law - 1 | last 20 %) - median(s_t,F / s_t,law - 1 | 30-50 %)      [-]

is compared with what the design and the instruments allow,

    T = sqrt((ABLATION_TOLERANCE g_law)^2 + (PAIR_DRIFT f_span)^2 + HEAD_END_DROP^2)             [-]

g_law the law's own growth of the throat area over the same span; f_span the fraction of the
analysed burn between the two spans' centres (a drift grows with time). |D| > T departs from the
law: D > 0 is a throat eroding faster than its law, D < 0 a throat closing (a deposit) or, with a
fault site whose jet points forward, a hole whose jet takes thrust off the load cell
(F = C_F p s_t - C_Fh p s_h). The analysis names the first a nozzle anomaly and leaves the second
undetermined, as it does an excess with an aft-pointing site.

The start span is mid-burn, not the calibration window: a head-end transducer reads the port's
stagnation pressure above the nozzle's by about gamma M_p^2 / 2 (M_p the port-exit Mach number,
proportional to A_t/A_port), which falls as the port opens. For a port of constant length A_port
grows with the free volume, which a grain has doubled or more by mid-burn, leaving a quarter or
less of that drop to change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the design's ablation speed is taken as known within this fraction of it [-]; the throat's
#: growth departs from the law by more only when the nozzle misbehaves
ABLATION_TOLERANCE = 0.5
#: relative gain change of the pressure and thrust pair over a whole burn that healthy transducers
#: may show [-] (thermal drift of the transducers, the load cell's mounting); the reader's channel
#: health takes the same (srbfdp.io.quality.DRIFT_TOLERANCE)
PAIR_DRIFT = 0.05
#: what is left, after mid-burn, of the head-end transducer's drop above the nozzle's pressure [-]
HEAD_END_DROP = 0.005
#: the spans compared, as fractions of the analysed burn [-]
START_SPAN = (0.3, 0.5)
END_SPAN = (0.8, 1.0)


@dataclass(frozen=True)
class ThroatGrowth:
    """Growth of the load cell's throat against the ablation law's over the analysed burn."""

    departure: float  # D [-]
    tolerance: float  # T [-]
    law_growth: float  # g_law [-]
    span_s: tuple[float, float]  # mid-times of the start and end spans [s]

    @property
    def anomalous(self) -> bool:
        return abs(self.departure) > self.tolerance


def throat_growth(t, load_cell_throat, law_throat, active) -> ThroatGrowth | None:
    """D and T of the module docstring, or None with too little of the burn to compare.

    Parameters
    ----------
    t : array_like
        Time [s].
    load_cell_throat, law_throat : array_like
        s_t,F (already divided by the calibration's k_F) and s_t,law [m2].
    active : array_like of bool
        The analysed burn.
    """
    t = np.asarray(t, dtype=float)
    law = np.asarray(law_throat, dtype=float)
    ok = np.asarray(active, dtype=bool) & np.isfinite(load_cell_throat) & (law > 0)
    if ok.sum() < 20:
        return None
    ratio = np.asarray(load_cell_throat, dtype=float) / law - 1.0
    t0, t1 = t[ok][0], t[ok][-1]

    def span(lo, hi):
        return ok & (t >= t0 + lo * (t1 - t0)) & (t <= t0 + hi * (t1 - t0))

    start, end = span(*START_SPAN), span(*END_SPAN)
    if start.sum() < 10 or end.sum() < 10:
        return None
    g_law = float(np.median(law[end]) / np.median(law[start]) - 1.0)
    departure = float(np.median(ratio[end]) - np.median(ratio[start]))
    mid = (float(np.median(t[start])), float(np.median(t[end])))
    f_span = (mid[1] - mid[0]) / (t1 - t0)
    tolerance = float(np.sqrt((ABLATION_TOLERANCE * g_law) ** 2 + (PAIR_DRIFT * f_span) ** 2 + HEAD_END_DROP**2))
    return ThroatGrowth(departure, tolerance, g_law, mid)
