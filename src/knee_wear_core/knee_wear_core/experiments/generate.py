"""The parametric patellofemoral design written as an experiment: its meshes and the file naming them.

The design stays a generator (designs.PatellofemoralDesign); what the pipeline reads is the
files it writes, like any lab's own. The shipped copy (data/experiments/patellofemoral/) is
this function's output for the default design (a test regenerates it and compares bytes).
"""
from pathlib import Path

from ..geometry.mesh_files import write_ply
from .designs import PatellofemoralDesign, _data_path, pf_patella, pf_trochlea

PF_EXPERIMENT = """\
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
    compartments: {{medial_direction: -z}}
    layer:
      modulus_mpa: 1.5
      poisson: 0.45
      law: linear
      thickness: {{bone: patella_bone.ply, method: closest}}
    elements: grid
    wear: {{wear_factor: 2.5e-5}}
  trochlea:
    mesh: trochlea.ply
    units: mm
    body: femoral_component
    compartments: {{medial_direction: -z}}
    layer:
      modulus_mpa: 1.5
      poisson: 0.45
      law: linear
      thickness: {{bone: trochlea_bone.ply, method: closest}}
    elements: grid
    wear: {{wear_factor: 2.5e-5}}
pairs:
  patellofemoral:
    casting: patella
    target: trochlea
    pose:
      topic: /knee_sim/fluoroscopy/patella
      gives: casting_in_target    # the stream is the patella in the femur frame
      actuators: {{}}
contact:
  mode: load
  free: [si]
  load_channel: axial_force
"""


def write_pf_experiment(out_dir, design: PatellofemoralDesign = PatellofemoralDesign()) -> Path:
    """out_dir/patellofemoral.yaml and its four meshes (cartilage and bone of patella and trochlea)."""
    out = Path(out_dir)
    for surface in (pf_patella(design), pf_trochlea(design)):
        write_ply(out / f'{surface.name}.ply', surface.mesh)
        write_ply(out / f'{surface.name}_bone.ply', surface.bone)
    path = out / 'patellofemoral.yaml'
    path.write_text(PF_EXPERIMENT.format())
    return path


def shipped_experiment(name: str) -> Path:
    """data/experiments/: dm_tkr.yaml, patellofemoral/patellofemoral.yaml; the natural knee beside
    its data: data/lenhart2015/lenhart2015_natural_knee.yaml."""
    from ..errors import require
    files = {'dm': ('experiments', 'dm_tkr.yaml'), 'patellofemoral': ('experiments', 'patellofemoral',
             'patellofemoral.yaml'), 'lenhart2015': ('lenhart2015', 'lenhart2015_natural_knee.yaml')}
    require(name in files, f'no shipped experiment {name!r}; choose one of {", ".join(files)}')
    path = _data_path(*files[name])
    require(path.is_file(), f'shipped experiment {path} is missing from the installation')
    return path
