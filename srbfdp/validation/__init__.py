"""Independent validation generator: firings made by physics that is *not* the analysis model.

The analysis (``srbfdp analyze``) inverts the LDPM of ``srbfdp/model/ldpm.py`` (docs/model.md).
A test that analyses what the LDPM produced with the LDPM's priors and noise measures only
self-consistency. This package makes firings that depart from the LDPM on purpose
(docs/validation.md has the full table):

- :mod:`.ballistics`: its own fixed-step RK4 integrator of the mass and energy balances
  (docs/model.md, Eq. 9 in conservative form), a head-end transducer behind an axial pressure
  drop along the port and Lenoir-Robillard erosive burning, burn-rate temperature sensitivity;
- :mod:`.grain`: a real S_b(R) departing smoothly (Legendre terms) by 5-20 % from the design;
- :mod:`.growth`: nozzle-throat laws outside the ablation form and hole-growth laws outside the
  analysis' family, at onsets from 5 % to 95 % of the web;
- :mod:`.sensors`: transducer lag, quantisation, drift, offset, spikes, dropouts, clock jitter;
- :mod:`.campaign_priors`: the stated priors of the campaign (``benchmarks/campaign.py``);
- :mod:`.generator`: one seeded firing from a design, its truth table and its drawn parameters.

It reads only the design's *data* (:class:`srbfdp.motor.Motor`); it calls none of
``srbfdp.model``, ``srbfdp.physics.burn`` or ``srbfdp.diagnose``. No file I/O except in
:func:`.generator.write_firing`.
"""

from .generator import Firing, TruthSpec, make_firing, simulate_truth, write_firing

__all__ = ["Firing", "TruthSpec", "make_firing", "simulate_truth", "write_firing"]
