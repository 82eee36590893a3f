# Parameters of the example active pantograph node (vehicle_track_sim active_pantograph_node),
# the open pantograph interface's example (docs/pantograph-interface.md):
#   railcat run en50318-2002-300 --graph --pantograph external
#   ros2 run vehicle_track_sim active_pantograph_node --ros-args --params-file this-file
active_pantograph:
  ros__parameters:
    scenario: en50318-2002-300   # its pantograph(s) and time step: the same as the run's
    # overrides: ["simulation.speed_kmh=250"]   # as railcat run --set, the same as the run's
    timeout_s: 5.0               # the coupler silent this long: the node stops
    startup_timeout_s: 120.0     # how long it waits for the coupler to appear
    control: true                # false: the scenario's pantograph as built in
    gain: 0.5                    # N of actuator force per N of (reference - filtered force)
    limit_N: 40.0                # the actuator's bound, +/- [N]
    filter_hz: 20.0              # cut-off of the low-pass on the measured contact force [Hz]
    reference_N: 0.0             # the force aimed at [N]; 0: the static contact force
    actuator_mass: 0             # the mass it pushes: 0 the head, the last the lower frame
    answers: iterate             # iterate | once (once per step, as a rig answers)
