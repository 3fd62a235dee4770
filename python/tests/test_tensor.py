"""TrifocalTensor: eq. (1) from poses, eq. (3) from points, eq. (16) transfer."""

import numpy as np
import pytest

import trifocal_servo as ts


def views(seed=0, n=12):
    rng = np.random.default_rng(seed)
    points = np.column_stack([rng.uniform(-0.3, 0.3, (n, 2)), rng.uniform(0.8, 1.4, n)])
    second = ts.Pose(t=rng.normal(0, 0.1, 3), thetau=rng.normal(0, 0.2, 3))
    third = ts.Pose(t=rng.normal(0, 0.1, 3), thetau=rng.normal(0, 0.2, 3))

    def normalized(pose):
        x = pose.transform(points)
        return x / x[:, 2:]

    return points / points[:, 2:], normalized(second), normalized(third), second, third


@pytest.mark.parametrize("seed", range(5))
def test_estimate_from_exact_points_is_the_tensor_of_the_poses(seed):
    m1, m2, m3, second, third = views(seed)
    exact = ts.TrifocalTensor.from_poses(second, third)
    estimated = ts.TrifocalTensor.estimate(m1, m2, m3)
    assert estimated.distance(exact) < 1e-9
    assert ts.estimate(m1[:, :2], m2[:, :2], m3[:, :2]).distance(exact) < 1e-9
    assert exact.array.shape == (3, 3, 3)
    assert ts.TrifocalTensor(exact.array).distance(exact) == 0.0


@pytest.mark.parametrize("seed", range(5))
def test_transfer_gives_back_the_first_view(seed):
    m1, m2, m3, second, third = views(seed)
    tensor = ts.TrifocalTensor.from_poses(second, third)
    np.testing.assert_allclose(tensor.transfer(m2, m3), m1, atol=1e-9)


def test_eq_1_against_numpy():
    # T(i) = a_i b_4ᵀ − a_4 b_iᵀ with the cameras [I | 0], [A | a_4], [B | b_4]
    _, _, _, second, third = views(7)
    A, a4, B, b4 = second.R, second.t, third.R, third.t
    expected = np.stack([np.outer(A[:, i], b4) - np.outer(a4, B[:, i]) for i in range(3)])
    tensor = ts.TrifocalTensor.from_poses(second, third).array
    np.testing.assert_allclose(tensor, expected, atol=1e-15)


def test_bad_input():
    m1, m2, m3, *_ = views()
    with pytest.raises(ValueError):
        ts.TrifocalTensor.estimate(m1[:5], m2[:5], m3[:5])
    with pytest.raises(ValueError, match="m2 has 12 points and m3 11"):
        ts.TrifocalTensor.from_poses(ts.Pose(), ts.Pose()).transfer(m2, m3[:11])
    with pytest.raises(ValueError, match="shape"):
        ts.TrifocalTensor(np.zeros((3, 3)))
