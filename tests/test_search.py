"""Critical-throttle search: finds the model's thresholds, brackets odd cases, batches by round."""

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import sweeper.analysis.search as search
from kernels import layout
from kernels.models import variant
from sweeper import Rollout, simulate
from sweeper.analysis.search import (
    Configuration,
    bisection_rounds,
    coarse_throttles,
    find_critical_throttles,
)

TOL = 0.001


def dense_first_event(maneuver, overrides, event, throttles):
    """Smallest throttle of a dense scan showing the event, and whether the scan is monotone."""
    frame = simulate([Rollout(maneuver, t, overrides, exit_at=event) for t in throttles])
    column = "first_liftoff_time_s" if event == "liftoff" else "overturn_time_s"
    seen = np.isfinite(frame[column].to_numpy())
    first = int(np.argmax(seen))
    return throttles[first], bool(seen[first:].all() and not seen[:first].any())


@pytest.fixture(scope="module")
def thesis_jturn_search():
    return find_critical_throttles([Configuration("jturn"), Configuration("lane_change")])


@pytest.mark.parametrize("maneuver, event, window", [
    ("jturn", "liftoff", (0.86, 0.90)),
    ("lane_change", "overturn", (0.97, 1.01)),
])
def test_search_matches_a_dense_scan(thesis_jturn_search, maneuver, event, window):
    # a 0.0005-spaced scan around the threshold (cheap: it is one batch) is the reference
    throttles = np.round(np.arange(window[0], window[1] + 1e-9, 0.0005), 6)
    dense, monotone = dense_first_event(maneuver, {}, event, throttles)
    assert monotone
    row = thesis_jturn_search.envelope.query("maneuver == @maneuver and event == @event").iloc[0]
    assert row["outcome"] == "found" and not row["non_monotone"]
    # the threshold lies in (low, high]: the dense scan's first event is at most 0.0005 above it
    assert row["critical_throttle_low"] < dense <= row["critical_throttle_high"] + 0.0005
    assert abs(row["critical_throttle"] - dense) <= TOL + 0.0005
    assert row["critical_throttle_tolerance"] <= TOL
    assert row["critical_commanded_axle_speed_rpm"] == pytest.approx(500.0 * row["critical_throttle"])


def test_envelope_columns_are_the_configuration_then_the_documented_ones(thesis_jturn_search):
    columns = list(thesis_jturn_search.envelope.columns)
    assert columns == ["configuration_id", "maneuver", *search.envelope_columns()]
    assert len(thesis_jturn_search.envelope) == 4  # 2 configurations x 2 events


def test_lowest_event_probe_supplies_the_liftoff_quantities(thesis_jturn_search):
    row = thesis_jturn_search.envelope.query("maneuver == 'jturn' and event == 'liftoff'").iloc[0]
    again = simulate(Rollout("jturn", float(row["critical_throttle_high"]), exit_at="liftoff")).iloc[0]
    assert row["first_liftoff_tire"] == again["first_liftoff_tire"] == "RA"
    for name in ("first_liftoff_time_s", "forward_speed_at_liftoff_ips", "left_wheel_speed_at_liftoff_rpm",
                 "right_wheel_speed_at_liftoff_rpm", "lateral_accel_at_liftoff_g"):
        assert row[name] == again[name]
    assert row["event_time_s"] == row["first_liftoff_time_s"]


def test_one_batch_per_round_and_early_exit(monkeypatch):
    batches = []
    real = search.run_packed

    def counting(packed, *args, **kwargs):
        batches.append(packed)
        return real(packed, *args, **kwargs)

    monkeypatch.setattr(search, "run_packed", counting)
    configurations = [Configuration("jturn"), Configuration("jturn", {"tire_stiffness_lbf_per_in": 20.0})]
    result = find_critical_throttles(configurations)
    grid = coarse_throttles()
    assert len(batches) == result.rounds == 1 + bisection_rounds(grid[1] - grid[0], TOL)
    # the coarse scan runs each configuration once per scan throttle, stopping at the overturn
    assert len(batches[0]) == len(configurations) * grid.size
    assert (batches[0].exit_mode == layout.EXIT_MODES.index("overturn")).all()
    # every bisection round probes every search at once, each stopping at its own event
    n_found = int((result.envelope["outcome"] == "found").sum())
    assert all(len(b) == n_found for b in batches[1:])
    probes = result.probes[result.probes["round"] > 0]
    assert set(probes["exit_at"]) == {"liftoff", "overturn"}
    stopped = probes[probes["liftoff_seen"] & (probes["exit_at"] == "liftoff")]
    assert (stopped["simulated_time_s"] < 6.0).all() and len(stopped) > 0
    assert stopped["overturn_seen"].isna().all()  # stopped at lift-off: unknown, not False


def test_no_event_in_range_is_a_null_not_a_number(tmp_path):
    result = find_critical_throttles([Configuration("straight")], throttle_range=(0.2, 0.6), coarse_step=0.2)
    assert set(result.envelope["outcome"]) == {"no_event"}
    assert result.envelope["critical_throttle"].isna().all()
    assert result.envelope["critical_commanded_axle_speed_rpm"].isna().all()
    # no bracket to report: the top of the searched range has its own columns
    assert result.envelope["critical_throttle_low"].isna().all()
    assert result.envelope["critical_throttle_high"].isna().all()
    assert (result.envelope["throttle_range_high"] == 0.6).all()
    assert (result.envelope["search_limit_axle_speed_rpm"] == 0.6 * 500.0).all()
    path = tmp_path / "envelope.parquet"
    result.envelope.to_parquet(path)
    table = pq.read_table(path)
    assert table.column("critical_throttle").null_count == len(result.envelope)
    assert table.column("critical_throttle_low").null_count == len(result.envelope)
    assert table.column("first_liftoff_tire").null_count == len(result.envelope)


def test_event_at_the_bottom_of_the_range_is_below_range():
    result = find_critical_throttles([Configuration("jturn")], events=("liftoff",), throttle_range=(0.95, 1.2))
    row = result.envelope.iloc[0]
    assert row["outcome"] == "below_range"
    assert pd.isna(row["critical_throttle"]) and row["critical_throttle_high"] == 0.95
    assert result.rounds == 1


def fake_runner(event_between):
    """A stand-in for run_packed: a rollout lifts off (and overturns) iff its peak is in a window."""
    low, high = event_between

    def run(packed, dt_s, overturn_roll_deg, n_threads=None):
        names = variant(packed.model).result_names
        out = np.full((len(packed), len(names)), np.nan)
        event = (packed.peak >= low) & (packed.peak <= high)
        col = {name: i for i, name in enumerate(names)}
        out[:, col["status_code"]] = np.where(event, layout.STATUS.overturned, layout.STATUS.finished)
        out[:, col["steps_taken"]] = np.where(event, 1000, 6001)
        out[:, col["first_liftoff_time_s"]] = np.where(event, 1.0, np.nan)
        out[:, col["first_liftoff_tire_index"]] = np.where(event, 5, np.nan)
        out[:, col["liftoff_time_RA_s"]] = np.where(event, 1.0, np.nan)
        out[:, col["overturn_time_s"]] = np.where(event, 1.5, np.nan)
        return out

    return run


def test_bisection_converges_to_a_threshold_within_tolerance(monkeypatch):
    monkeypatch.setattr(search, "run_packed", fake_runner((0.61234, 9.0)))
    row = find_critical_throttles([Configuration("jturn")], events=("liftoff",)).envelope.iloc[0]
    assert row["outcome"] == "found" and not row["non_monotone"]
    assert row["critical_throttle_low"] < 0.61234 <= row["critical_throttle_high"]
    assert abs(row["critical_throttle"] - 0.61234) <= TOL


def test_non_monotone_is_flagged_and_reports_the_first_transition(monkeypatch):
    # lift-off at 0.5..0.8 only: the coarse scan sees it at 0.5, 0.6, 0.7, 0.8 and not above
    monkeypatch.setattr(search, "run_packed", fake_runner((0.4567, 0.8)))
    envelope = find_critical_throttles([Configuration("jturn")]).envelope
    for _, row in envelope.iterrows():
        assert row["outcome"] == "found" and row["non_monotone"]
        assert abs(row["critical_throttle"] - 0.4567) <= TOL


def test_mirrored_maneuver_has_the_same_threshold():
    envelope = find_critical_throttles([Configuration("jturn"), Configuration("jturn_mirrored")],
                                       events=("liftoff",)).envelope
    plain, mirrored = envelope.iloc[0], envelope.iloc[1]
    assert plain["critical_throttle"] == mirrored["critical_throttle"]
    assert (plain["first_liftoff_tire"], mirrored["first_liftoff_tire"]) == ("RA", "LA")


def test_bisection_rounds_meet_the_tolerance():
    assert bisection_rounds(0.1, 0.001) == 6  # 0.1 / 2**6 / 2 = 0.00078 <= 0.001 < 0.1 / 2**5 / 2
    assert bisection_rounds(0.002, 0.001) == 0
    np.testing.assert_allclose(coarse_throttles((0.2, 1.5), 0.1), np.linspace(0.2, 1.5, 14))


@pytest.mark.parametrize("kwargs, message", [
    ({"events": ("wheelie",)}, "events must be"),
    ({"throttle_range": (1.0, 0.5)}, "throttle_range"),
    ({"tolerance": 0.2}, "tolerance"),
    ({"coarse_step": 0.0}, "coarse_step"),
])
def test_bad_settings_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        find_critical_throttles([Configuration("jturn")], **kwargs)


def test_bad_configuration_is_named():
    with pytest.raises(ValueError, match=r"configuration 1"):
        find_critical_throttles([Configuration("jturn"), Configuration("jturn", {"tire_stiffness_lbf_per_in": -1})])
    with pytest.raises(ValueError, match=r"unknown maneuver 'nope'.*configuration 0"):
        find_critical_throttles([Configuration("nope")])


def windowed_runner(overturn_windows=(), pitchover_windows=()):
    """A stand-in for run_packed: every peak in a window lifts off, then overturns or pitches over.

    Pitch-over comes at 1.2 s, overturn at 1.5 s: where the windows overlap, the pitch-over is first.
    """
    def inside(peak, windows):
        return np.any([(peak >= low) & (peak <= high) for low, high in windows], axis=0) if windows else \
            np.zeros(peak.shape, bool)

    def run(packed, dt_s, overturn_roll_deg, n_threads=None):
        names = variant(packed.model).result_names
        out = np.full((len(packed), len(names)), np.nan)
        col = {name: i for i, name in enumerate(names)}
        over = inside(packed.peak, list(overturn_windows))
        pitch = inside(packed.peak, list(pitchover_windows))
        lifted = over | pitch
        out[:, col["status_code"]] = np.select(
            [over, pitch, lifted], [layout.STATUS.overturned, layout.STATUS.pitched_over, layout.STATUS.lifted],
            layout.STATUS.finished)
        out[:, col["steps_taken"]] = np.where(lifted, 1000, 6001)
        out[:, col["first_liftoff_time_s"]] = np.where(lifted, 1.0, np.nan)
        out[:, col["first_liftoff_tire_index"]] = np.where(lifted, 5, np.nan)
        out[:, col["liftoff_time_RA_s"]] = np.where(lifted, 1.0, np.nan)
        out[:, col["overturn_time_s"]] = np.where(over, 1.5, np.nan)
        out[:, col["pitchover_time_s"]] = np.where(pitch, 1.2, np.nan)
        return out

    return run


@pytest.mark.parametrize("start", [0.2001, 0.3456, 0.512, 0.777, 1.101])
def test_no_window_wider_than_the_scan_step_is_missed_below_the_threshold(monkeypatch, start):
    # the guarantee: a window of overturns 0.1001 wide (just wider than the 0.1 step) is always seen,
    # and the threshold reported is its start, below a later, wider window
    monkeypatch.setattr(search, "run_packed", windowed_runner([(start, start + 0.1001), (1.35, 9.0)]))
    row = find_critical_throttles([Configuration("jturn")], events=("overturn",)).envelope.iloc[0]
    assert row["outcome"] == "found"
    assert abs(row["critical_throttle"] - start) <= TOL
    assert row["non_monotone"] and row["n_transitions"] >= 2


def test_a_window_narrower_than_the_scan_step_can_be_missed(monkeypatch):
    # 0.33-0.36 holds no scan throttle (0.2, 0.3, 0.4, ...): the threshold is the next window's
    monkeypatch.setattr(search, "run_packed", windowed_runner([(0.33, 0.36), (0.61234, 9.0)]))
    row = find_critical_throttles([Configuration("jturn")], events=("overturn",)).envelope.iloc[0]
    assert abs(row["critical_throttle"] - 0.61234) <= TOL and not row["non_monotone"]
    # a step of 0.02 sees it
    row = find_critical_throttles([Configuration("jturn")], events=("overturn",), coarse_step=0.02).envelope.iloc[0]
    assert abs(row["critical_throttle"] - 0.33) <= TOL and row["non_monotone"]


def test_every_transition_is_listed(monkeypatch):
    monkeypatch.setattr(search, "run_packed", windowed_runner([(0.4567, 0.8), (1.05, 1.3)]))
    result = find_critical_throttles([Configuration("jturn")], events=("overturn",))
    rows = result.transitions
    assert list(rows.columns) == list(search.TRANSITION_COLUMNS)
    assert list(rows["kind"]) == ["onset", "end", "onset", "end"]
    # the first onset was bisected to the tolerance, the others are the scan's brackets
    first = rows.iloc[0]
    assert first["throttle_below"] < 0.4567 <= first["throttle_above"]
    assert first["throttle_above"] - first["throttle_below"] <= 2 * TOL + 1e-12
    for (_, row), (below, above) in zip(rows.iloc[1:].iterrows(), [(0.8, 0.9), (1.0, 1.1), (1.3, 1.4)]):
        assert row["throttle_below"] == pytest.approx(below) and row["throttle_above"] == pytest.approx(above)
    assert (rows["axle_speed_above_rpm"] == 500.0 * rows["throttle_above"]).all()
    envelope = result.envelope.iloc[0]
    assert envelope["n_transitions"] == 4
    assert envelope["transitions"].count("onset") == 2 and envelope["transitions"].count("end") == 2
    assert envelope["interrupted_by"] == "plan end"


def test_pitchover_is_a_search_event_and_interrupts_an_overturn(monkeypatch):
    # overturns from 0.6, but from 0.9 up the vehicle pitches over first
    monkeypatch.setattr(search, "run_packed", windowed_runner([(0.6, 9.0)], [(0.9, 9.0)]))
    result = find_critical_throttles([Configuration("jturn")], events=("liftoff", "overturn", "pitchover"))
    envelope = result.envelope.set_index("event")
    assert abs(envelope.loc["overturn", "critical_throttle"] - 0.6) <= TOL
    assert envelope.loc["overturn", "non_monotone"]
    assert envelope.loc["overturn", "interrupted_by"] == "pitchover"
    assert abs(envelope.loc["pitchover", "critical_throttle"] - 0.9) <= TOL
    assert not envelope.loc["pitchover", "non_monotone"]
    assert envelope.loc["pitchover", "event_time_s"] == 1.2
    probes = result.probes
    assert set(probes["exit_at"]) == {"liftoff", "overturn", "pitchover"}
    top = probes[probes["peak_throttle"] == 1.5].iloc[0]
    assert top["pitchover_seen"] and not top["overturn_seen"]


def test_pitchover_search_on_the_thesis_model():
    # the stiff-tired J-turn with a high CG flips end over end (|pitch| > 90 deg) before it overturns
    result = find_critical_throttles([Configuration("jturn", {"cg_height_above_axle_in": 14.0,
                                                              "tire_stiffness_lbf_per_in": 40.0})],
                                     events=("pitchover",))
    row = result.envelope.iloc[0]
    assert row["outcome"] == "found"
    again = simulate(Rollout("jturn", float(row["critical_throttle_high"]),
                             {"cg_height_above_axle_in": 14.0, "tire_stiffness_lbf_per_in": 40.0})).iloc[0]
    assert again["status"] == "pitched_over" and again["max_abs_pitch_deg"] > 90.0
    below = simulate(Rollout("jturn", float(row["critical_throttle_low"]),
                             {"cg_height_above_axle_in": 14.0, "tire_stiffness_lbf_per_in": 40.0})).iloc[0]
    assert np.isnan(below["pitchover_time_s"]) or below["overturn_time_s"] < below["pitchover_time_s"]


def tipup_runner(tipup_from, overturn_first_from, pitchover_first_from=9.0):
    """A stand-in for run_packed: from ``tipup_from`` up a rollout lifts off at 1.0 s and tips
    up at 1.3 s; from ``overturn_first_from`` up it overturns at 1.1 s, before the tip-up
    (and from ``pitchover_first_from`` it pitches over at 1.2 s instead). Exit modes stop
    nothing here: each probe records every event."""
    def run(packed, dt_s, overturn_roll_deg, n_threads=None):
        names = variant(packed.model).result_names
        out = np.full((len(packed), len(names)), np.nan)
        col = {name: i for i, name in enumerate(names)}
        tipped = packed.peak >= tipup_from
        over = (packed.peak >= overturn_first_from) & (packed.peak < pitchover_first_from)
        pitch = packed.peak >= pitchover_first_from
        out[:, col["status_code"]] = np.select(
            [over, pitch, tipped], [layout.STATUS.overturned, layout.STATUS.pitched_over, layout.STATUS.tipped_up],
            layout.STATUS.finished)
        out[:, col["steps_taken"]] = 6001
        out[:, col["first_liftoff_time_s"]] = np.where(tipped, 1.0, np.nan)
        out[:, col["first_liftoff_tire_index"]] = np.where(tipped, 5, np.nan)
        out[:, col["liftoff_time_RA_s"]] = np.where(tipped, 1.0, np.nan)
        out[:, col["tipup_time_s"]] = np.where(tipped, 1.3, np.nan)
        out[:, col["overturn_time_s"]] = np.where(over, 1.1, np.nan)
        out[:, col["pitchover_time_s"]] = np.where(pitch, 1.2, np.nan)
        return out

    return run


def test_a_tipup_after_an_overturn_or_pitchover_does_not_count(monkeypatch):
    # tips up from 0.5; from 0.8 it overturns first, from 1.2 it pitches over first
    monkeypatch.setattr(search, "run_packed", tipup_runner(0.5, 0.8, 1.2))
    result = find_critical_throttles([Configuration("jturn")], events=("tipup", "overturn"))
    envelope = result.envelope.set_index("event")
    row = envelope.loc["tipup"]
    assert row["outcome"] == "found" and abs(row["critical_throttle"] - 0.5) <= TOL
    assert row["event_time_s"] == row["tipup_time_s"] == 1.3
    assert row["non_monotone"] and row["interrupted_by"] == "overturn"
    ends = result.transitions.query("event == 'tipup' and kind == 'end'")
    assert ends["status_without_event"].tolist() == ["overturn"]
    # the scan stops at the overturn, the last event searched; the tip-up search's own probes at it
    assert set(result.probes.loc[result.probes["round"] == 0, "exit_at"]) == {"overturn"}
    assert set(result.probes.loc[result.probes["purpose"] == "bisection tipup", "exit_at"]) == {"tipup"}
    top = result.probes[result.probes["peak_throttle"] == 1.5].iloc[0]
    assert not top["tipup_seen"] and not top["overturn_seen"] and top["pitchover_seen"]
    assert result.probes["tipup_seen"].dtype == "boolean"


def test_a_probe_stopped_at_its_tipup_cannot_tell_a_later_overturn():
    summary = pd.DataFrame({"first_liftoff_time_s": [1.0, 1.0, 1.0, np.nan], "tipup_time_s": [1.3, 1.3, np.nan, np.nan],
                            "overturn_time_s": [np.nan, 1.1, np.nan, np.nan],
                            "pitchover_time_s": [np.nan] * 4})
    exits = ["tipup"] * 4
    seen, known = search._seen(summary, "overturn", exits)
    # stopped at the tip-up: a later overturn is unknown; one recorded before it is seen
    assert known.tolist() == [False, True, True, True] and seen.tolist() == [False, True, False, False]
    seen, known = search._seen(summary, "tipup", exits)
    assert known.all() and seen.tolist() == [True, False, False, False]
    seen, known = search._seen(summary, "liftoff", exits)
    assert known.all() and seen.tolist() == [True, True, True, False]
    seen, known = search._seen(summary, "tipup", ["liftoff"] * 4)
    assert known.tolist() == [True, True, False, True]


def test_tipup_search_on_the_thesis_model():
    # stiff tires: the J-turn tips a side up at a few degrees of roll, from about throttle 1.01
    stiff = {"tire_stiffness_lbf_per_in": 20.0}
    result = find_critical_throttles([Configuration("jturn", stiff)], events=("tipup",))
    row = result.envelope.iloc[0]
    assert row["outcome"] == "found"
    above, below = simulate([Rollout("jturn", float(row["critical_throttle_high"]), stiff),
                             Rollout("jturn", float(row["critical_throttle_low"]), stiff)]).itertuples()
    assert above.status == "tipped_up" and above.tipup_time_s == row["event_time_s"]
    assert below.status == "lifted" and np.isnan(below.tipup_time_s)


def test_an_option_given_by_name_becomes_its_code_in_the_configuration_table():
    from sweeper.analysis.search import Configuration, configuration_frame

    frame = configuration_frame([Configuration("jturn", {"option_tire_shape": "disc"}),
                                 Configuration("jturn", {"option_tire_shape": 0.0})])
    assert frame["option_tire_shape"].tolist() == [2.0, 0.0]
