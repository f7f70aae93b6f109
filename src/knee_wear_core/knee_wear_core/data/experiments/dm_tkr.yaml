# Seed 004's setting on the DM total knee (data/dm_tka/NOTICE.md): the UHMWPE tibial insert
# (E 463 MPa, v 0.46, uniform 5 mm, k 2.2e-7 mm^3/(N m), creep) against the rigid CoCr femoral
# component; load mode with superior-inferior translation and varus-valgus free, 70/30 split.
schema_version: 1
name: dm_tkr
cycles_represented: 1000000
surfaces:
  tibial_insert:
    mesh: ../dm_tka/tibial_insert_contact.stl
    units: m
    body: tibial_insert
    compartments: {medial_direction: -z}     # right knee: medial towards -z
    layer:
      modulus_mpa: 463.0
      poisson: 0.46
      law: linear
      thickness: {uniform_mm: 5.0}
    elements: grid              # N x N per compartment, N = the pipeline's grid_per_compartment
    wear: {wear_factor: 2.2e-7}
    creep: true
  femoral_component:
    mesh: ../dm_tka/femoral_component_contact.stl
    units: m
    body: femoral_component
    compartments: {medial_direction: -z}
pairs:
  tibiofemoral:
    casting: tibial_insert
    target: femoral_component                # rigid: it has no layer
    pose:
      topic: /knee_sim/fluoroscopy           # femoral component in the insert frame
      gives: target_in_casting
      # knee simulators: Grood & Suntay from the actuator channels; the femoral origin sits
      # about 42 mm above the insert's (fluoroscopy ytrans 41.5-42.2 mm)
      actuators: {si_translation: 0.042}
contact:
  mode: load
  free: [si, vv]
  load_channel: axial_force
  medial_fraction: 0.7
