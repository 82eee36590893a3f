name: slab
title: Ballasted against ballastless (slab) track
figures_of_seed: Figs 21-24
description: >-
  Class-1 random irregularity of the seed's Table 4 as printed (coefficients seed-table4,
  profile sigma 16.9 mm), seeds 1-3, on the seed's ballasted track and on a ballastless
  slab track (rail pad as the elasticity), at 300 and 350 km/h: histories and the standard
  deviation of the contact force.
shortening: >-
  Every run ends at x = 300 m instead of 480 m; see the wave-depth study for the check
  (sigma -0.00006 % on seed-300-harmonic) and why the start is not moved.
sweeps:
  slab:
    name: slab
    base: seed-300-class1
  # Shortened stretch: every run ends at x = 300 m, 12 m past the evaluation window (spans 5-6,
  # 192-288 m), instead of 480 m. The run is causal, so the window sees the same history; only
  # the zero-phase 20 Hz filter sees a shorter tail. Check (seed-300-harmonic, 10 mm / 15 m,
  # 300 km/h): sigma 28.131555 N over 0-480 m, 28.131539 N over 0-300 m (-0.00006 %).
  # Starting later was rejected: a start at 96 m gave sigma 31.919 N (+13.5 %), because the
  # lightly damped line still carries the waves of the run-in when the window begins.
    set: {simulation.end_position: 300.0}
    grid:
      scenario: [seed-300-class1, seed-300-slab]
      simulation.speed_kmh: [300.0, 350.0]
      vehicle_track.irregularity.seed: [1, 2, 3]
