"""LiveSession: a robot program's loop, pixels in, twists out, as `trifocal-servo serve`."""

import numpy as np
import pytest

import trifocal_servo as ts


def closed_loop(scenario, session, max_iterations=None):
    """The loop of `simulate`, written in Python: measure, step, move the camera."""
    camera = scenario.simulated_camera()
    limit = scenario.max_iterations if max_iterations is None else max_iterations
    for k in range(limit + 1):
        step = session.step(camera.pixels(), scenario.dt)
        if step.status != "running" or k == limit:
            return k, step, camera
        camera.apply(step.v, step.w, scenario.dt)


def paper_session(scenario, **kwargs):
    # The scenario's own [trifocal] table: robust off, as in `simulate` (serve turns it on).
    return ts.LiveSession(
        scenario.camera,
        scenario.initial_pixels(),
        scenario.desired_pixels(),
        params=scenario.params("trifocal"),
        **kwargs,
    )


def test_a_python_loop_converges_like_simulate():
    scenario = ts.Scenario("general-motion")
    expected = ts.simulate(scenario).summary
    k, step, camera = closed_loop(scenario, paper_session(scenario))
    assert step.status == "converged" and step.converged
    assert k == expected["iterations"] == 943
    distance_m, angle_rad = camera.pose.distance_to(ts.Pose.identity())
    assert distance_m < 1e-3
    assert distance_m == pytest.approx(expected["final_translation_error_m"], rel=1e-6)
    assert np.degrees(angle_rad) == pytest.approx(expected["final_rotation_error_deg"], rel=1e-6)
    np.testing.assert_array_equal(step.v, np.zeros(3))


def test_step_returns_numpy_twists_and_the_status():
    scenario = ts.Scenario("general-motion")
    session = paper_session(scenario)
    assert session.method == "trifocal" and len(session) == 9
    assert session.ids == list(range(9))
    step = session.step(scenario.initial_pixels(), scenario.dt)
    assert step.status == "running" and step.reason is None and not step.converged
    assert isinstance(step.v, np.ndarray) and step.v.shape == (3,) and step.v.dtype == np.float64
    assert step.w.shape == (3,)
    np.testing.assert_array_equal(step.twist, np.concatenate([step.v, step.w]))
    assert step.error_norm > 0
    # the first twist of the Python loop is the first row of simulate's trajectory
    run = ts.simulate(scenario)
    first = run.trajectory[0]
    np.testing.assert_allclose(step.v, first[8:11], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(step.w, first[11:14], rtol=1e-9, atol=1e-15)
    assert "running" in repr(step)


def test_lost_points_are_nan_rows():
    scenario = ts.Scenario("general-motion")
    session = paper_session(scenario)
    pixels = scenario.initial_pixels()
    pixels[3] = np.nan
    step = session.step(pixels, scenario.dt)
    assert step.status == "running"
    assert np.all(np.isfinite(step.v))
    by_id = session.step_by_id([0, 1, 2, 4, 5, 6, 7, 8], np.delete(pixels, 3, axis=0), 0.03)
    assert by_id.status == "running"


def test_bad_frames_raise_value_error_and_the_session_goes_on():
    scenario = ts.Scenario("general-motion")
    session = paper_session(scenario)
    pixels = scenario.initial_pixels()
    with pytest.raises(ValueError, match="^points: expected an \\(N, 2\\) array"):
        session.step(pixels[:, :1], 0.03)
    with pytest.raises(ValueError) as e:
        session.step(pixels[:5], 0.03)
    assert "\n" not in str(e.value) and "5" in str(e.value)
    with pytest.raises(ValueError, match="dt"):
        session.step(pixels, -1.0)
    half = pixels.copy()
    half[2, 0] = np.nan
    with pytest.raises(ValueError):
        session.step(half, 0.03)
    assert session.step(pixels, 0.03).status == "running"


def test_bad_set_ups_raise_value_error():
    scenario = ts.Scenario("general-motion")
    camera = scenario.camera
    initial, desired = scenario.initial_pixels(), scenario.desired_pixels()
    with pytest.raises(ValueError, match="^method: "):
        ts.LiveSession(camera, initial, desired, method="trifocall")
    with pytest.raises(ValueError, match="^params: unknown field `k11`"):
        ts.LiveSession(camera, initial, desired, params={"k11": 1.0})
    with pytest.raises(ValueError, match="^params: \\[trifocal\\] k1: "):
        ts.LiveSession(camera, initial, desired, params={"k1": 0.0})
    with pytest.raises(ValueError, match="^initial: point 0 is not finite"):
        bad = initial.copy()
        bad[0, 0] = np.inf
        ts.LiveSession(camera, bad, desired)
    line = np.column_stack([np.linspace(100, 500, 9), np.linspace(100, 300, 9)])
    with pytest.raises(ValueError, match="collinear"):
        ts.LiveSession(camera, line, line + 1.0)


def test_twists_are_saturated_to_the_limits():
    scenario = ts.Scenario("general-motion")
    session = paper_session(scenario, linear_limit=0.01, angular_limit=0.02)
    step = session.step(scenario.initial_pixels(), scenario.dt)
    assert np.linalg.norm(step.v) <= 0.01 + 1e-12
    assert np.linalg.norm(step.w) <= 0.02 + 1e-12


def test_every_image_based_method_runs_live_and_the_model_based_ones_say_why_not():
    scenario = ts.Scenario("pure-translation")
    args = (scenario.camera, scenario.initial_pixels(), scenario.desired_pixels())
    # 2.5d and pbvs need the target's 3-D model and ibvs the points' depths, which pixels do not
    # give: all three are refused when the session is created
    needs_model = {
        "2.5d": "^2.5d needs the normal",
        "pbvs": "^pbvs needs the 3-D model",
        "ibvs": "^ibvs needs the depths of the points",
    }
    for method in ts.methods():
        if method in needs_model:
            with pytest.raises(ValueError, match=needs_model[method]):
                ts.LiveSession(*args, method=method)
            continue
        session = ts.LiveSession(*args, method=method)
        step = session.step(scenario.initial_pixels(), scenario.dt)
        assert step.status == "running", method


def test_the_robust_estimate_flags_a_swapped_point():
    scenario = ts.Scenario("general-motion")
    session = ts.LiveSession(scenario.camera, scenario.initial_pixels(), scenario.desired_pixels())
    camera = scenario.simulated_camera()
    for _ in range(5):
        pixels = camera.pixels()
        pixels[[1, 7]] = pixels[[7, 1]]
        step = session.step(pixels, scenario.dt)
        camera.apply(step.v, step.w, scenario.dt)
    assert step.status == "running"
    assert set(step.mismatched) & {1, 7}
