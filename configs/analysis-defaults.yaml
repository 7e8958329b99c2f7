# Default analysis options for `srbfdp analyze` / `predict` (read by the pipeline).
# Plain numbers are SI; strings with units ("50 ms") are accepted where a time is meant.
# Every value here can be overridden on the command line; a report records what was used.

# Effective-throat reconstruction (Algorithm C, MODEL.md step 4):
#   quasi-steady: s_et = a rho_p c* S_b / p^(1-n)  (the paper)
#   dynamic:      adds the storage term (V/(kappa R_g T0)) dp/dt
method: dynamic
storage_exponent: gamma        # kappa in the storage term: gamma (adiabatic) or 1 (isothermal)
derivative:
  filter: savgol               # smoothing differentiator for dp/dt
  window: 50 ms                # Savitzky-Golay window
  order: 3                     # polynomial order

# Breach detection on the hole area s_h = s_et - s_t, normalised by the nominal band
detector:
  threshold_sigma: 4.0         # hole area must exceed this many one-sigma of the nominal band
  min_duration: 50 ms          # ... for at least this long to count as a breach onset
  ignore_after_ignition: 0.2 s # start-up transient not used for detection
  ignore_before_burnout: 0.2 s # tail-off not used for detection

# Ignition and burnout found on the pressure trace, as fractions of its peak
ignition_fraction: 0.05
burnout_fraction: 0.05

# Prognosis (predict)
prognosis:
  model: auto                  # auto | polynomial | disk_edge | circular
  samples: 500                 # posterior-predictive samples
