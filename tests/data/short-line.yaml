# A deliberately tiny line for fast command-line tests (about 650 time steps): the
# en50318-2002-250 scenario with 30 m spans, a coarse mesh and a long time step. Not a
# physical reference; only the CLI's plumbing is tested with it.
name: short-line
description: three 30 m spans of the EN 50318:2002 line, coarse, for fast tests
source: tests/data/short-line.yaml (en50318-2002-250 shrunk for speed)
catenary:
  n_spans: 3                     # chosen: the fewest spans with a central one
  span_length: 30.0              # chosen: short, for speed
  contact_wire_height: 5.3       # as en50318-2002-250
  encumbrance: 1.2               # as en50318-2002-250
  stagger: 0.2                   # as en50318-2002-250
  lateral_dofs: held             # chosen: the vertical model; the lateral DOFs take no load (VALIDATION.md: free moves no statistic)
  contact_wire:
    mass_per_length: 1.35        # as en50318-2002-250
    tension: 20000.0             # as en50318-2002-250
    EA: 1.8e+7                   # as en50318-2002-250
    EI: 195.0                    # as en50318-2002-250
    element_length: 0.5          # chosen: coarse, for speed
  messenger:
    mass_per_length: 1.07        # as en50318-2002-250
    tension: 16000.0             # as en50318-2002-250
    EA: 1.2e+7                   # as en50318-2002-250
    EI: 131.7                    # as en50318-2002-250
    element_length: 1.0          # chosen: coarse, for speed
  droppers:
    positions: [5.0, 15.0, 25.0] # chosen: three droppers in a 30 m span
    stiffness: 1.0e+5            # as en50318-2002-250
    mass_per_length: 0.0         # as en50318-2002-250
    clamp_mass_messenger: 0.0    # as en50318-2002-250
    clamp_mass_contact_wire: 0.0 # as en50318-2002-250
  presag_max: 0.0                # as en50318-2002-250
  steady_arm:
    mass: 1.0                    # as en50318-2002-250
    vertical_stiffness: 300.0    # as en50318-2002-250
  messenger_support:
    vertical_stiffness: 50000.0  # as en50318-2002-250
  damping:
    rayleigh_alpha: 0.0598       # as en50318-2002-250
    rayleigh_beta: 7.58e-5       # as en50318-2002-250
pantograph:
  masses: [7.2, 15.0]            # as en50318-2002-250
  stiffnesses: [4200.0, 50.0]    # as en50318-2002-250
  dampings: [10.0, 90.0]         # as en50318-2002-250
  static_uplift: 120.0           # as en50318-2002-250
  aerodynamic:
    a: 0.0                       # as en50318-2002-250
    b: 0.0                       # as en50318-2002-250
    c: 0.0                       # as en50318-2002-250
    mass_index: 0                # as en50318-2002-250
contact:
  stiffness: 50000.0             # as en50318-2002-250
simulation:
  speed_kmh: 250.0               # as en50318-2002-250
  time_step: 2.0e-3              # chosen: long, for speed
  start_position: 0.0            # chosen: the whole line
  end_position: 90.0             # chosen: the whole line
  coupling:
    tolerance: 1.0e-8            # as en50318-2002-250
    max_iterations: 30           # as en50318-2002-250
evaluation:
  first_span: 2                  # chosen: the central span
  last_span: 2                   # chosen: the central span
  cutoff_hz: 20.0                # as en50318-2002-250
