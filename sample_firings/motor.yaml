# Subscale demonstration motor: 3 x BATES, APCP-like propellant, steel case.
# Quasi-steady design point (see `srbfdp validate configs/subscale-demo.yaml`):
#   p = (a rho_p c* S_b / A_t)^(1/(1-n)), a = a_ref / p_ref^n
#   S_b = 0.264-0.286 m2, A_t = pi 0.0122^2 = 4.68e-4 m2  ->  p about 5.3-6.0 MPa,
#   r_b about 3.7-3.9 mm/s over a 38 mm web  ->  burn time about 10 s.
# Plain numbers are SI; strings with units ("6 in", "1000 psi") are accepted too.
name: subscale-demo
propellant:
  name: APCP (demo)
  density: 1760               # kg/m3
  burn_rate: {a_ref: 4.0e-3, p_ref: 6.894757e6, n: 0.35}   # r_b = a_ref (p/p_ref)^n, m/s
  cstar: 1500                 # m/s
  gamma: 1.18
  flame_temperature: 3400     # K, for heat transfer
grain:
  geometry:                   # free volume computed: 3 x pi/4 core^2 length
    type: bates
    segments: 3
    outer_diameter: 0.152     # m (about 6 in)
    core_diameter: 0.076      # m
    length: 0.26              # m, each segment
    inhibited_ends: neither
nozzle:
  throat_radius: 0.0122       # m
  exit_radius: 0.0366         # m, expansion ratio 9
  efficiency: 0.97
  ablation: {v_ref: 2.0e-5, p_ref: 6.894757e6, beta: 0.2}   # throat erosion dr/dt at p_ref, m/s
case:
  metal: {density: 7850, specific_heat: 477, conductivity: 42.7, melting_point: 1700, latent_heat: 2.47e5}
fault_sites:
  - {name: port_closure, geometry: disk_edge, disk_radius: 0.010, jet_direction: forward}
  - {name: side_wall, geometry: circular, jet_direction: radial, max_radius: 0.02}
ambient_pressure: 101325      # Pa
