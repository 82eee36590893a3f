# The seed paper's study case at 300 km/h: Chinese high-speed simple catenary with the DSA380
# pantograph (catenary and pantograph only; vehicle and track are not part of this scenario).
# Source tags: REF = reference/seed_case.yaml (SEED and WANG2016), with its confidence mark;
# "chosen:" marks a value neither source gives.
name: seed-pc-300
description: Seed paper's catenary with the DSA380 pantograph at 300 km/h
source: reference/seed_case.yaml (SEED, WANG2016)
catenary:
  n_spans: 10                    # REF, inferred (WANG2016: 10 spans = 480 m)
  span_length: 48.0              # REF, inferred (WANG2016: 10 spans = 480 m)
  contact_wire_height: 5.3       # REF (SEED installation height)
  encumbrance: 1.6               # REF, high (SEED, WANG2016)
  stagger: 0.2                   # REF (SEED; WANG2016 gives 0.3)
  lateral_dofs: held             # chosen: the vertical model; the lateral DOFs take no load (VALIDATION.md: free moves no statistic)
  contact_wire:                  # CTMH120
    mass_per_length: 1.082       # REF (SEED)
    tension: 27000.0             # REF (WANG2016)
    # chosen: the seed's "10^6 N/m" is garbled; EA of 120 mm2 CuMg with E ~1.2e11 Pa
    EA: 1.44e+7                  # chosen: see above
    # chosen: solid round 120 mm2 (d = 12.36 mm): EI = E pi d^4 / 64 = E A^2 / (4 pi), E = 1.2e11 Pa
    EI: 137.0                    # chosen: see above
    element_length: 0.25         # REF (SEED element size)
  messenger:                     # JTMH120
    mass_per_length: 1.068       # REF (SEED)
    tension: 21000.0             # REF (WANG2016)
    EA: 1.2e+7                   # chosen: 120 mm2, E ~1.0e11 Pa, stranded
    EI: 131.7                    # chosen: as the EN 50318 reference messenger
    element_length: 0.25         # chosen: convergence study in VALIDATION.md (0.5 m: sigma -2 %)
  droppers:
    # chosen: the seed gives no dropper layout; five droppers 9.5 m apart with the first 5 m
    # from the support is typical for a 48 m span
    positions: [5.0, 14.5, 24.0, 33.5, 43.0]   # chosen: see above
    stiffness: 1.0e+5            # REF (SEED's "10^5 N/m" read as a dropper stiffness)
    mass_per_length: 0.14        # REF (SEED)
    clamp_mass_messenger: 0.0    # chosen: not given
    clamp_mass_contact_wire: 0.0 # chosen: not given
  presag_max: 0.024              # REF (SEED: 0.5 per mille of the span, see the reference's note)
  steady_arm:
    mass: 1.0                    # chosen: as the 55 m benchmark scenario
    vertical_stiffness: 2673.58  # chosen: as the 55 m benchmark (reference/benchmark_55m.yaml, low)
  messenger_support:
    vertical_stiffness: 500000.0 # chosen: as the 55 m benchmark (reference/benchmark_55m.yaml, low)
  damping:
    # chosen: Rayleigh fit of a damping ratio of 0.5 % (as the EN 50318:2002 reference, low) at
    # 1 Hz and 20 Hz: alpha = 2 zeta w1 w2 / (w1 + w2), beta = 2 zeta / (w1 + w2)
    rayleigh_alpha: 0.0598       # chosen: see above
    rayleigh_beta: 7.58e-5       # chosen: see above
pantograph:                      # DSA380
  masses: [7.12, 6.0, 5.8]       # REF, high (head, upper frame, lower frame)
  stiffnesses: [9430.0, 14100.0, 0.1]   # REF, high (head-upper, upper-lower, lower-roof K3)
  dampings: [0.0, 0.0, 70.0]     # REF, high (..., lower-roof C3)
  static_uplift: 70.0            # REF, high (on the lower frame)
  aerodynamic:                   # REF, high: F = 0.00095 v^2 + 0.0017 v - 0.2 N, v in km/h
    a: 0.00095                   # REF, high
    b: 0.0017                    # REF, high
    c: -0.2                      # REF, high
    mass_index: 1                # REF, high (upper frame)
contact:
  stiffness: 200000.0            # REF (SEED)
simulation:
  speed_kmh: 300.0               # REF (SEED study speed)
  time_step: 5.0e-4              # REF (SEED sampling at 2000 Hz)
  start_position: 0.0            # chosen: the whole line
  end_position: 480.0            # chosen: the whole line
  coupling:
    tolerance: 1.0e-8            # chosen: m; 10 nm, far below the mm-scale uplift
    max_iterations: 30           # chosen: a generous cap on coupling iterations per step
evaluation:
  first_span: 5                  # chosen: the two central spans of ten
  last_span: 6                   # chosen: the two central spans of ten
  cutoff_hz: 20.0                # REF (SEED frequency of interest 0-20 Hz)
