# 55 m benchmark-like simple catenary with 3-mass pantograph 1, most probably the model behind
# EN 50318:2018, at 275 km/h. Source tags: REF = reference/benchmark_55m.yaml (OSS-UI defaults,
# attribution unverified: low unless marked otherwise); "chosen:" marks a value it does not give.
name: benchmark55-275
description: 55 m benchmark-like catenary (EN 50318:2018 model, pantograph 1) at 275 km/h
source: reference/benchmark_55m.yaml (OSS-UI defaults, low; acceptance ranges from SEED Table 1)
catenary:
  n_spans: 10                    # chosen: REF unknown (10 or more, statistics on central spans)
  span_length: 55.0              # REF, low
  contact_wire_height: 5.3       # chosen: typical; vertical dynamics do not depend on it
  encumbrance: 1.2               # REF, low
  stagger: 0.2                   # chosen: common; vertical statistics barely depend on it
  lateral_dofs: held             # chosen: the vertical model; the lateral DOFs take no load (VALIDATION.md: free moves no statistic)
  contact_wire:
    mass_per_length: 1.35        # REF, low
    tension: 22000.0             # REF, low
    EA: 1.8e+7                   # chosen: 1.35 kg/m is ~150 mm2 of copper, E ~1.2e11 Pa
    EI: 195.0                    # REF, low
    element_length: 0.25         # SEED (element size of the contact wire)
  messenger:
    mass_per_length: 1.08        # REF, low
    tension: 16000.0             # REF, low
    EA: 1.2e+7                   # chosen: 1.08 kg/m is ~120 mm2 of bronze, E ~1.0e11 Pa
    EI: 131.7                    # REF, low
    element_length: 0.25         # chosen: convergence study in VALIDATION.md (0.5 m: sigma -2 %)
  droppers:
    positions: [4.5, 10.25, 16.0, 21.75, 27.5, 33.25, 39.0, 44.75, 50.5]   # REF, low
    EA: 200000.0                 # REF, low
    mass_per_length: 0.117       # REF, low
    clamp_mass_messenger: 0.195  # REF, low
    clamp_mass_contact_wire: 0.165   # REF, low
  presag_at_droppers: [0.0, 0.024, 0.041, 0.052, 0.055, 0.052, 0.041, 0.024, 0.0]   # REF, low
  steady_arm:
    mass: 1.0                    # chosen: typical registration-arm effective mass
    vertical_stiffness: 2673.58  # REF, low (contact_wire_support_stiffness)
  messenger_support:
    vertical_stiffness: 500000.0 # REF, low
  damping:
    # chosen: Rayleigh fit of a damping ratio of 0.5 % (as the EN 50318:2002 reference, low) at
    # 1 Hz and 20 Hz: alpha = 2 zeta w1 w2 / (w1 + w2), beta = 2 zeta / (w1 + w2)
    rayleigh_alpha: 0.0598       # chosen: see above
    rayleigh_beta: 7.58e-5       # chosen: see above
pantograph:
  # chosen ordering, head first: REF lists the masses from the roof up -- 160 N/m can only be
  # the lower-frame-to-roof spring and 7000 N/m the head suspension -- so the head is 7.5 kg
  masses: [7.5, 9.0, 6.0]        # REF, low; chosen: head-first order, see above
  stiffnesses: [7000.0, 15500.0, 160.0]   # REF, low; chosen: head-first order, see above
  # chosen: unknown; the DSA380's lower-frame damper (reference/seed_case.yaml, high), as a
  # pantograph of this class
  dampings: [0.0, 0.0, 70.0]     # chosen: see above
  # chosen: the EN 50367 AC target Fm = 0.00097 v^2 + 70 N (v in km/h), which the 2018 mean
  # ranges centre on: static force 70 N plus a v^2 aerodynamic force
  static_uplift: 70.0            # chosen: see above
  aerodynamic:
    a: 0.00097                   # chosen: see above
    b: 0.0                       # chosen: see above
    c: 0.0                       # chosen: see above
    mass_index: 0                # chosen: see above; the mean force does not depend on the mass
contact:
  stiffness: 50000.0             # chosen: the usual choice in EN 50318 studies
simulation:
  speed_kmh: 275.0               # SEED Table 1, high (EN 50318:2018 test speed)
  time_step: 5.0e-4              # SEED (sampling at 2000 Hz)
  start_position: 0.0            # chosen: the whole line
  end_position: 550.0            # chosen: the whole line
  coupling:
    tolerance: 1.0e-8            # chosen: m; 10 nm, far below the mm-scale uplift
    max_iterations: 30           # chosen: a generous cap on coupling iterations per step
evaluation:
  first_span: 5                  # chosen: the two central spans of ten
  last_span: 6                   # chosen: the two central spans of ten
  cutoff_hz: 20.0                # SEED Table 1, high (EN 50318 low-pass cut-off)
