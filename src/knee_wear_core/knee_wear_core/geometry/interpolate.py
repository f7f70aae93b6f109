"""Values carried by elements, read at other points: inverse-distance weights of the nearest few.

Seed 000 reads the opposite layer's h and delta "interpolated from the elements closest to the
element being analysed"; the worn mesh needs the damage at mesh vertices. Both use the same
weights, computed once per geometry: w_j = 1 / r_j^2 over the `neighbours` nearest element
centres, normalised (a point on an element centre takes that element's value).
"""
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

NEIGHBOURS = 4


@dataclass(frozen=True)
class Interpolation:
    index: np.ndarray     # (m, k) nearest elements of each point
    weight: np.ndarray    # (m, k) normalised inverse-distance weights

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """Element values (n,) at the points (m,)."""
        return np.einsum('mk,mk->m', self.weight, np.asarray(values, float)[self.index])


def inverse_distance(points_mm: np.ndarray, element_centres_mm: np.ndarray,
                     neighbours: int = NEIGHBOURS) -> Interpolation:
    k = min(neighbours, len(element_centres_mm))
    distance, index = cKDTree(element_centres_mm).query(points_mm, k=k)
    distance, index = distance.reshape(len(points_mm), k), index.reshape(len(points_mm), k)
    weight = 1.0 / np.maximum(distance, 1e-9) ** 2
    return Interpolation(index, weight / weight.sum(axis=1, keepdims=True))
