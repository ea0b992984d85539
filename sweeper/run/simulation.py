"""Run rollouts through the batch kernel and return pandas tables with unit-suffixed columns."""

from contextlib import contextmanager

import numba
import numpy as np
import pandas as pd

from kernels import driver, layout
from kernels.models import variant

from ..model.rollout import Rollout, check_run_settings, heightfield_of, pack
from ..model.thesis_vehicle import THESIS_DT_S

DEFAULT_OVERTURN_ROLL_DEG = 90.0

_KERNEL_TO_SUMMARY = {
    "status_code": ("status",),
    "steps_taken": ("simulated_time_s",),
    "first_liftoff_tire_index": ("first_liftoff_tire", "commanded_axle_speed_rpm"),
    "rest_position_code": ("rest_position",),
}
"""Kernel summary fields shown under another name (or followed by a derived column)."""

SUMMARY_COLUMNS = (
    *(name for field in layout.SUMMARY_FIELDS for name in _KERNEL_TO_SUMMARY.get(field, (field,))),
    "final_x_in", "final_y_in", "final_z_in", "final_roll_rad", "final_pitch_rad", "final_yaw_rad",
)
"""Columns of a rollout summary (after the rollout's own input columns)."""

RUN_COLUMNS = ("model", "integrator", "dt_s")
"""How a rollout was computed: the model variant, the integrator and its step (s)."""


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


def run_packed(packed, dt_s=THESIS_DT_S, overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG, n_threads=None,
               record_every=0, max_records=0):
    """Run a PackedBatch with its model variant and integrator.

    Returns the raw (N, len(variant.result_names)) result array; with
    ``record_every`` > 0, also the trajectories and their row counts (see
    ``kernels.driver.run``).
    """
    check_run_settings(dt_s, overturn_roll_deg)
    with numba_threads(n_threads):
        out, traj, traj_rows = driver.run(packed.model, packed.integrator, *packed.kernel_args(),
                                          dt_s, overturn_roll_deg, record_every, max_records,
                                          terrain_grid=packed.terrain_grid())
    return (out, traj, traj_rows) if record_every > 0 else out


def summary_frame(raw, packed, dt_s):
    """Turn raw kernel results into the summary table (``SUMMARY_COLUMNS``)."""
    entry = variant(packed.model)
    col = {name: raw[:, i] for i, name in enumerate(entry.result_names)}
    status = np.asarray(layout.STATUS_NAMES, dtype=object)[col["status_code"].astype(np.int64)]
    tire_index = col["first_liftoff_tire_index"]
    tires = np.asarray(layout.TIRES, dtype=object)
    first_tire = np.where(np.isnan(tire_index), None,
                          tires[np.nan_to_num(tire_index, nan=0).astype(np.int64)])
    rest_code = col["rest_position_code"]
    rest_positions = np.asarray(layout.REST_POSITIONS, dtype=object)
    rest_position = np.where(np.isnan(rest_code), None,
                             rest_positions[np.nan_to_num(rest_code, nan=0).astype(np.int64)])
    n_max_rpm = packed.params[:, entry.param_names.index("motor_no_load_speed_rpm")]
    frame = {
        # text columns get pandas' string dtype whatever they hold: missing is NaN
        "status": pd.array(status, dtype="str"),
        "simulated_time_s": col["steps_taken"] * dt_s,
        "first_liftoff_tire": pd.array(first_tire, dtype="str"),
        # a torque-driven run commands no speed: its axle speed is max_*_wheel_speed_rpm
        "commanded_axle_speed_rpm": np.where(_torque_driven(packed, entry), np.nan, packed.peak * n_max_rpm),
        "rest_position": pd.array(rest_position, dtype="str"),
    }
    if "final_q0" in col:  # the quaternion variant: z-y-x angles of its final attitude
        frame.update(_final_euler_angles(col["final_q0"], col["final_q1"], col["final_q2"],
                                         col["final_q3"]))
    for name in SUMMARY_COLUMNS:
        if name not in frame:
            frame[name] = col[name]
    return pd.DataFrame({name: frame[name] for name in SUMMARY_COLUMNS})


def _torque_driven(packed, entry):
    """Per rollout: whether its plan is motor torque (the `drive` parameter, where the
    variant has one) rather than throttle."""
    if "drive" not in entry.param_names:
        return np.zeros(len(packed), dtype=bool)
    return packed.params[:, entry.param_names.index("drive")] == 1.0


def _final_euler_angles(q0, q1, q2, q3):
    """final_roll/pitch/yaw_rad: z-y-x angles (principal branch, rad) of unit quaternions."""
    a31 = 2 * (q1 * q3 - q0 * q2)
    return {
        "final_roll_rad": np.arctan2(2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)),
        "final_pitch_rad": np.arcsin(np.clip(-a31, -1.0, 1.0)),
        "final_yaw_rad": np.arctan2(2 * (q1 * q2 + q0 * q3), 1 - 2 * (q2 * q2 + q3 * q3)),
    }


def rollout_inputs_frame(rollouts, dt_s):
    """Input columns of each rollout: maneuver, peak throttle, exit mode, model, integrator,
    dt (s), overridden parameters."""
    names = sorted({name for r in rollouts for name in r.overrides})
    frame = {
        "maneuver": [r.maneuver_name for r in rollouts],
        "peak_throttle": [float(r.peak_throttle) for r in rollouts],
        "exit_at": [r.exit_at for r in rollouts],
        "model": pd.array([r.model for r in rollouts], dtype="str"),
        "integrator": pd.array([r.method for r in rollouts], dtype="str"),
        "dt_s": np.full(len(rollouts), float(dt_s)),
    }
    for name in names:
        frame[name] = [_number(r, name) if name in r.overrides else np.nan for r in rollouts]
    return pd.DataFrame(frame)


def _number(rollout, name):
    """The rollout's value of parameter name as a number (an option's choice as its code)."""
    parameters = {p.name: p for p in variant(rollout.model).parameters}
    value = rollout.overrides[name]
    return float(parameters[name].code_of(value) if name in parameters else value)


def _groups(rollouts):
    """Positions of the rollouts, grouped by (model, integrator, heightfield) in first-seen order."""
    groups = {}
    for i, rollout in enumerate(rollouts):
        groups.setdefault((rollout.model, rollout.method, heightfield_of(rollout)), []).append(i)
    return list(groups.values())


def simulate(rollouts, dt_s=THESIS_DT_S, overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG, n_threads=None):
    """Simulate rollouts; one summary row each, inputs first, in the rollouts' order.

    Parameters
    ----------
    rollouts : Rollout or sequence of Rollout
        Rollouts of different model variants or integrators run in one batch per pair.
    dt_s : float
        Step, s (the thesis: 0.001).
    overturn_roll_deg : float
        |roll| beyond which a vehicle counts as overturned, deg.
    n_threads : int, optional
        Numba threads for this call.

    Returns
    -------
    pandas.DataFrame
        The rollouts' input columns, then ``SUMMARY_COLUMNS``. ``status`` is one of
        "finished", "lifted", "overturned", "diverged", "pitched_over", "tipped_up" (the
        most severe that applies, see ``kernels.layout.STATUS_NAMES``); ``rest_position``
        is "wheels", "side" or "roof" (missing: not at rest after an overturn). Times of
        events that did not happen, and the values at them, are NaN.
    """
    rollouts = [rollouts] if isinstance(rollouts, Rollout) else list(rollouts)
    check_run_settings(dt_s, overturn_roll_deg)
    if not rollouts:
        raise ValueError("no rollouts to run")
    batches = [(group, pack([rollouts[i] for i in group], dt_s)) for group in _groups(rollouts)]
    frames = []
    for group, packed in batches:
        raw = run_packed(packed, dt_s, overturn_roll_deg, n_threads)
        frames.append(summary_frame(raw, packed, dt_s).set_index(pd.Index(group)))
    summary = pd.concat(frames).sort_index().reset_index(drop=True)
    return pd.concat([rollout_inputs_frame(rollouts, dt_s), summary], axis=1)


def trajectory(rollout, dt_s=THESIS_DT_S, every=10, overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG):
    """Time history of one rollout: every ``every``-th step and its last step.

    Returns a DataFrame with the variant's ``trajectory_names`` columns: time (s); the
    states at that time (`thesis`: in, rad, in/s, rad/s); throttles; motor torques
    (in*lbf); the six tire normal forces (lbf, positive pushing the vehicle up, 0 off
    the ground). The summary of the same run is in ``frame.attrs["summary"]`` (a dict).
    """
    return trajectories([rollout], dt_s, every, overturn_roll_deg)[0]


def trajectories(rollouts, dt_s=THESIS_DT_S, every=10, overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG):
    """Time histories of a few rollouts (see ``trajectory``): a list of DataFrames."""
    rollouts = [rollouts] if isinstance(rollouts, Rollout) else list(rollouts)
    if not (isinstance(every, (int, np.integer)) and every >= 1):
        raise ValueError(f"every must be an integer >= 1, got {every!r}")
    check_run_settings(dt_s, overturn_roll_deg)
    if not rollouts:
        raise ValueError("no rollouts to run")
    packs = [(group, pack([rollouts[i] for i in group], dt_s)) for group in _groups(rollouts)]
    inputs = rollout_inputs_frame(rollouts, dt_s)
    frames = [None] * len(rollouts)
    for group, packed in packs:
        entry = variant(packed.model)
        max_steps = max(driver.steps_for(rollouts[i].plan.duration_s, dt_s) for i in group)
        out, traj, traj_rows = run_packed(packed, dt_s, overturn_roll_deg, record_every=int(every),
                                          max_records=(max_steps - 1) // every + 2)
        summary = pd.concat([inputs.iloc[group].reset_index(drop=True),
                             summary_frame(out, packed, dt_s)], axis=1)
        first = entry.result_names.index(f"final_{entry.state_names[0]}")
        final = slice(first, first + entry.n_states)
        for k, i in enumerate(group):
            frame = pd.DataFrame(traj[k, : traj_rows[k]], columns=entry.trajectory_names)
            frame.attrs["summary"] = summary.iloc[k].to_dict()
            frame.attrs["final_state"] = dict(zip(entry.result_names[final], out[k, final]))
            frames[i] = frame
    return frames
