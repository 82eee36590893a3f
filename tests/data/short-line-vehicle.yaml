# The short test line (short-line.yaml) with the vehicle and track of the seed-300 scenario, so
# that the recording tests see the vehicle's topics. Not a physical reference; only the
# recording's plumbing is tested with it.
name: short-line-vehicle
description: the short test line with the vehicle and track of seed-300, for the recording tests
source: tests/data/short-line-vehicle.yaml (tests/data/short-line.yaml with the vehicle-track section of seed-300)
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
vehicle_track:
  vehicle:                       # REF (SEED Table 2; ZHAI's high-speed vehicle)
    car_body_mass: 52000.0       # REF
    car_body_pitch_inertia: 2.31e+6   # REF
    bogie_mass: 3200.0           # REF
    bogie_pitch_inertia: 3120.0  # REF
    wheelset_mass: 1400.0        # REF
    primary_stiffness: 1.87e+6   # REF (per axle box, Zhai's convention)
    # as printed in the seed; unusually high for a primary suspension (typical 1e4-6e4 N s/m)
    primary_damping: 5.0e+5      # REF (flagged: see above)
    secondary_stiffness: 1.72e+6 # REF (per side)
    secondary_damping: 1.96e+5   # REF (per side)
    bogie_centre_distance: 18.0  # REF
    axle_distance: 2.5           # REF
    wheel_radius: 0.4575         # REF (Hertz G = 4.57 R^-0.149 1e-8 m/N^(2/3), ZHAI)
    pantograph_position: 9.0     # chosen: the seed does not say; over the front bogie centre
  track:
    support: ballasted           # REF (SEED Table 3)
    rail_E: 2.059e+11            # REF
    rail_I: 3.217e-5             # REF
    rail_mass_per_length: 60.64  # REF
    pad_stiffness: 6.0e+7        # REF
    pad_damping: 7.5e+4          # REF
    sleeper_spacing: 0.6         # REF
    half_sleeper_mass: 170.0     # REF
    half_sleeper_effective_support_length: 1.175   # REF
    sleeper_width: 0.277         # REF
    ballast_density: 1900.0      # REF
    ballast_E: 1.2e+8            # REF
    ballast_damping: 6.0e+4      # REF
    ballast_shear_stiffness: 7.84e+7   # REF
    ballast_shear_damping: 8.0e+4      # REF
    ballast_stress_angle_deg: 35.0     # REF
    ballast_thickness: 0.35      # REF
    subgrade_K30: 1.9e+8         # REF
    subgrade_damping: 1.0e+5     # REF
    window_sleepers: 80          # chosen: 48 m window moving with the car (convergence test)
    modes_per_sleeper: 1.0       # chosen: highest rail mode 1.4 kHz (convergence test)
    recentre_bays: 1             # chosen: re-centre the window after every sleeper bay
  irregularity:
    type: none                   # smooth rail
  substep: 1.0e-4                # REF (ZHAI's explicit method, dt ~ 1e-4 s)
