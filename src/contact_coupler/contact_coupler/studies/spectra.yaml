name: spectra
title: Spectra of car-body displacement and pan-head uplift
figures_of_seed: Figs 14-15
description: >-
  Harmonic irregularity of 10 mm depth and 15 m wavelength at 300 km/h against smooth track:
  car-body displacement and pan-head uplift, and their spectra over spatial frequency.
shortening: >-
  None: the whole 480 m line, for the finest spectral resolution (two runs only).
sweeps:
  spectra:
    name: spectra
    base: seed-300-harmonic
    set: {vehicle_track.irregularity.wavelength: 15.0}
    zip:
      vehicle_track.irregularity.depth: [0.0, 0.010]
