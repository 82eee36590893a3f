name: wavelength
title: Wavelength of a harmonic rail irregularity
figures_of_seed: Figs 10-13
description: >-
  Harmonic rail irregularity of 10 mm depth, wavelengths 10-100 m, at 300 and 350 km/h:
  contact force histories and the standard deviation of the contact force against wavelength.
shortening: >-
  Every run ends at x = 300 m instead of 480 m; see the wave-depth study for the check
  (sigma -0.00006 % on seed-300-harmonic) and why the start is not moved.
sweeps:
  wavelength:
    name: wavelength
    base: seed-300-harmonic
  # Shortened stretch: every run ends at x = 300 m, 12 m past the evaluation window (spans 5-6,
  # 192-288 m), instead of 480 m. The run is causal, so the window sees the same history; only
  # the zero-phase 20 Hz filter sees a shorter tail. Check (seed-300-harmonic, 10 mm / 15 m,
  # 300 km/h): sigma 28.131555 N over 0-480 m, 28.131539 N over 0-300 m (-0.00006 %).
  # Starting later was rejected: a start at 96 m gave sigma 31.919 N (+13.5 %), because the
  # lightly damped line still carries the waves of the run-in when the window begins.
    set: {simulation.end_position: 300.0, vehicle_track.irregularity.depth: 0.010}
    grid:
      simulation.speed_kmh: [300.0, 350.0]
      vehicle_track.irregularity.wavelength: [10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 100.0]
