"""Shortcuts the contact kernels take for speed give the long way's numbers, bit for bit: row
gathers and scatters (geometry.transforms.put_rows, np.take, np.compress) those of numpy's fancy
indexing, damaged elements the geometry's cached arrays."""
import numpy as np
import pytest

from knee_wear_core.geometry.transforms import put_rows


@pytest.mark.parametrize('columns', [1, 3, 10])
def test_put_rows_writes_what_fancy_assignment_writes(columns):
    rng = np.random.default_rng(columns)
    rows = rng.choice(5_000, size=800, replace=False)
    values = rng.normal(size=(columns, 800)).T   # not contiguous: put_rows copies it first
    want = rng.normal(size=(5_000, columns))
    got = want.copy()
    want[rows] = values
    put_rows(got, rows, values)
    assert np.array_equal(want.view(np.uint64), got.view(np.uint64))


def test_put_rows_casts_and_refuses_as_assignment_does():
    out = np.zeros((4, 3))
    put_rows(out, np.array([2]), np.array([[1, 2, 3]], np.int64))
    assert out[2].tolist() == [1.0, 2.0, 3.0] and out[[0, 1, 3]].sum() == 0
    with pytest.raises(IndexError):
        put_rows(out, np.array([4]), np.ones((1, 3)))


def test_take_and_compress_of_rows_are_fancy_indexing_s_rows():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(3, 2_000)).T
    rows, mask = rng.integers(0, 2_000, 300), rng.random(2_000) > 0.7
    assert np.array_equal(np.take(a, rows, axis=0), a[rows])
    assert np.array_equal(np.compress(mask, a, axis=0), a[mask])


def test_damaged_elements_keep_the_geometry_s_cached_arrays_and_their_numbers():
    """with_damage shares the arrays made from the geometry alone (GEOMETRY_CACHES); the damage's
    own (damage_mm) is made again, and every cached array equals one made afresh."""
    from dataclasses import replace

    from knee_wear_core.contact.elements import GEOMETRY_CACHES, triangle_elements
    from shapes import flat_layer
    elements = triangle_elements(flat_layer(10.0, 1.0), 6.0)
    elements.compartment[::2] = 1
    before = {name: getattr(elements, name) for name in (*GEOMETRY_CACHES, 'damage_mm')}
    damaged = elements.with_damage(np.full(len(elements), 0.1), np.full(len(elements), 0.05))
    fresh = replace(elements, wear_depth_mm=damaged.wear_depth_mm, creep_mm=damaged.creep_mm)
    for name in GEOMETRY_CACHES:
        assert getattr(damaged, name) is before[name]
    assert np.array_equal(damaged.resultant_weights, fresh.resultant_weights)
    assert np.array_equal(damaged.moment_arms, fresh.moment_arms)
    assert damaged.compartment_masks.keys() == fresh.compartment_masks.keys()
    assert all(np.array_equal(damaged.compartment_masks[k], fresh.compartment_masks[k]) for k in fresh.compartment_masks)
    assert np.allclose(damaged.damage_mm, 0.15) and np.all(before['damage_mm'] == 0)
