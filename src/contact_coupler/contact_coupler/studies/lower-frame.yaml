name: lower-frame
title: Pantograph lower-frame damping C3 and stiffness K3
figures_of_seed: Figs 25-26
description: >-
  The DSA380's lowest stage, which joins the lower frame to the roof: damping C3 and
  stiffness K3 swept one at a time from the scenario's C3 = 70 N s/m, K3 = 0.1 N/m, at
  300 km/h on class-1 random track (seeds 1-3): histories and the standard deviation of the
  contact force.
shortening: >-
  Every run ends at x = 300 m instead of 480 m; see the wave-depth study for the check
  (sigma -0.00006 % on seed-300-harmonic) and why the start is not moved.
sweeps:
  c3:
    name: lower-frame-c3
    base: seed-300-class1
  # Shortened stretch: every run ends at x = 300 m, 12 m past the evaluation window (spans 5-6,
  # 192-288 m), instead of 480 m. The run is causal, so the window sees the same history; only
  # the zero-phase 20 Hz filter sees a shorter tail. Check (seed-300-harmonic, 10 mm / 15 m,
  # 300 km/h): sigma 28.131555 N over 0-480 m, 28.131539 N over 0-300 m (-0.00006 %).
  # Starting later was rejected: a start at 96 m gave sigma 31.919 N (+13.5 %), because the
  # lightly damped line still carries the waves of the run-in when the window begins.
    set: {simulation.end_position: 300.0}
    grid:
      pantograph.dampings[2]: [0.0, 70.0, 140.0, 280.0]
      vehicle_track.irregularity.seed: [1, 2, 3]
  k3:
    name: lower-frame-k3
    base: seed-300-class1
  # Shortened stretch: every run ends at x = 300 m, 12 m past the evaluation window (spans 5-6,
  # 192-288 m), instead of 480 m. The run is causal, so the window sees the same history; only
  # the zero-phase 20 Hz filter sees a shorter tail. Check (seed-300-harmonic, 10 mm / 15 m,
  # 300 km/h): sigma 28.131555 N over 0-480 m, 28.131539 N over 0-300 m (-0.00006 %).
  # Starting later was rejected: a start at 96 m gave sigma 31.919 N (+13.5 %), because the
  # lightly damped line still carries the waves of the run-in when the window begins.
    set: {simulation.end_position: 300.0}
    grid:
      pantograph.stiffnesses[2]: [0.1, 1000.0, 3000.0, 10000.0]
      vehicle_track.irregularity.seed: [1, 2, 3]
