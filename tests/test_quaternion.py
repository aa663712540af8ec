"""deformbench.quaternion: the log map and the conjugate against the exponential and the matrices."""

from __future__ import annotations

import math

import numpy as np

from deformbench import quaternion, shape


def test_the_rotation_vector_inverts_from_rotation_vector_at_every_angle(rng):
    axis = rng.normal(size=(2000, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = np.concatenate([rng.uniform(0.0, math.pi, 1991), [0.0, 1e-12, 1e-9, 1e-8, 2e-8, math.pi - 1e-9,
                                                               1e-5, 0.5, 3.0]])
    r = axis * angle[:, None]
    q = quaternion.from_rotation_vector(r)
    np.testing.assert_allclose(quaternion.to_rotation_vector(q), r, rtol=0, atol=1e-12)
    np.testing.assert_allclose(quaternion.to_rotation_vector(-q), r, rtol=0, atol=1e-12)  # -q: the same rotation
    np.testing.assert_allclose(quaternion.to_rotation_vector(3.0 * q), r, rtol=0, atol=1e-12)  # normalised first
    half_turn = quaternion.to_rotation_vector(quaternion.from_rotation_vector(math.pi * axis))  # r and -r: one turn
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", half_turn, axis)), math.pi, rtol=1e-12)


def test_the_rotation_vector_is_shape_rotation_vector_of_the_matrix(rng):
    q = rng.normal(size=(200, 4))
    for qi, ri in zip(q, quaternion.to_rotation_vector(q)):
        np.testing.assert_allclose(ri, shape.rotation_vector(quaternion.to_matrix(qi)), atol=1e-9)


def test_the_conjugate_of_a_unit_quaternion_is_its_inverse(rng):
    q = rng.normal(size=(100, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    np.testing.assert_allclose(quaternion.multiply(q, quaternion.conjugate(q)), np.tile(quaternion.IDENTITY, (100, 1)),
                               atol=1e-15)
    np.testing.assert_allclose(quaternion.to_matrix(quaternion.conjugate(q)),
                               np.transpose(quaternion.to_matrix(q), (0, 2, 1)), atol=1e-15)
