"""BlobTracker and CornerTracker on numpy images."""

import numpy as np
import pytest

import trifocal_servo as ts

CENTRES = np.array([[100.0, 80.0], [220.0, 90.0], [160.0, 170.0], [60.0, 200.0]])


def dots(centres, shape=(240, 320), radius=6.0):
    """White image with black discs."""
    v, u = np.mgrid[0 : shape[0], 0 : shape[1]]
    image = np.full(shape, 230, dtype=np.uint8)
    for cu, cv in centres:
        image[(u - cu) ** 2 + (v - cv) ** 2 <= radius**2] = 20
    return image


def texture(shape=(240, 320), seed=0):
    """A smooth random texture with corners everywhere (a blurred noise image)."""
    rng = np.random.default_rng(seed)
    noise = rng.uniform(0, 255, (shape[0] // 8 + 5, shape[1] // 8 + 5))
    big = np.kron(noise, np.ones((8, 8)))[: shape[0] + 32, : shape[1] + 32]
    kernel = np.ones(5) / 5
    blurred = np.apply_along_axis(lambda r: np.convolve(r, kernel, "same"), 0, big)
    blurred = np.apply_along_axis(lambda r: np.convolve(r, kernel, "same"), 1, blurred)
    return blurred


def crop(big, du, dv, shape=(240, 320)):
    window = big[16 + dv : 16 + dv + shape[0], 16 + du : 16 + du + shape[1]]
    return np.clip(window, 0, 255).astype(np.uint8)


def test_blob_tracker_follows_moving_dots():
    tracker = ts.BlobTracker(dots(CENTRES), CENTRES + 1.5)
    assert len(tracker) == 4
    np.testing.assert_allclose(tracker.positions, CENTRES, atol=1e-9)
    for step in range(1, 6):
        moved = CENTRES + [2.0 * step, -1.0 * step]
        np.testing.assert_allclose(tracker.track(dots(moved)), moved, atol=1e-9)


def test_a_lost_blob_is_a_nan_row_never_a_guess():
    tracker = ts.BlobTracker(dots(CENTRES), CENTRES)
    out = tracker.track(dots(CENTRES[:3]))
    np.testing.assert_allclose(out[:3], CENTRES[:3], atol=1e-9)
    assert np.all(np.isnan(out[3]))


def test_detect_finds_every_dot_in_raster_order():
    found = ts.detect_blobs(dots(CENTRES))
    order = np.lexsort((CENTRES[:, 0], CENTRES[:, 1]))
    np.testing.assert_allclose(found, CENTRES[order], atol=1e-9)
    assert len(ts.BlobTracker.detect(dots(CENTRES))) == 4
    rgb = np.repeat(dots(CENTRES)[:, :, None], 3, axis=2)
    assert len(ts.BlobTracker.detect(rgb)) == 4


def test_tracker_params_and_bad_images():
    with pytest.raises(ValueError, match="^params: unknown field `search_half`"):
        ts.BlobTracker(dots(CENTRES), CENTRES, search_half=10)
    with pytest.raises(ValueError, match="^image: expected a numpy uint8 array"):
        ts.BlobTracker(dots(CENTRES).astype(float), CENTRES)
    tracker = ts.BlobTracker(dots(CENTRES), CENTRES, search_half_px=12)
    with pytest.raises(ValueError, match="^image: 160x120 pixels, the first image has 320x240"):
        tracker.track(np.zeros((120, 160), dtype=np.uint8))
    with pytest.raises(ValueError, match="no dark blob"):
        ts.BlobTracker.detect(np.full((50, 50), 200, dtype=np.uint8))


def test_corner_tracker_follows_a_shifted_texture():
    big = texture()
    first = crop(big, 0, 0)
    corners = ts.shi_tomasi(first, max_corners=30, min_distance=20)
    assert corners.shape[1] == 2 and 10 <= len(corners) <= 30
    inside = corners[
        (corners[:, 0] > 30) & (corners[:, 0] < 290) & (corners[:, 1] > 30) & (corners[:, 1] < 210)
    ]
    tracker = ts.CornerTracker(first, inside)
    for step in range(1, 4):
        out = tracker.track(crop(big, -step, -2 * step))
        ok = ~np.isnan(out[:, 0])
        assert ok.mean() > 0.8
        np.testing.assert_allclose(out[ok], inside[ok] + [step, 2 * step], atol=0.05)
    assert len(ts.CornerTracker.detect(first, max_corners=10)) == 10
    with pytest.raises(ValueError, match="max_corners"):
        ts.CornerTracker.detect(first, max_corners=0)
