# HANARO (SNU Rocket Team) 5 x BATES KNSB static-fire motor, written from the firing's
# config_from_xlsx.csv (OD 90 mm, core 30 mm, 104.5 mm per grain, throat 20 mm, 4996.3 g).
# Assumptions, stated because the source does not give them:
# - density 1692 kg/m3: the weighed mass over the grain volume (ideal KNSB is 1841);
# - KNSB burn-rate law: R. Nakka's published piecewise fit r = a (p/1 MPa)^n mm/s;
# - gamma 1.1361, T0 1600 K, M 39.9 g/mol (Nakka's KNSB): c* = sqrt(R T0/M)/Gamma = 916 m/s;
# - exit diameter 40 mm (expansion 4) and efficiency 0.85: not in the source;
# - burn_area_shape 0.2: the design curve is as uncertain as an openMotor design's.
name: hanaro-knsb
propellant:
  name: KNSB (Nakka)
  density: 1692
  burn_rate:
    - {a_ref: 10.708e-3, p_ref: 1.0e6, n: 0.625, p_min: 0.0, p_max: 0.807e6}
    - {a_ref: 8.763e-3, p_ref: 1.0e6, n: -0.314, p_min: 0.807e6, p_max: 1.503e6}
    - {a_ref: 7.852e-3, p_ref: 1.0e6, n: -0.013, p_min: 1.503e6, p_max: 3.792e6}
    - {a_ref: 3.907e-3, p_ref: 1.0e6, n: 0.535, p_min: 3.792e6, p_max: 7.033e6}
    - {a_ref: 9.653e-3, p_ref: 1.0e6, n: 0.064, p_min: 7.033e6, p_max: 10.67e6}
  cstar: 916
  gamma: 1.1361
  flame_temperature: 1600
grain:
  geometry: {type: bates, segments: 5, outer_diameter: 90 mm, core_diameter: 30 mm, length: 104.5 mm}
nozzle:
  throat_radius: 10 mm
  exit_radius: 20 mm
  efficiency: 0.85
uncertainty:
  burn_area_shape: 0.2
