# Parameters of the railcat node graph (ros2 run ... --ros-args --params-file this-file, or
# ros2 launch ros_ws/launch/railcat_launch.py). Runtime settings only: the physics is in the
# scenario file. `railcat run SCENARIO --graph` writes a file like this one for each run.
/**:
  ros__parameters:
    scenario: seed-300           # a built-in scenario name (railcat scenarios) or a YAML path
    # overrides: ["simulation.speed_kmh=280"]   # KEY=VALUE, as railcat run --set
    run_token: ""                # empty: the coupler accepts any partner on this domain
    timeout_s: 5.0               # a node silent this long is taken as lost; the run stops
    startup_timeout_s: 120.0     # first start compiles the cable kernel (tens of seconds)
coupler:
  ros__parameters:
    out: recordings/graph        # output directory (stats.json, timeseries.csv, ...)
    quiet: false                 # no progress display
    # run_args: ["--record"]     # further railcat run options for the recording and viewer
