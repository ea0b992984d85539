"""The batch driver: steps a batch of vehicles in lane blocks, with any registered model
variant and integrator (listing ``sixwh_main03.m`` for `thesis` with `euler`).

Each vehicle has its own parameter row, throttle plan and peak throttle. A block of
``LANES`` lanes steps through one work array, each lane on its own clock. A lane stops
when its plan ends, when its state turns non-finite, or at the event its exit mode
names; its summary is then written out and the lane takes the next vehicle of its
chunk, so early exits free work instead of idling. Lanes without a vehicle hold a
stopped copy of one, so every vehicle is computed by the same instructions wherever
it sits in the batch: results do not depend on position, batch size or threads.

One loop serves summaries and trajectories: with ``record_every`` > 0 it also records
every ``record_every``-th step of each vehicle.
"""

import gc
import math
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import numba
import numpy as np
from numba import njit, types

from .compiler import remembered_compile_work
from .dispatch import derivative, init_variant_lane, project, variant_sizes
from .events import event_stops, finish_summary, record_events, reset_summary
from .flags import EXACT, FAST
from .integrators import integrator, integrator_step
from .layout import (
    CONTROL,
    LANES,
    SEGMENT,
    STATE,
    SUMMARY,
    TRAJ_OUTPUTS,
)
from .models import variant
from .select import kept, select
from .throttle import NEVER_S, advance_segments, load_segment

CHUNKS_PER_THREAD = 2
"""Chunks a batch is dealt into per Numba thread: two or more per thread balance the
load; fewer, longer chunks waste less at each chunk's end."""

_RAD_TO_DEG = 180.0 / math.pi


def chunks_for(n_threads):
    """Chunks to deal a batch into for n_threads threads (the scheduling policy)."""
    return CHUNKS_PER_THREAD * max(1, int(n_threads))


@njit(**EXACT)
def steps_for(t_end_s, dt_s):
    """Number of steps over 0:dt:t_end (the listing's time vector), as Octave counts it."""
    return int(math.floor(t_end_s / dt_s * (1.0 + 4.0 * 2.220446049250313e-16))) + 1


@njit(**EXACT)
def aligned_work_array(size):
    """A zeroed float64 work array of size values whose data starts on a 64-byte boundary.

    Numba aligns allocations to less than a 512-bit vector; a misaligned block splits
    every vector load across cache lines and costs about a third more time per step.
    """
    buffer = np.zeros(size + 8)
    skip = (8 - (buffer.ctypes.data // 8) % 8) % 8
    return buffer[skip: skip + size]


@njit(**EXACT)
def _init_lane(W, l, v, segment, params, plan_times_s, plan_left, plan_right, plan_rows, peak,
               exit_mode, dt_s, overturn_roll_deg, active, model):
    """Put vehicle v in lane l: parameters, derived constants, initial state, empty summary."""
    n_rows, _, _ = variant_sizes(model)
    for row in range(n_rows):
        W[row * LANES + l] = 0.0
    init_variant_lane(W, l, params[v], model)
    segment[l] = 0
    load_segment(W, l, plan_times_s[v], plan_left[v], plan_right[v], 0, peak[v], plan_rows[v] - 2)
    W[CONTROL.active * LANES + l] = 1.0 if active else 0.0
    W[CONTROL.n_steps * LANES + l] = steps_for(plan_times_s[v, plan_rows[v] - 1], dt_s)
    W[CONTROL.exit_mode * LANES + l] = exit_mode[v]
    W[CONTROL.overturn_rad * LANES + l] = overturn_roll_deg / _RAD_TO_DEG
    reset_summary(W, l)


@njit(inline="always", **FAST)
def _commit(W, dt_s, refused):
    """After the integrator's step: count it, flag refused lanes diverged, advance the
    clocks, apply the stopping rules."""
    for l in range(LANES):
        refuse = refused[l]
        active = W[CONTROL.active * LANES + l] != 0.0
        commit = active & (not refuse)
        # distances and counts are never -0.0 and diverged is 0 or 1: the same values
        # as select(condition, new, old), written so that none stores back the value it
        # read (see select.kept)
        distance = W[SUMMARY.distance_travelled_in * LANES + l]
        W[SUMMARY.distance_travelled_in * LANES + l] = (
            select(commit, distance + W[CONTROL.step_distance_in * LANES + l], kept(distance)))
        committed = W[SUMMARY.steps_taken * LANES + l]
        W[SUMMARY.steps_taken * LANES + l] = select(commit, committed + 1.0, kept(committed))
        step = W[CONTROL.step * LANES + l]
        steps = select(active, step + 1.0, kept(step))
        W[CONTROL.step * LANES + l] = steps
        W[CONTROL.t_s * LANES + l] = steps * dt_s
        W[CONTROL.stage_t_s * LANES + l] = steps * dt_s
        W[CONTROL.diverged * LANES + l] = select(refuse | (W[CONTROL.diverged * LANES + l] != 0.0), 1.0, 0.0)
        stop = refuse | (steps >= W[CONTROL.n_steps * LANES + l]) | event_stops(W, l)
        was_active = W[CONTROL.active * LANES + l]
        W[CONTROL.active * LANES + l] = select(stop, 0.0, was_active)


@njit(**FAST)  # holds its own lane loops: called, not inlined
def _events_of_final_states(W, dt_s, model, segment, vehicles, plan_times_s, plan_left,
                            plan_right, plan_rows, peak, stopping_lane):
    """Record the events of the state each stopping lane ends in (its last step's result),
    so no state a rollout produced goes unchecked: an overturn on the last step counts.

    Runs only in the steps where some lane stops. The derivative is evaluated at every
    lane's new state; for lanes still running that is the state their next step starts
    from, and recording it twice changes nothing. A diverged lane's last finite state was
    checked already.
    """
    for l in range(LANES):
        stopping = ((W[CONTROL.active * LANES + l] == 0.0) & (vehicles[l] >= 0)
                    & (W[CONTROL.diverged * LANES + l] == 0.0))
        stopping_lane[l] = stopping
        W[CONTROL.active * LANES + l] = select(stopping, 1.0, W[CONTROL.active * LANES + l])
    advance_segments(W, segment, vehicles, plan_times_s, plan_left, plan_right, plan_rows, peak)
    derivative(W, model)
    record_events(W, dt_s)
    for l in range(LANES):
        W[CONTROL.active * LANES + l] = select(stopping_lane[l], 0.0, W[CONTROL.active * LANES + l])


@njit(**EXACT)
def _finish_lane(W, l, out_row, n_states):
    """Copy lane l's summary and final state into out_row (the variant's result_names)."""
    finish_summary(W, l, out_row)
    W[SEGMENT.advance_at_s * LANES + l] = NEVER_S  # a stopped lane never advances
    for i in range(n_states):
        out_row[len(SUMMARY) + i] = W[(STATE + i) * LANES + l]


@njit(**FAST)
def _record_trajectories(W, vehicles, record_every, n_states, traj, traj_rows):
    """Record the state at each lane's clock, and the outputs there, every record_every-th
    step and at the lane's last step."""
    for l in range(LANES):
        v = vehicles[l]
        if v < 0 or W[CONTROL.active * LANES + l] == 0.0:
            continue
        step = W[CONTROL.step * LANES + l]
        last = step + 1.0 >= W[CONTROL.n_steps * LANES + l]
        r = traj_rows[v]
        if (int(step) % record_every == 0 or last) and r < traj.shape[1]:
            row = traj[v, r]
            row[0] = W[CONTROL.t_s * LANES + l]
            for i in range(n_states):
                row[1 + i] = W[(STATE + i) * LANES + l]
            for k in range(len(TRAJ_OUTPUTS)):
                row[1 + n_states + k] = W[TRAJ_OUTPUTS[k] * LANES + l]
            traj_rows[v] = r + 1


@njit(inline="always", **FAST)  # into run_chunk: one library to optimize and link, not two
def _run_chunk(model, integrator, first, stop, stride, params, plan_times_s, plan_left,
               plan_right, plan_rows, peak, exit_mode, dt_s, overturn_roll_deg, record_every,
               out, traj, traj_rows, terrain_grid):
    """Simulate vehicles first, first + stride, ... (< stop) through one lane block,
    refilling lanes as they stop (see ``run_batch`` for the arguments)."""
    n_rows, n_states, _ = variant_sizes(model)
    W = aligned_work_array(n_rows * LANES + terrain_grid.size)
    for k in range(terrain_grid.size):  # after the lane rows, shared by the block's lanes
        W[n_rows * LANES + k] = terrain_grid[k]
    W_bits = W.view(np.int64)
    refused = np.zeros(LANES, dtype=np.bool_)
    stopping = np.zeros(LANES, dtype=np.bool_)
    segment = np.zeros(LANES, dtype=np.int64)
    vehicles = np.full(LANES, -1, dtype=np.int64)
    waiting = first
    for l in range(LANES):
        if waiting < stop:
            vehicles[l] = waiting
            traj_rows[waiting] = 0
            waiting += stride
        _init_lane(W, l, select(vehicles[l] >= 0, vehicles[l], first), segment, params,
                   plan_times_s, plan_left, plan_right, plan_rows, peak, exit_mode, dt_s,
                   overturn_roll_deg, vehicles[l] >= 0, model)
    running = True
    while running:
        advance_segments(W, segment, vehicles, plan_times_s, plan_left, plan_right, plan_rows, peak)
        derivative(W, model)
        record_events(W, dt_s)
        if record_every > 0:
            _record_trajectories(W, vehicles, record_every, n_states, traj, traj_rows)
        integrator_step(W, W_bits, dt_s, model, integrator, refused, segment, vehicles,
                        plan_times_s, plan_left, plan_right, plan_rows, peak)
        project(W, refused, model)
        _commit(W, dt_s, refused)
        finishing = False
        for l in range(LANES):
            finishing |= ((W[CONTROL.active * LANES + l] == 0.0) & (vehicles[l] >= 0)
                          & (W[CONTROL.diverged * LANES + l] == 0.0))
        if finishing:  # some lane stopped this step: check the state it ends in
            _events_of_final_states(W, dt_s, model, segment, vehicles, plan_times_s, plan_left,
                                    plan_right, plan_rows, peak, stopping)
        running = False
        for l in range(LANES):
            if W[CONTROL.active * LANES + l] == 0.0 and vehicles[l] >= 0:
                _finish_lane(W, l, out[vehicles[l]], n_states)
                vehicles[l] = -1
                if waiting < stop:
                    vehicles[l] = waiting
                    traj_rows[waiting] = 0
                    waiting += stride
                    _init_lane(W, l, vehicles[l], segment, params, plan_times_s, plan_left,
                               plan_right, plan_rows, peak, exit_mode, dt_s, overturn_roll_deg,
                               vehicles[l] >= 0, model)
            running = running or vehicles[l] >= 0


@njit(nogil=True, cache=True, **FAST)
def run_chunk(model, integrator, first, stop, stride, params, plan_times_s, plan_left,
              plan_right, plan_rows, peak, exit_mode, dt_s, overturn_roll_deg, record_every,
              out, traj, traj_rows, terrain_grid):
    """``_run_chunk`` (inlined here) compiled for the literal (model, integrator) pair,
    releasing the GIL so chunks run in parallel threads. ``run_batch`` compiles it for
    the literals; a call with plain ints is typed once, then Numba asks for them
    (``numba.literally``)."""
    numba.literally(model)
    numba.literally(integrator)
    _run_chunk(model, integrator, first, stop, stride, params, plan_times_s, plan_left,
               plan_right, plan_rows, peak, exit_mode, dt_s, overturn_roll_deg, record_every,
               out, traj, traj_rows, terrain_grid)


def run_batch(model, integrator, params, plan_times_s, plan_left, plan_right, plan_rows, peak,
              exit_mode, dt_s, overturn_roll_deg, record_every, out, traj, traj_rows, n_chunks,
              n_threads=1, terrain_grid=None):
    """Simulate a batch of vehicles: one summary row per vehicle into out, and trajectories.

    Parameters
    ----------
    model, integrator : int
        Codes of the registered model variant and integrator (``kernels.models``,
        ``kernels.integrators``); each pair compiles (and caches) once.
    params : (N, n_params) float64
        One parameter row per vehicle, in the variant's ``param_names`` order and units.
    plan_times_s, plan_left, plan_right : (N, P) float64
        Throttle plan tables: breakpoint times (s, from 0, increasing) and left/right
        throttle at each, as fractions of the peak; rows past ``plan_rows`` are ignored.
    plan_rows : (N,) int64
        Number of breakpoints of each plan (at least 2).
    peak : (N,) float64
        Peak throttle multiplying each plan's entries (the listing's ``speed``).
    exit_mode : (N,) int64
        ``layout.EXIT`` code of each vehicle.
    dt_s : float
        Step, s.
    overturn_roll_deg : float
        |roll| beyond which a vehicle counts as overturned, deg.
    record_every : int
        0: no trajectories. k > 0: record steps 0, k, 2k, ... and each vehicle's last
        step into traj (N, R, len(variant.trajectory_names)): time (s), the state at that
        time, and the throttles, motor torques (in*lbf) and tire normal forces (lbf) the
        derivative computed from it; traj_rows (N,) receives how many rows were written.
    out : (N, len(variant.result_names)) float64
        Receives the summaries.
    n_chunks : int
        Chunks the batch is dealt into (vehicle v to chunk v mod n_chunks, so a sorted
        batch spreads evenly), each through one lane block; at most one chunk per 16
        vehicles. A vehicle's row is the same whatever the chunking.
    n_threads : int
        Threads running the chunks (each chunk call releases the GIL).
    terrain_grid : (K,) float64 or None
        A heightfield the batch's lanes may drive on (``kernels.models.physical.layout
        .HEIGHTFIELD``: its header, then its heights), copied after each block's lane
        rows; None: none.
    """
    n = params.shape[0]
    terrain_grid = _NO_GRID if terrain_grid is None else np.ascontiguousarray(terrain_grid, dtype=np.float64)
    n_chunks = max(1, min((n + LANES - 1) // LANES, int(n_chunks)))
    arrays = (params, plan_times_s, plan_left, plan_right, plan_rows, peak, exit_mode)
    tail = (dt_s, overturn_roll_deg, record_every, out, traj, traj_rows, terrain_grid)
    runner = _compiled_chunk(model, integrator, arrays + tail)
    if runner is None:  # first call of this pair and these types: compile (or load) it,
        # for the literals at once (a call with plain ints would type it all once before
        # Numba asked for them)
        with _collector_relaxed(), remembered_compile_work():
            run_chunk.compile(_signature(model, integrator, arrays + tail))
        runner = _compiled_chunk(model, integrator, arrays + tail) or run_chunk

    def chunk(c):
        runner(model, integrator, c, n, n_chunks, *arrays, *tail)

    workers = max(1, min(int(n_threads), n_chunks))
    if workers == 1:
        for c in range(n_chunks):
            chunk(c)
        return
    # a thread pool rather than Numba's parallel=True: the same work, without compiling
    # a parfor (about 3 s of every cold start)
    with ThreadPoolExecutor(workers) as pool:
        for done in [pool.submit(chunk, c) for c in range(n_chunks)]:
            done.result()


_NO_GRID = np.zeros(0)


COMPILE_GC_THRESHOLDS = (100_000, 20, 20)
"""Python's garbage-collector thresholds while Numba compiles (the default is (700, 10,
10)). A compile builds millions of IR objects that live until it ends, so frequent
collections walk them again and again for little to free. Measured 2026-12-16, first
result from an empty cache: thesis 14.7 -> 12.8 s (peak 332 -> 367 MB), physical 43.5
-> 41.9 s (449 -> 567 MB); with the collector off, 13.0 s and 39.1 s but 450 and 815 MB."""


@contextmanager
def _collector_relaxed():
    """Collect garbage less often (``COMPILE_GC_THRESHOLDS``) for the duration."""
    before = gc.get_threshold()
    gc.set_threshold(*COMPILE_GC_THRESHOLDS)
    try:
        yield
    finally:
        gc.set_threshold(*before)


_COMPILED = {}
"""(model, integrator, argument types) -> run_chunk's compiled entry point."""


def _signature(model, integrator, arguments):
    """run_chunk's argument types for this pair (as literals) and these arguments."""
    return (types.literal(model), types.literal(integrator), types.int64, types.int64, types.int64,
            *(numba.typeof(a) for a in arguments))


def _compiled_chunk(model, integrator, arguments):
    """run_chunk's compiled entry point for this pair and these argument types, or None.

    Calling the dispatcher with plain ints costs about 4 ms a call (it types the call
    before asking for the literals); a search makes thousands of small calls, so the
    entry point found once is called directly.
    """
    kinds = tuple(numba.typeof(a) for a in arguments)
    key = (model, integrator, kinds)
    if key not in _COMPILED:
        wanted = _signature(model, integrator, arguments)
        for signature, compiled in run_chunk.overloads.items():
            if tuple(signature) == wanted:
                _COMPILED[key] = compiled.entry_point
                break
        else:
            return None
    return _COMPILED[key]


def run(model, integrator_name, params, plan_times_s, plan_left, plan_right, plan_rows, peak,
        exit_mode, dt_s, overturn_roll_deg, record_every=0, max_records=0, n_chunks=None,
        terrain_grid=None):
    """Run a packed batch with the named model variant and integrator (see ``run_batch``).

    Returns ``out`` (N, len(result_names)) and, with ``record_every`` > 0, ``traj``
    (N, max_records, len(trajectory_names)) and ``traj_rows`` (N,); otherwise those are
    empty. ``n_chunks`` defaults to ``chunks_for`` the current Numba threads.
    """
    entry = variant(model)
    method = integrator(integrator_name)
    n = params.shape[0]
    if params.ndim != 2 or params.shape[1] != len(entry.parameters):
        raise ValueError(f"params must be (N, {len(entry.parameters)}) for model {model!r}, "
                         f"got {params.shape}")
    out = np.full((n, len(entry.result_names)), np.nan)
    records = max_records if record_every > 0 else 0
    traj = np.full((n, records, len(entry.trajectory_names)), np.nan)
    traj_rows = np.zeros(n, dtype=np.int64)
    n_threads = numba.get_num_threads()
    if n_chunks is None:
        n_chunks = chunks_for(n_threads)
    run_batch(entry.code, method.code, params, plan_times_s, plan_left, plan_right, plan_rows,
              peak, exit_mode, float(dt_s), float(overturn_roll_deg), int(record_every), out,
              traj, traj_rows, int(n_chunks), n_threads, terrain_grid)
    return out, traj, traj_rows
