"""simulate, compare, study and methods: the same numbers as the command line's files."""

import threading
import time

import numpy as np
import pytest

import trifocal_servo as ts


def test_simulate_summary_is_the_cli_summary_json(golden):
    run = ts.simulate("general-motion")
    assert run.summary == golden("sim-general-motion/summary.json")
    assert run.summary["converged"] and run.summary["iterations"] == 943


@pytest.mark.parametrize("name", ["pure-translation", "large-rotation"])
def test_the_other_table_1_cases_too(golden, name):
    assert ts.simulate(name).summary == golden(f"sim-{name}/summary.json")


def test_noisy_run_is_the_cli_noisy_run(golden):
    run = ts.simulate("general-motion", noise_px=0.5, seed=3)
    assert run.summary == golden("noisy/summary.json")


def test_trajectory_has_the_csv_columns_and_ends_at_the_summary():
    run = ts.simulate("pure-translation")
    n = run.summary["iterations"]
    assert run.columns[:4] == ["iteration", "time_s", "tx", "ty"]
    assert run.columns[-2:] == ["u8", "v8"]
    assert run.trajectory.shape == (n + 1, len(run.columns))
    assert run.trajectory.dtype == np.float64
    np.testing.assert_array_equal(run["iteration"], np.arange(n + 1))
    final = run.trajectory[-1, 2:5]
    assert np.linalg.norm(final) == pytest.approx(run.summary["final_translation_error_m"])
    with pytest.raises(KeyError, match="no column"):
        run["nope"]


def test_a_scenario_object_a_file_and_a_name_run_the_same(tmp_path):
    text = ts.Scenario.builtin_text("pure-translation")
    path = tmp_path / "mine.toml"
    path.write_text(text)
    by_name = ts.simulate("pure-translation").summary
    assert ts.simulate(str(path)).summary == by_name
    assert ts.simulate(path).summary == by_name
    assert ts.simulate(ts.Scenario.from_toml(text)).summary == by_name


def test_bad_input_raises_value_error_with_the_cli_message(tmp_path):
    text = ts.Scenario.builtin_text("general-motion").replace("fx = 700.0", "fx = 0.0")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError) as e:
        ts.simulate(str(path))
    # the same line as `trifocal-servo simulate bad.toml` prints after "error: "
    assert str(e.value) == f"{path}: [camera] fx: must be in (0, 1000000] (got 0)"
    with pytest.raises(ValueError, match="^method: "):
        ts.simulate("general-motion", method="trifocall")
    with pytest.raises(ValueError, match="^noise_px: "):
        ts.simulate("general-motion", noise_px=-1.0)
    with pytest.raises(ValueError, match="^images: unknown"):
        ts.simulate("general-motion", images="dots")
    with pytest.raises(ValueError, match="no-such-case"):
        ts.simulate("no-such-case")


def test_methods_lists_the_registry_paper_first():
    names = ts.methods()
    assert names[0] == "trifocal"
    assert {"ibvs", "pbvs", "2.5d", "homography", "all-tensor", "tensor-pbvs"} <= set(names)
    for m in names:
        assert ts.simulate("pure-translation", method=m).summary["method"] == m


def test_compare_is_the_cli_comparison_json(golden):
    assert ts.compare("general-motion") == golden("compare/comparison.json")
    two = ts.compare("general-motion", methods=["ibvs", "trifocal", "ibvs"], threads=1)
    assert [e["method"] for e in two] == ["ibvs", "trifocal"]
    with pytest.raises(ValueError, match="^threads: must be at least 1"):
        ts.compare("general-motion", threads=0)


def test_study_is_the_cli_study_json(golden):
    assert ts.study("noise", runs=4, iterations=300) == golden("noise/study.json")
    options = ts.study(
        "noise",
        runs=3,
        iterations=200,
        methods=["trifocal", "ibvs"],
        average_frames=4,
        twist_filter=0.1,
        noise_current_only=True,
    )
    assert options == golden("noise-options/study.json")
    assert ts.study("basin", samples=24) == golden("basin/study.json")


def test_study_errors_name_the_keyword():
    with pytest.raises(ValueError, match="^samples: the noise study takes runs"):
        ts.study("noise", samples=3)
    with pytest.raises(ValueError, match="^kind: unknown study"):
        ts.study("noisy")
    with pytest.raises(ValueError, match="^methods: "):
        ts.study("basin", methods=["trifocall"])
    with pytest.raises(ValueError, match="^noise_px: "):
        ts.study("noise", noise_px=float("nan"))


def test_a_study_releases_the_gil():
    # While the study runs in another thread, this thread keeps running Python code.
    ticks = 0
    done = threading.Event()

    def run():
        ts.study("basin", samples=16, threads=1)
        done.set()

    worker = threading.Thread(target=run)
    started = time.perf_counter()
    worker.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    elapsed = time.perf_counter() - started
    # a GIL held for the whole study would allow at most a couple of ticks
    assert ticks > 20, f"{ticks} ticks in {elapsed:.2f} s"


def test_the_blob_image_loop_is_the_cli_run(golden):
    run = ts.simulate("general-motion", images="blobs")
    assert run.summary == golden("blobs/summary.json")
    assert run.summary["tracker"]["tracker"] == "blobs"
