# Texas Tech Raider Aerospace Society subscale characterisation motor: 2 x BATES grain
# (publisher's example_input_propellant2.yaml and the realdata README). Six firings share this
# grain and differ only in throat: 0.344, 0.327, 0.344, 0.327, 0.3195, 0.289 in (fire1..fire6).
# This file holds fire1/fire3's throat (0.344 in); for the others change throat_radius
# (half the throat diameter above).
# From the source:
# - grains 3.05 in long, 0.5 in core, 1.8 in OD, two of them, both ends and the core burning
#   (BATES, no inhibited ends stated);
# - density 0.0556 lb/in^3 = 1539 kg/m3; the grain volume then holds 0.361 kg against the
#   weighed 0.7782 lb = 0.353 kg (2 % apart: the weighed mass is the better propellant mass
#   for c* and I_sp, give it with --propellant-mass 0.353kg).
# Assumptions, stated because the source does not give them:
# - the formulation is not stated: the burn-rate law is the publisher's own fit from these
#   firings, r = 4.454 mm/s (p / 1 MPa)^0.241 (a starting point that calibration corrects);
# - the density (1539 kg/m3) fits a potassium-nitrate/sugar propellant; its gas is taken as
#   KNSB's (R. Nakka: gamma 1.1361, T0 1600 K, M 39.9 g/mol, c* about 916 m/s);
# - exit diameter 2 x the throat (expansion ratio 4) and thrust efficiency 0.85: not in the
#   source, typical of a subscale conical nozzle;
# - burn_area_shape 0.2: the burn-area curve of a real cast grain is uncertain.
name: raider-ttu-2xbates
propellant:
  name: raider propellant2 (formulation not stated; KNSB-like gas assumed)
  density: 1539
  burn_rate: {a_ref: 4.454e-3, p_ref: 1.0e6, n: 0.241}
  cstar: 916
  gamma: 1.1361
  flame_temperature: 1600
grain:
  geometry: {type: bates, segments: 2, outer_diameter: 1.8 in, core_diameter: 0.5 in, length: 3.05 in}
nozzle:
  throat_radius: 0.172 in
  exit_radius: 0.344 in
  efficiency: 0.85
uncertainty:
  burn_area_shape: 0.2
