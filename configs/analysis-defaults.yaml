# Analysis options of `srbfdp analyze`, as built in. Pass a copy with `--options FILE` to keep a
# campaign's settings with its data; options given on the command line win over the file.
# Plain numbers are SI; times accept units ("2.5 s", "250 ms").

# Algorithm C variant (docs/model.md, Algorithm C step 4):
#   quasi-steady: s_et = c* rho_p S_b r_b / p                      (the paper)
#   dynamic:      s_et = c* [(rho_p - rho) S_b r_b - V/(kappa R_g T0) dp/dt] / p
# The dp/dt window follows the chamber time constant and the sampling step (not a setting).
method: dynamic
storage_coefficient: gamma     # kappa: gamma (adiabatic, as Eq. 20) or a number between 1 and gamma

# Nominal window of the firing's own start for the flow calibration; null = the first 15 % of
# the burn after the ignition transient, redone up to the onset when a breach opens inside it.
# (--calibrate-on uses sister firings instead.)
calibrate_until: null
web_calibration: true          # scale the burn rate so the web burned equals the design web

# One-sided CUSUM on the hole area in units of the nominal throat area (diagnose/onset.py)
detector:
  min_breach_fraction_of_throat: 0.02   # delta: the smallest breach of interest
  threshold_sigma: 10.0                 # alarm threshold in block-noise sigmas
