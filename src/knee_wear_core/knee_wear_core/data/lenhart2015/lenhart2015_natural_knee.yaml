# The lenhart2015 natural right knee (Lenhart et al. 2015 model, Smith et al. 2018 contact; NOTICE.md):
# the cartilage meshes OpenSim-JAM used, in their body frames, JAM's per-triangle thickness, and the
# model file's contact forces TF_contact (tibia casts onto femur) and PF_contact (patella casts onto
# femur): E 5 MPa and v 0.45 on both layers, lumped two-layer linear elastic foundation (h = h1 + h2),
# one element per triangle, proximity as JAM finds it (from each triangle's centre along -normal, the
# nearest crossing of the other mesh, deeper than 0 and less than 10 mm). Every cartilage surface wears with seed 000's k 2.5e-5 mm^3/(N m).
# Kinematic: knee_r and pf_r of the measured gait (bags/lenhart2015_natural_gait) prescribe both pairs.
# Compartments: OpenSim's body frames have x anterior, y superior, z to the subject's right (hip_r
# sits at z = +0.077 m of the pelvis), so in this right knee's tibia_proximal_r medial is -z; the
# plateaus lie either side of z = 0 (no cartilage triangle centre for -1.6 < z < 2.8 mm), the
# longer one (39.6 mm antero-posterior against 32.9 mm) at z < 0, as the medial plateau is.
schema_version: 1
name: lenhart2015_natural_knee
cycles_represented: 10000   # ~1 week of walking: 50,000 (or seed 000's 375,000) wear the patellar cartilage through
cycle_period_s: 1.24
surfaces:
  tibia:
    mesh: tibia_cartilage.stl
    units: m
    body: tibia_proximal_r
    compartments: {medial_direction: -z}
    layer:
      modulus_mpa: 5.0
      poisson: 0.45
      law: linear
      thickness: {file: tibia_cartilage_thickness_m.txt, units: m}
    elements: triangles
    wear: {wear_factor: 2.5e-5}
  femur:
    mesh: femur_cartilage.stl
    units: m
    body: femur_distal_r
    layer:
      modulus_mpa: 5.0
      poisson: 0.45
      law: linear
      thickness: {file: femur_cartilage_thickness_m.txt, units: m}
    elements: triangles
    wear: {wear_factor: 2.5e-5}
  patella:
    mesh: patella_cartilage.stl
    units: m
    body: patella_r
    layer:
      modulus_mpa: 5.0
      poisson: 0.45
      law: linear
      thickness: {file: patella_cartilage_thickness_m.txt, units: m}
    elements: triangles
    wear: {wear_factor: 2.5e-5}
pairs:
  tibiofemoral:               # JAM's TF_contact
    casting: tibia
    target: femur
    target_layer: deformable
    proximity: {method: nearest, max_mm: 10.0}   # JAM's: min_proximity 0, max_proximity 0.01 m
    pose:
      topic: /knee_sim/fluoroscopy          # femur_distal_r in tibia_proximal_r (knee_r)
      gives: target_in_casting
  patellofemoral:             # JAM's PF_contact
    casting: patella
    target: femur
    target_layer: deformable
    proximity: {method: nearest, max_mm: 10.0}
    pose:
      topic: /knee_sim/fluoroscopy/patella  # patella_r in femur_distal_r (pf_r)
      gives: casting_in_target
contact:
  mode: kinematic
