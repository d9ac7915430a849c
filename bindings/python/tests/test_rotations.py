"""Rotation conversions of quaternion arrays (scalar first, w, x, y, z), checked by round
trips and against pytransform3d (when installed: the bench venv has it)."""

import numpy as np
import pytest

import dmpkit


def random_quaternions(n, seed=3):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def upper(q):
    """q in the hemisphere w >= 0."""
    return q * np.where(q[..., :1] < 0, -1.0, 1.0)


def test_matrix_round_trip_and_hemisphere():
    Q = random_quaternions(2000)
    R = dmpkit.matrices_from_quaternions(Q)
    assert R.shape == (2000, 3, 3)
    # rotations: orthonormal, det 1 (to rounding)
    assert np.abs(R @ np.transpose(R, (0, 2, 1)) - np.eye(3)).max() < 1e-14
    assert np.abs(np.linalg.det(R) - 1).max() < 1e-14
    Q2 = dmpkit.quaternions_from_matrices(R)
    assert Q2.shape == (2000, 4)
    assert np.all(Q2[:, 0] >= 0)  # the documented hemisphere
    assert np.abs(Q2 - upper(Q)).max() < 1e-14
    # either sign and any norm give the same matrix
    np.testing.assert_allclose(dmpkit.matrices_from_quaternions(-3.0 * Q), R, atol=1e-15)


def test_rotation_vector_round_trip_and_hemisphere():
    Q = random_quaternions(2000, seed=4)
    V = dmpkit.rotation_vectors_from_quaternions(Q)
    assert V.shape == (2000, 3)
    assert np.linalg.norm(V, axis=1).max() <= np.pi  # the angle in [0, pi]
    np.testing.assert_array_equal(dmpkit.rotation_vectors_from_quaternions(-Q), V)
    assert np.abs(dmpkit.quaternions_from_rotation_vectors(V) - upper(Q)).max() < 1e-14
    # a rotation vector past half a turn: exp(V/2), w < 0, the same rotation as the short
    # way round
    v = np.array([0.0, 0.0, 1.5 * np.pi])
    q = dmpkit.quaternions_from_rotation_vectors(v)
    assert q[0] < 0
    np.testing.assert_allclose(dmpkit.rotation_vectors_from_quaternions(q), [0, 0, -0.5 * np.pi], atol=1e-15)
    # a continuous path of rotation vectors gives a continuous path of quaternions
    path = np.linspace(0, 3 * np.pi, 301)[:, None] * np.array([0.0, 1.0, 0.0])
    Qp = dmpkit.quaternions_from_rotation_vectors(path)
    assert np.abs(np.diff(Qp, axis=0)).max() < 0.02


def test_axis_angle_round_trip():
    Q = random_quaternions(1000, seed=5)
    axis, angle = dmpkit.axis_angle_from_quaternions(Q)
    assert axis.shape == (1000, 3) and angle.shape == (1000,)
    assert np.abs(np.linalg.norm(axis, axis=1) - 1).max() < 1e-15
    assert angle.min() >= 0 and angle.max() <= np.pi
    assert np.abs(dmpkit.quaternions_from_axis_angle(axis, angle) - upper(Q)).max() < 1e-14
    # the axis is normalised; one angle for all rows broadcasts
    q = dmpkit.quaternions_from_axis_angle([[0, 0, 2.0], [0, 5.0, 0]], np.pi / 2)
    np.testing.assert_allclose(q, [[np.sqrt(0.5), 0, 0, np.sqrt(0.5)], [np.sqrt(0.5), 0, np.sqrt(0.5), 0]], atol=1e-16)
    # no rotation: angle 0 about (1, 0, 0)
    axis, angle = dmpkit.axis_angle_from_quaternions([1.0, 0.0, 0.0, 0.0])
    assert angle == 0.0 and axis.tolist() == [1.0, 0.0, 0.0]


def test_agreement_with_pytransform3d():
    pr = pytest.importorskip("pytransform3d.rotations")
    Q = random_quaternions(300, seed=6)
    R = dmpkit.matrices_from_quaternions(Q)
    V = dmpkit.rotation_vectors_from_quaternions(Q)
    axis, angle = dmpkit.axis_angle_from_quaternions(Q)
    worst = 0.0
    for k, q in enumerate(Q):
        worst = max(worst, np.abs(R[k] - pr.matrix_from_quaternion(q)).max())
        # the quaternion of a matrix is defined up to sign: compare in w >= 0
        worst = max(worst, np.abs(dmpkit.quaternions_from_matrices(R[k]) - upper(pr.quaternion_from_matrix(R[k]))).max())
        worst = max(worst, np.abs(V[k] - pr.compact_axis_angle_from_quaternion(q)).max())
        worst = max(worst, np.abs(dmpkit.quaternions_from_rotation_vectors(V[k]) - upper(pr.quaternion_from_compact_axis_angle(V[k]))).max())
        a = pr.axis_angle_from_quaternion(q)
        worst = max(worst, np.abs(axis[k] - a[:3]).max(), abs(angle[k] - a[3]))
        worst = max(worst, np.abs(dmpkit.quaternions_from_axis_angle(axis[k], angle[k]) - upper(pr.quaternion_from_axis_angle(a))).max())
    assert worst < 1e-12


def test_shapes():
    Q = random_quaternions(10).reshape(2, 5, 4)
    R = dmpkit.matrices_from_quaternions(Q)
    assert R.shape == (2, 5, 3, 3)
    assert dmpkit.quaternions_from_matrices(R).shape == (2, 5, 4)
    assert dmpkit.rotation_vectors_from_quaternions(Q).shape == (2, 5, 3)
    axis, angle = dmpkit.axis_angle_from_quaternions(Q)
    assert axis.shape == (2, 5, 3) and angle.shape == (2, 5)
    assert dmpkit.quaternions_from_axis_angle(axis, angle).shape == (2, 5, 4)
    # one row without a leading dimension
    assert dmpkit.quaternions_from_matrices(np.eye(3)).tolist() == [1.0, 0.0, 0.0, 0.0]
    assert dmpkit.matrices_from_quaternions([1, 0, 0, 0]).tolist() == np.eye(3).tolist()
    assert dmpkit.quaternions_from_rotation_vectors([0, 0, 0]).tolist() == [1.0, 0.0, 0.0, 0.0]
    # no rows
    assert dmpkit.quaternions_from_matrices(np.zeros((0, 3, 3))).shape == (0, 4)
    # lists and other dtypes
    assert dmpkit.matrices_from_quaternions(np.array([[1, 0, 0, 0]], dtype=np.int32)).shape == (1, 3, 3)


def test_errors():
    with pytest.raises(ValueError, match=r"R must have shape \(3, 3\) or \(\.\.\., 3, 3\) \(rotation matrices\), got shape \(3, 4\)"):
        dmpkit.quaternions_from_matrices(np.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"Q must have shape \(4,\) or \(\.\.\., 4\)"):
        dmpkit.matrices_from_quaternions([1, 0, 0])
    with pytest.raises(ValueError, match=r"V must have shape \(3,\) or \(\.\.\., 3\)"):
        dmpkit.quaternions_from_rotation_vectors(5.0)
    R = dmpkit.matrices_from_quaternions(random_quaternions(3))
    # off by more than the tolerance 1e-6: refused, naming the row and the tolerance
    bad = R.copy()
    bad[1] *= 1.00001
    with pytest.raises(ValueError, match=r"R\[1\] is not a rotation matrix .*within 1e-6"):
        dmpkit.quaternions_from_matrices(bad)
    bad = R.copy()
    bad[2] = -bad[2]  # a reflection, det -1
    with pytest.raises(ValueError, match=r"R\[2\] is not a rotation matrix \(.*det = -1"):
        dmpkit.quaternions_from_matrices(bad)
    # within the tolerance: accepted, and the quaternion is unit
    near = R.copy()
    near[0, 0, 1] += 2e-7
    q = dmpkit.quaternions_from_matrices(near)
    assert np.abs(np.linalg.norm(q, axis=1) - 1).max() < 1e-15
    bad = R.copy()
    bad[0, 1, 2] = np.nan
    with pytest.raises(ValueError, match=r"R\[0, 1, 2\] is NaN"):
        dmpkit.quaternions_from_matrices(bad)
    Q = random_quaternions(6).reshape(2, 3, 4)
    Q[1, 2] = 0.0
    for f in (dmpkit.matrices_from_quaternions, dmpkit.rotation_vectors_from_quaternions, dmpkit.axis_angle_from_quaternions):
        with pytest.raises(ValueError, match=r"Q\[1, 2\] has norm 0e0: a quaternion must be nonzero"):
            f(Q)
    with pytest.raises(ValueError, match=r"V\[0, 0\] is inf"):
        dmpkit.quaternions_from_rotation_vectors([[np.inf, 0, 0]])
    with pytest.raises(ValueError, match=r"axis\[1\] has norm 0e0: a rotation axis must be nonzero"):
        dmpkit.quaternions_from_axis_angle([[1, 0, 0], [0, 0, 0]], 0.3)
    with pytest.raises(ValueError, match=r"angle\[0\] is NaN"):
        dmpkit.quaternions_from_axis_angle([1, 0, 0], [np.nan])
    with pytest.raises(ValueError, match=r"angle must be a scalar or have shape \(2,\)"):
        dmpkit.quaternions_from_axis_angle([[1, 0, 0], [0, 1, 0]], [0.1, 0.2, 0.3])
    with pytest.raises(TypeError):
        dmpkit.quaternions_from_matrices("eye")


def test_a_pose_demonstration_from_rotation_matrices():
    # rotation matrices of a turn about z with a position: a CartesianDMP learns the pose
    T = np.linspace(0.0, 1.0, 201)
    s = T**3 * (10 - 15 * T + 6 * T**2)
    V = np.stack([0.2 * s, 0 * s, 1.2 * s], axis=1)
    R = dmpkit.matrices_from_quaternions(dmpkit.quaternions_from_rotation_vectors(V))
    Y = np.concatenate([np.stack([s, 0.5 * s, 0 * s], axis=1), dmpkit.quaternions_from_matrices(R)], axis=1)
    d = dmpkit.CartesianDMP(n_basis=30, dt=0.005)
    d.imitate(T, Y)
    _, Y2 = d.open_loop()
    # the reproduced orientation, back as rotation vectors, follows the demonstration:
    # measured 2.8e-4 rad worst at 30 kernels; 1e-3 leaves a factor of about 3
    V2 = dmpkit.rotation_vectors_from_quaternions(Y2[:, 3:])
    assert np.abs(V2 - V).max() < 1e-3


def test_one_axis_many_angles():
    angles = np.linspace(-4.0, 4.0, 9)
    q = dmpkit.quaternions_from_axis_angle([0.0, 0.0, 2.0], angles)
    assert q.shape == (9, 4)
    np.testing.assert_allclose(q, np.stack([np.cos(angles / 2), 0 * angles, 0 * angles, np.sin(angles / 2)], axis=1), atol=1e-16)


def test_huge_quaternion_norms_are_normalised():
    q = random_quaternions(5, seed=9)
    np.testing.assert_allclose(dmpkit.matrices_from_quaternions(1e300 * q), dmpkit.matrices_from_quaternions(q), atol=1e-15)
    np.testing.assert_allclose(dmpkit.rotation_vectors_from_quaternions(1e300 * q), dmpkit.rotation_vectors_from_quaternions(q), atol=1e-15)
