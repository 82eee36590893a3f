name: wave-depth
title: Wave depth of a harmonic rail irregularity
figures_of_seed: Figs 6-9
description: >-
  Harmonic rail irregularity (seed Eq. 20) of depth 0-12 mm and wavelength 15 m and 60 m at
  300 and 350 km/h: contact force, pan-head uplift and contact-wire deflection at the contact
  point, and the standard deviation and statistical minimum of the contact force against depth.
shortening: >-
  Every run ends at x = 300 m instead of 480 m (12 m past the evaluation window, spans 5-6 =
  192-288 m). Check on seed-300-harmonic (10 mm / 15 m, 300 km/h): sigma 28.131555 N over
  0-480 m against 28.131539 N over 0-300 m (-0.00006 %); the run is causal, only the
  zero-phase 20 Hz filter sees a shorter tail. A later start was rejected: starting at 96 m
  gave sigma 31.919 N (+13.5 %), the lightly damped line still carrying the run-in's waves.
sweeps:
  depth:
    name: wave-depth
    base: seed-300-harmonic
  # Shortened stretch: every run ends at x = 300 m, 12 m past the evaluation window (spans 5-6,
  # 192-288 m), instead of 480 m. The run is causal, so the window sees the same history; only
  # the zero-phase 20 Hz filter sees a shorter tail. Check (seed-300-harmonic, 10 mm / 15 m,
  # 300 km/h): sigma 28.131555 N over 0-480 m, 28.131539 N over 0-300 m (-0.00006 %).
  # Starting later was rejected: a start at 96 m gave sigma 31.919 N (+13.5 %), because the
  # lightly damped line still carries the waves of the run-in when the window begins.
    set: {simulation.end_position: 300.0}
    grid:
      simulation.speed_kmh: [300.0, 350.0]
      vehicle_track.irregularity.wavelength: [15.0, 60.0]
      vehicle_track.irregularity.depth: [0.0, 0.002, 0.004, 0.006, 0.008, 0.010, 0.012]
