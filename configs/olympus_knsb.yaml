# Olympus O-class KNSB static-fire motor (UFJF, Brazil, 2 July 2022; machwave's
# examples/olympus_srm), from the realdata README: 7 BATES segments as built (OD/core/length
# mm, forward to aft) 114.27/46.44/201.03, 114.56/45.15/194.05, 114.70/45.58/202.78,
# 114.72/45.34/194.36, 114.49/60.60/204.18, 114.77/60.49/198.72, 114.74/60.64/193.32;
# propellant 19.84 kg; throat 37 mm, expansion ratio 8, 12 deg divergent half-angle; case
# 128.2 mm ID with a 2-3 mm EPDM liner.
# The segments differ, so the grain is given as its burn-area curve S_b(R), computed for the
# seven segments with both ends and the core burning (BATES: S_b = pi (d + 2R)(L - 2R)
# + 2 (pi/4)(D^2 - (d + 2R)^2) per segment, zero past its web (D - d)/2): the three aft
# segments (60.6 mm core) burn out at R = 26.9-27.1 mm, the four forward ones at 33.9-34.7 mm,
# which is why the pressure falls after its peak.
# Assumptions, stated because the source does not give them:
# - density 1754 kg/m3: the 19.84 kg over the segments' volume (11.309 L) (ideal KNSB 1841);
# - KNSB burn-rate law: R. Nakka's published piecewise fit r = a (p / 1 MPa)^n mm/s;
# - gamma 1.1361, T0 1600 K, M 39.9 g/mol (Nakka's KNSB): c* about 916 m/s;
# - initial free volume 6239 cm^3: the lined bore (128.2 mm less 2 x 2.5 mm of EPDM = 123.2 mm)
#   over the stack length with its spacings (1472.0 mm) less the propellant; the heads'
#   volumes are left out;
# - exit diameter 37 mm x sqrt(8) = 104.65 mm; thrust efficiency 0.88: the divergence factor
#   (1 + cos 12 deg)/2 = 0.989 times 0.89 for the two-phase and combustion losses usual for KNSB;
# - burn_area_shape 0.2: the burn-area curve of a real cast grain is uncertain.
name: olympus-knsb
propellant:
  name: KNSB (Nakka)
  density: 1754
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
  description: 7 BATES segments as built (burn-area curve computed from their dimensions)
  initial_free_volume: 6239 cm^3
  burn_area_curve:
    # R [m]
    web: [0, 0.0008676, 0.0017353, 0.0026029, 0.0034705, 0.0043381, 0.0052058, 0.0060734, 0.006941, 0.0078086, 0.0086763, 0.0095439, 0.0104115, 0.0112791, 0.0121468, 0.0130144, 0.013882, 0.0147496, 0.0156173, 0.0164849, 0.0173525, 0.0182201, 0.0190878, 0.0199554, 0.020823, 0.0216906, 0.0225583, 0.0234259, 0.0242935, 0.0251611, 0.0260288, 0.0268964, 0.026944, 0.026945, 0.027049, 0.02705, 0.027139, 0.02714, 0.027764, 0.0286316, 0.0294993, 0.0303669, 0.0312345, 0.0321021, 0.0329698, 0.0338374, 0.033914, 0.033915, 0.034559, 0.03456, 0.034689, 0.03469, 0.034704, 0.034705]
    # S_b [m^2]
    area: [0.34109, 0.344589, 0.347888, 0.350989, 0.353892, 0.356596, 0.359101, 0.361407, 0.363515, 0.365424, 0.367135, 0.368647, 0.36996, 0.371075, 0.371991, 0.372708, 0.373226, 0.373546, 0.373668, 0.37359, 0.373314, 0.37284, 0.372167, 0.371295, 0.370224, 0.368955, 0.367487, 0.36582, 0.363955, 0.361891, 0.359629, 0.357168, 0.357027, 0.357024, 0.302709, 0.302707, 0.252351, 0.252349, 0.199361, 0.198001, 0.196527, 0.194939, 0.193238, 0.191424, 0.189496, 0.187454, 0.187269, 0.187266, 0.138246, 0.138244, 0.089912, 0.089911, 0.044859, 0.044858]
nozzle:
  throat_radius: 18.5 mm
  exit_radius: 52.33 mm
  efficiency: 0.88
uncertainty:
  burn_area_shape: 0.2
