"""The cost of one LiveSession.step from Python, numpy in and out: the general-motion loop, only
`session.step(pixels, dt)` and reading its `v` and `w` timed (best of REPEATS loops). The same
loop in Rust: `cargo run --release -p trifocal-sim --example live_step_cost`.

    python examples/step_cost.py [REPEATS]
"""

import sys
import time

import trifocal_servo as ts

repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
scenario = ts.Scenario("general-motion")
best = float("inf")
for _ in range(repeats):
    session = ts.LiveSession(scenario.camera, scenario.initial_pixels(),
                             scenario.desired_pixels(), params=scenario.params("trifocal"))
    robot = scenario.simulated_camera()
    spent, steps = 0, 0
    while True:
        pixels = robot.pixels()  # an (N, 2) float64 array, as a tracker gives it
        t0 = time.perf_counter_ns()
        step = session.step(pixels, scenario.dt)
        v, w = step.v, step.w  # numpy (3,) each
        spent += time.perf_counter_ns() - t0
        steps += 1
        if step.status != "running" or steps > scenario.max_iterations:
            break
        robot.apply(v, w, scenario.dt)
    best = min(best, spent)
print(f"general-motion through LiveSession (Python): {steps} steps, "
      f"{best / 1e3 / steps:.2f} us per step (best of {repeats})")
