# DM total knee on a displacement-controlled knee simulator: the pose comes from the actuator
# channels (Grood & Suntay joint coordinates), the axial force channel is the applied load.
/**:
  ros__parameters:
    geometry: dm
    grid_per_compartment: 50
    contact_mode: load
    pose_source: actuators
    load_channel: axial_force
    frames_per_cycle: 101
    mode: progressive
    steps: 10
    step_schedule: log           # a first step of first_step_cycles, then steps equal in log-cycles (docs/wear.md)
    first_step_cycles: 100.0
    cycles: 1000000.0
