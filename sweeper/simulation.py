"""Run rollouts through the batch kernel and return pandas tables with unit-suffixed columns."""

from contextlib import contextmanager

import numba
import numpy as np
import pandas as pd

from kernels import layout
from kernels.stepping import run_batch, run_trajectories, steps_for

from .rollout import Rollout, check_run_settings, pack
from .thesis_vehicle import THESIS_DT_S

DEFAULT_OVERTURN_ROLL_DEG = 90.0

SUMMARY_COLUMNS = (
    "status",
    "simulated_time_s",
    "first_liftoff_time_s",
    "first_liftoff_tire",
    "commanded_axle_speed_rpm",
    "forward_speed_at_liftoff_ips",
    "left_wheel_speed_at_liftoff_rpm",
    "right_wheel_speed_at_liftoff_rpm",
    "lateral_accel_at_liftoff_g",
    "roll_at_liftoff_deg",
    "overturn_time_s",
    "max_abs_roll_deg",
    "max_abs_pitch_deg",
    "distance_travelled_in",
    *(f"liftoff_time_{tire}_s" for tire in layout.TIRES),
    *(f"min_normal_force_{tire}_lbf" for tire in layout.TIRES),
    "final_x_in", "final_y_in", "final_z_in", "final_roll_rad", "final_pitch_rad", "final_yaw_rad",
)
"""Columns of a rollout summary (after the rollout's own input columns)."""


@contextmanager
def numba_threads(n_threads):
    """Run the enclosed kernels on ``n_threads`` Numba threads (None: leave as is)."""
    if n_threads is None:
        yield
        return
    previous = numba.get_num_threads()
    numba.set_num_threads(int(n_threads))
    try:
        yield
    finally:
        numba.set_num_threads(previous)


def run_packed(packed, dt_s=THESIS_DT_S, overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG, n_threads=None):
    """Run a PackedBatch; return the raw (N, len(layout.RESULT_NAMES)) result array."""
    check_run_settings(dt_s, overturn_roll_deg)
    out = np.full((len(packed), layout.N_RESULTS), np.nan)
    with numba_threads(n_threads):
        n_chunks = 2 * numba.get_num_threads()
        run_batch(*packed.kernel_args(), float(dt_s), float(overturn_roll_deg), out, n_chunks)
    return out


def summary_frame(raw, packed, dt_s):
    """Turn raw kernel results into the summary table (``SUMMARY_COLUMNS``)."""
    col = {name: raw[:, i] for i, name in enumerate(layout.RESULT_NAMES)}
    status = np.asarray(layout.STATUS_NAMES, dtype=object)[col["status_code"].astype(np.int64)]
    tire_index = col["first_liftoff_tire_index"]
    tires = np.asarray(layout.TIRES, dtype=object)
    first_tire = np.where(np.isnan(tire_index), None,
                          tires[np.nan_to_num(tire_index, nan=0).astype(np.int64)])
    n_max_rpm = packed.params[:, layout.PARAM_INDEX["motor_no_load_speed_rpm"]]
    frame = {
        # text columns get pandas' string dtype whatever they hold: missing is NaN
        "status": pd.array(status, dtype="str"),
        "simulated_time_s": col["steps_taken"] * dt_s,
        "first_liftoff_tire": pd.array(first_tire, dtype="str"),
        "commanded_axle_speed_rpm": packed.peak * n_max_rpm,
    }
    for name in SUMMARY_COLUMNS:
        if name not in frame:
            frame[name] = col[name]
    return pd.DataFrame({name: frame[name] for name in SUMMARY_COLUMNS})


def rollout_inputs_frame(rollouts):
    """Input columns of each rollout: maneuver, peak throttle, exit mode, overridden parameters."""
    names = sorted({name for r in rollouts for name in r.overrides})
    frame = {
        "maneuver": [r.maneuver_name for r in rollouts],
        "peak_throttle": [float(r.peak_throttle) for r in rollouts],
        "exit_at": [r.exit_at for r in rollouts],
    }
    for name in names:
        frame[name] = [float(r.overrides[name]) if name in r.overrides else np.nan for r in rollouts]
    return pd.DataFrame(frame)


def simulate(rollouts, dt_s=THESIS_DT_S, overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG, n_threads=None):
    """Simulate rollouts in one batch; one summary row each, inputs first.

    Parameters
    ----------
    rollouts : Rollout or sequence of Rollout
    dt_s : float
        Euler step, s (the thesis: 0.001).
    overturn_roll_deg : float
        |roll| beyond which a vehicle counts as overturned, deg.
    n_threads : int, optional
        Numba threads for this call.

    Returns
    -------
    pandas.DataFrame
        The rollouts' input columns, then ``SUMMARY_COLUMNS``. ``status`` is one of
        "finished", "lifted", "overturned", "diverged"; times of events that did not
        happen are NaN.
    """
    rollouts = [rollouts] if isinstance(rollouts, Rollout) else list(rollouts)
    check_run_settings(dt_s, overturn_roll_deg)
    packed = pack(rollouts, dt_s)
    raw = run_packed(packed, dt_s, overturn_roll_deg, n_threads)
    return pd.concat([rollout_inputs_frame(rollouts), summary_frame(raw, packed, dt_s)], axis=1)


def trajectory(rollout, dt_s=THESIS_DT_S, every=10, overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG):
    """Time history of one rollout: every ``every``-th step and its last step.

    Returns a DataFrame with columns ``layout.TRAJ_NAMES``: time (s); the 16 states at
    that time (in, rad, in/s, rad/s); throttles; motor torques (in*lbf); the six tire
    normal forces (lbf, positive pushing the vehicle up, 0 off the ground). The
    summary of the same run is in ``frame.attrs["summary"]`` (a dict).
    """
    return trajectories([rollout], dt_s, every, overturn_roll_deg)[0]


def trajectories(rollouts, dt_s=THESIS_DT_S, every=10, overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG):
    """Time histories of a few rollouts (see ``trajectory``): a list of DataFrames."""
    rollouts = [rollouts] if isinstance(rollouts, Rollout) else list(rollouts)
    if not (isinstance(every, (int, np.integer)) and every >= 1):
        raise ValueError(f"every must be an integer >= 1, got {every!r}")
    check_run_settings(dt_s, overturn_roll_deg)
    packed = pack(rollouts, dt_s)
    max_steps = max(steps_for(p.duration_s, dt_s) for p in (r.plan for r in rollouts))
    n_rows = (max_steps - 1) // every + 2
    out = np.full((len(packed), layout.N_RESULTS), np.nan)
    traj = np.full((len(packed), n_rows, layout.N_TRAJ), np.nan)
    traj_rows = np.zeros(len(packed), dtype=np.int64)
    run_trajectories(*packed.kernel_args(), float(dt_s), float(overturn_roll_deg), int(every),
                     out, traj, traj_rows)
    summary = pd.concat([rollout_inputs_frame(rollouts), summary_frame(out, packed, dt_s)], axis=1)
    final = slice(layout.RESULT_INDEX["final_x_in"], layout.RESULT_INDEX["final_x_in"] + layout.N_STATES)
    frames = []
    for i in range(len(packed)):
        frame = pd.DataFrame(traj[i, : traj_rows[i]], columns=layout.TRAJ_NAMES)
        frame.attrs["summary"] = summary.iloc[i].to_dict()
        frame.attrs["final_state"] = dict(zip(layout.RESULT_NAMES[final], out[i, final]))
        frames.append(frame)
    return frames
