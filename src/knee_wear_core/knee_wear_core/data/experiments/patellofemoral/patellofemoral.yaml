# Seed 000's patellofemoral cartilage wear test on the parametric design (experiments.designs):
# patella (casting, floats along its normal under the axial force) on the trochlea, both layers
# deformable and wearing with k 2.5e-5 mm^3/(N m); E 1.5 MPa (seed 000), v 0.45 (OpenSim-JAM).
# Meshes written by `knee-sim experiment make-pf` (millimetres, float64 PLY).
schema_version: 1
name: patellofemoral
cycles_represented: 375000
surfaces:
  patella:
    mesh: patella.ply
    units: mm
    body: patella
    compartments: {medial_direction: -z}
    layer:
      modulus_mpa: 1.5
      poisson: 0.45
      law: linear
      thickness: {bone: patella_bone.ply, method: closest}
    elements: grid
    wear: {wear_factor: 2.5e-5}
  trochlea:
    mesh: trochlea.ply
    units: mm
    body: femoral_component
    compartments: {medial_direction: -z}
    layer:
      modulus_mpa: 1.5
      poisson: 0.45
      law: linear
      thickness: {bone: trochlea_bone.ply, method: closest}
    elements: grid
    wear: {wear_factor: 2.5e-5}
pairs:
  patellofemoral:
    casting: patella
    target: trochlea
    pose:
      topic: /knee_sim/fluoroscopy/patella
      gives: casting_in_target    # the stream is the patella in the femur frame
      actuators: {}
contact:
  mode: load
  free: [si]
  load_channel: axial_force
