# DM total knee (seed 004 setting): UHMWPE insert on the CoCr femoral component, load mode with
# superior-inferior translation and varus-valgus free, 70/30 medial/lateral split, 1 million cycles.
/**:
  ros__parameters:
    geometry: dm
    grid_per_compartment: 50
    contact_mode: load
    pose_source: fluoroscopy
    load_channel: axial_force
    frames_per_cycle: 101
    cycle_period_s: 0.0          # from the experiment metadata
    mode: progressive
    steps: 10
    step_schedule: log           # a first step of first_step_cycles, then steps equal in log-cycles (docs/wear.md)
    first_step_cycles: 100.0
    cycles: 1000000.0
    damage_threshold_mm: 0.01
