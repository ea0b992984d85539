"""Properties of the batch driver: chunking, lane refill, work-array alignment."""

import numpy as np
import pandas as pd
import pytest

from kernels import driver
from kernels.driver import aligned_work_array
from kernels.models import variant
from sweeper import Rollout, pack, simulate

DT_S = 0.001
THESIS = variant("thesis")
RESULT_INDEX = {name: i for i, name in enumerate(THESIS.result_names)}
BLOCK_SIZE = THESIS.n_rows * 16


def mixed_batch():
    """Rollouts of different lengths and early exits, so lanes refill at different steps."""
    rollouts = []
    for i, peak in enumerate(np.linspace(0.7, 1.05, 37)):
        maneuver = ("jturn", "lane_change", "straight")[i % 3]
        exit_at = ("never", "liftoff", "overturn")[(i // 3) % 3]
        rollouts.append(Rollout(maneuver, float(peak), {"tire_stiffness_lbf_per_in": 10 + i % 4 * 5},
                                exit_at))
    return pack(rollouts, DT_S)


@pytest.fixture(scope="module")
def mixed_results():
    packed = mixed_batch()
    by_chunks = {}
    for n_chunks in (1, 2, 3, 16):
        out, _, _ = driver.run("thesis", "euler", *packed.kernel_args(), DT_S, 90.0, n_chunks=n_chunks)
        by_chunks[n_chunks] = out
    return packed, by_chunks


def test_rows_do_not_depend_on_the_number_of_chunks(mixed_results):
    _, by_chunks = mixed_results
    reference = by_chunks[1]
    for n_chunks, out in by_chunks.items():
        assert np.array_equal(out, reference, equal_nan=True), f"{n_chunks} chunks differ"


def test_a_lane_refilled_after_an_early_exit_starts_from_scratch(mixed_results):
    """Each vehicle, run alone, gives the row it got in a block whose lanes were refilled."""
    packed, by_chunks = mixed_results
    out = by_chunks[1]
    for v in (0, 5, 17, 36):
        args = [a[v: v + 1] for a in packed.kernel_args()]
        alone, _, _ = driver.run("thesis", "euler", *args, DT_S, 90.0, n_chunks=1)
        assert np.array_equal(alone[0], out[v], equal_nan=True), f"vehicle {v}"


def test_early_exits_end_at_their_event(mixed_results):
    packed, by_chunks = mixed_results
    out = by_chunks[3]
    steps = out[:, RESULT_INDEX["steps_taken"]]
    lift = out[:, RESULT_INDEX["first_liftoff_time_s"]]
    stopped_at_lift = (packed.exit_mode == 1) & ~np.isnan(lift)
    assert stopped_at_lift.any()
    # the update at the lift-off step is applied, then the lane stops
    np.testing.assert_array_equal(steps[stopped_at_lift], np.rint(lift[stopped_at_lift] / DT_S) + 1)


def test_work_array_is_aligned_to_a_cache_line():
    for _ in range(20):
        work = aligned_work_array(BLOCK_SIZE)
        assert work.size == BLOCK_SIZE
        assert work.ctypes.data % 64 == 0
        assert not work.any()


def test_status_and_first_tire_are_text_columns_with_nan_for_missing():
    summary = simulate([Rollout("jturn", 0.5), Rollout("jturn", 0.95)])
    assert summary["status"].tolist() == ["finished", "lifted"]
    assert pd.isna(summary["first_liftoff_tire"].iloc[0])
    assert summary["first_liftoff_tire"].iloc[1] == "RA"
    alone = simulate([Rollout("jturn", 0.5)])
    assert alone["first_liftoff_tire"].dtype == summary["first_liftoff_tire"].dtype


def test_a_tire_in_the_air_at_the_start_on_a_ramp_has_not_lifted_off():
    """The listing starts level on the 2 deg ramp: with stiff tires an aft hub starts above
    its ground (its sink m/(6k) is below the slope's drop over 20 in). Not a lift-off."""
    from sweeper import trajectory

    rollout = Rollout("jturn", 0.5, {"ground_slope_deg": 2, "tire_stiffness_lbf_per_in": 40})
    history = trajectory(rollout, every=1)
    assert (history.loc[0, [f"normal_force_{t}_lbf" for t in ("LA", "RA")]] == 0.0).all()
    summary = simulate(rollout).iloc[0]
    assert summary["status"] == "finished"
    assert np.isnan(summary["first_liftoff_time_s"])
    assert np.isnan([summary[f"liftoff_time_{t}_s"] for t in ("LA", "RA")]).all()


def test_extremes_are_kept_up_to_the_overturn_only():
    """After an overturn the listing's body falls through the ground: the minimum loads and
    the largest roll and pitch of the full run are those of the run stopped at the overturn."""
    columns = ["max_abs_roll_deg", "max_abs_pitch_deg",
               *(f"min_normal_force_{t}_lbf" for t in ("LF", "LM", "LA", "RF", "RM", "RA"))]
    full = simulate(Rollout("lane_change", 1.02)).iloc[0]
    stopped = simulate(Rollout("lane_change", 1.02, exit_at="overturn")).iloc[0]
    assert full["status"] == stopped["status"] == "overturned"
    assert full["simulated_time_s"] > stopped["simulated_time_s"]
    np.testing.assert_array_equal(full[columns].to_numpy(float), stopped[columns].to_numpy(float))
    assert 90.0 < full["max_abs_roll_deg"] < 91.0
