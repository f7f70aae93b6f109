"""VTK XML PolyData: OpenSim-JAM's files and VTK's own encodings read; what we write, VTK's layout.

The VTK files (tests/fixtures/vtk) were written by VTK 9.7.2's vtkXMLPolyDataWriter from the
icosphere below; the JAM file is OpenSim-JAM's own output (tests/fixtures/lenhart2015).
"""
import gzip
from pathlib import Path

import numpy as np
import pytest
import trimesh

from knee_wear_core.errors import InputError
from knee_wear_core.geometry.vtp import PolyData, read_vtp, write_vtp

FIXTURES = Path(__file__).resolve().parent / 'fixtures'
JAM_ARRAYS = ['tri.potential_energy_PF_contact', 'tri.potential_energy', 'tri.pressure_PF_contact', 'tri.pressure',
              'tri.proximity_PF_contact', 'tri.proximity', 'tri.thickness', 'tri.elastic_modulus',
              'tri.poissons_ratio', 'tri.area']


def icosphere():
    mesh = trimesh.creation.icosphere(subdivisions=1)
    count = len(mesh.faces)
    return mesh, {'pressure': (np.arange(count) * 0.5).astype(np.float32), 'wear_depth': np.linspace(0, 1e-6, count)}


@pytest.fixture(scope='module')
def jam(tmp_path_factory):
    path = tmp_path_factory.mktemp('jam') / 'fluoro_contact_patellaMesh_dynamic_ground_ground_0.vtp'
    path.write_bytes(gzip.decompress((FIXTURES / 'lenhart2015' / 'jam_patella_frame0.vtp.gz').read_bytes()))
    return path


def test_reads_jams_file_with_its_per_triangle_arrays(jam):
    mesh = read_vtp(jam)
    assert mesh.points.shape == (3110, 3) and mesh.triangles.shape == (6052, 3)
    assert list(mesh.cell_data) == JAM_ARRAYS
    areas = trimesh.Trimesh(mesh.points, mesh.triangles, process=False).area_faces
    assert np.allclose(mesh.cell_data['tri.area'], areas, rtol=1e-4)  # JAM's areas are the triangles' own
    pressure = mesh.cell_data['tri.pressure_PF_contact']
    assert pressure.dtype == np.float32 and pressure.max() > 1e5 and (pressure > 0).sum() > 100


def test_what_we_write_reads_back_exactly_with_jams_layout(jam, tmp_path):
    mesh = read_vtp(jam)
    out = write_vtp(tmp_path / 'copy.vtp', mesh)
    again = read_vtp(out)
    assert np.array_equal(again.points, mesh.points) and np.array_equal(again.triangles, mesh.triangles)
    assert all(np.array_equal(again.cell_data[k], v) and again.cell_data[k].dtype == v.dtype
               for k, v in mesh.cell_data.items())
    head = out.read_text()[:200]
    assert 'type="PolyData"' in head and 'header_type="UInt32"' in head and 'byte_order="LittleEndian"' in head


@pytest.mark.parametrize('encoding', ['appended_raw_zlib', 'appended_base64', 'inline_zlib_uint64', 'ascii'])
def test_reads_every_encoding_vtk_writes(encoding):
    mesh, cells = icosphere()
    got = read_vtp(FIXTURES / 'vtk' / f'icosphere_{encoding}.vtp')
    assert np.array_equal(got.triangles, mesh.faces)
    exact = encoding != 'ascii'
    for name, values in cells.items():
        assert np.array_equal(got.cell_data[name], values) if exact else np.allclose(got.cell_data[name], values)
    assert np.array_equal(got.points, mesh.vertices) if exact else np.allclose(got.points, mesh.vertices, atol=1e-6)


def test_writes_per_frame_maps_as_cell_data(tmp_path):
    mesh, cells = icosphere()
    maps = {**cells, 'proximity': np.zeros(len(mesh.faces)), 'thickness': np.full(len(mesh.faces), 0.003)}
    out = write_vtp(tmp_path / 'frame_0001.vtp', PolyData(mesh.vertices, mesh.faces, maps))
    assert list(read_vtp(out).cell_data) == list(maps)
    with pytest.raises(InputError, match='cell data pressure: 3 values for 80 triangles'):
        write_vtp(tmp_path / 'bad.vtp', PolyData(mesh.vertices, mesh.faces, {'pressure': np.zeros(3)}))


def test_refuses_what_is_not_triangle_polydata(tmp_path):
    quads = (FIXTURES / 'vtk' / 'icosphere_ascii.vtp').read_text().replace('type="PolyData"', 'type="UnstructuredGrid"')
    (tmp_path / 'grid.vtp').write_text(quads)
    with pytest.raises(InputError, match='grid.vtp: not VTK XML PolyData'):
        read_vtp(tmp_path / 'grid.vtp')
    (tmp_path / 'half.vtp').write_text((FIXTURES / 'vtk' / 'icosphere_ascii.vtp').read_text()[:3000])
    with pytest.raises(InputError, match='half.vtp: not an XML file'):
        read_vtp(tmp_path / 'half.vtp')
    with pytest.raises(InputError, match='missing.vtp: no such file'):
        read_vtp(tmp_path / 'missing.vtp')


def test_per_frame_and_per_step_maps_use_jams_names_in_si(tmp_path):
    from knee_wear_core.geometry.vtp import map_path, write_maps
    mesh, _ = icosphere()
    count = len(mesh.faces)
    maps = {'pressure': np.full(count, 2e6), 'proximity': np.zeros(count), 'thickness': np.full(count, 0.003),
            'wear': np.full(count, 1e-6), 'creep': np.full(count, 2e-6), 'damage': np.full(count, 3e-6)}
    for kind, index in (('frame', 3), ('step', 10)):
        out = write_maps(map_path(tmp_path, 'tibia_cartilage', kind, index), mesh.vertices, mesh.faces, maps)
        assert out.name == f'tibia_cartilage_{kind}_{index:04d}.vtp'
        got = read_vtp(out).cell_data
        assert list(got) == ['tri.pressure', 'tri.proximity', 'tri.thickness', 'tri.wear', 'tri.creep', 'tri.damage']
        assert got['tri.pressure'][0] == 2e6
    with pytest.raises(InputError, match="unknown map wear_dpth"):
        write_maps(tmp_path / 'x.vtp', mesh.vertices, mesh.faces, {'wear_dpth': np.zeros(count)})
