"""SINS' cycle at the end of a control interval as one compiled call.

:meth:`sins.cbr.learner.SinsLearner._cycle` is five steps (paper Algorithm 1): perceive,
judge the outcome, learn, retrieve, adapt. Each is a small compiled rule of its own
module — the perceiver's inputs (:mod:`sins.agent.perception`), the outcome rules
(:mod:`sins.cbr.outcome`), the history (:mod:`sins.cbr.history`), the learning rules
(:mod:`sins.cbr.learning`) — and called one by one from Python, the calls and the
Python between them cost several times their arithmetic (a cycle runs on a handful of
numbers). :func:`interval_end` calls the same rules, in the same order, from one
compiled function: perceive and judge; reinforce (and extend) the case after a good
interval, or count a bad one and explore; retrieve, creating a case for a poor match;
install the outputs (with ``learner.momentum``, plus Learning Momentum's step). Its
draws (exploration, a new case's outputs, a step) are the learner's stream taken ahead
(:class:`sins.cbr.stream.Uniforms`), in the order the Python steps take them.

It leaves to the learner only what is rare: the library's first case (an empty library
before the first cycle of a learner) and a retrieval that fails (the learner raises the
scan's error). The rules are the same functions whichever way, so the numbers are the
same bits (``tests/cbr/test_cycle_compiled.py``, ``tests/cbr/test_cycle_identity.py``).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.perception import J, _inputs
from sins.cbr.history import _write_twice
from sins.cbr.learning import (
    _choose,
    _match_case,
    _mix,
    _reinforce_case,
    _table_value,
    _update_rewards,
    _update_stats,
)
from sins.cbr.outcome import _stuck_towards_goal, _towards_goal

NOT_BEGUN = -1
""":func:`interval_end` judged nothing: the stuck rule's trial has not begun."""
JUDGED = 0
"""It perceived and judged the interval, and did nothing else (the library is empty)."""
LEARNED = 1
"""It also learned on the interval; the retrieval failed (the learner raises its error)."""
DONE = 2
"""It also retrieved a match (or created a case) and adapted: the cycle is over."""

# What interval_end says in its ``found`` (int64) array
STATUS, CASE, POSITION, INSTALLED = 0, 1, 2, 3
"""The retrieval's status and match ``(n, p, q)``."""
LEARNT = 4
"""What the interval taught: :data:`NOTHING`, :data:`REINFORCE` or :data:`BAD`."""
EXTENDED, EXPLORED, ON_TRIAL, CREATED = 5, 6, 7, 8
"""Whether the case was extended, outputs explored, they are on trial, a case created."""
BAD_RUN, BAD_CASE, DRAWN = 9, 10, 11
"""The bad intervals in a row of case ``BAD_CASE``; the draws' next index."""
SUMMING = 12
"""``momentum_sum: case``: the case the summed steps belong to (-1: none)."""
FOUND = 13
"""The length of ``found``."""
NOTHING, REINFORCE, BAD = 0, 1, 2

# ... and in its ``settings`` (float64) array
GOOD_THRESHOLD, REWARD_NONE, LEARNING_RATE, REWARD_RATE, MAX_CASE_SIZE, SQUARE = range(6)
EXPLORE_AFTER, METHOD, TEMPERATURE, PLACE_ON_TRIAL, COMMIT_BETTER = range(6, 11)
NEW_RANDOM, REWARD_PRIOR = 11, 12
MOVEMENT_THRESHOLD, PROGRESS_THRESHOLD, OBSTACLE_THRESHOLD, SUM_PER_CASE = range(13, 17)
"""``momentum``: how an interval's situation is read (Learning Momentum's thresholds,
:class:`sins.momentum.settings.MomentumSettings`), and whether its steps add up while one
case stays matched."""
SETTINGS = 17
"""The length of ``settings``."""


@numba.njit(cache=True, boundscheck=True)
def interval_end(
    rows: NDArray[np.intp],
    high: NDArray[np.bool_],
    goal: NDArray[np.float64],
    start: NDArray[np.float64],
    last: NDArray[np.float64],
    sums: NDArray[np.float64],
    steps: NDArray[np.int64],
    unit_step: NDArray[np.float64],
    contacts: NDArray[np.int64],
    buf: NDArray[np.float64],
    association: NDArray[np.float64],
    rule: NDArray[np.float64],
    dst: NDArray[np.intp],
    best: NDArray[np.float64],
    first: NDArray[np.int64],
    filled: NDArray[np.int64],
    anchor: NDArray[np.float64],
    stuck: NDArray[np.bool_],
    cases: NDArray[np.float64],
    lengths: NDArray[np.int64],
    pred_used: NDArray[np.int64],
    pred_mean: NDArray[np.float64],
    pred_var: NDArray[np.float64],
    match_used: NDArray[np.int64],
    match_mean: NDArray[np.float64],
    match_var: NDArray[np.float64],
    table: NDArray[np.float64],
    rewards: NDArray[np.float64],
    weights: NDArray[np.float64],
    settings: NDArray[np.float64],
    scale: NDArray[np.float64],
    uniforms: NDArray[np.float64],
    found: NDArray[np.int64],
    floats: NDArray[np.float64],
    outputs: NDArray[np.float64],
    explored: NDArray[np.float64],
    momentum: NDArray[np.float64],
    summed: NDArray[np.float64],
    head: int,
    length: int,
    in_use: NDArray[np.float64],
    v_max: float,
    dt: float,
    learning: bool,
    n: int,
    q: int,
    n_cases: int,
    full: bool,
    on_trial: bool,
    trial_outputs: NDArray[np.float64],
    has_bar: bool,
    bar: float,
    bad_run: int,
    bad_case: int,
    drawn: int,
    summing: int,
) -> int:  # pragma: no cover - compiled
    """The end of one learner's control interval (the module docstring): the arrays
    first, each the same object every interval of a trial; then what changes.

    Perceive: the inputs of interval ``rows[0]`` of the perception arrays (``high`` …
    ``unit_step``) and the outputs ``in_use`` into ``association``, and it as the
    history's newest row ``head`` of the mirrored ring ``buf`` (the caller has moved
    ``head`` and ``length``: :meth:`sins.cbr.history.History.advance`). Judge: ρ into
    ``floats[0]`` by the outcome rule ``rule`` = ``[alpha, beta, window, stuck_alpha,
    stuck_beta]`` at ``v_max`` and steps of ``dt`` (``window`` 0: towards the goal
    alone; else the stuck rule's state ``best`` … ``stuck`` of trial ``dst[0]``), with
    the interval's bumps ``contacts[rows[0]]``.

    Learn, when ``learning`` and the interval was directed by case ``n`` at position
    ``q`` (``n`` ≥ 0), by the ``settings`` (their indices are this module's constants):
    after a good interval (or any, ``reward: none``), keep the outputs ``on_trial``,
    ``trial_outputs``, as the case's if they beat ``bar`` (when it ``has_bar``:
    :func:`sins.cbr.exploration.accepts`) and reinforce the case (its expected rewards
    too, when ``rewards`` holds tables: the library's ``table`` with external rewards);
    after a bad one, update its expected rewards and count it (``bad_run`` bad intervals
    in a row of case ``bad_case`` before it), and explore once the run is long enough:
    new outputs into ``explored``, into the case or on trial, with the expected reward
    of the case's own outputs as the trial's bar in ``floats[2]`` (commit: better).

    Retrieve among the library's ``n_cases`` cases (the library is ``full`` or not; the
    statistics change only when ``learning``), creating a case for a poor match; install
    the outputs on trial, or those of the match's position ``q``, clipped to [0, 1] into
    ``outputs[:K]`` and their physical values by ``scale`` = ``[low…, span…]`` into
    ``outputs[K:]`` — with ``momentum`` (a delta table ``(4, K, 2)`` in the order of
    :class:`sins.momentum.situation.Situation`; ``(0, K, 2)``: off), plus one step of the
    row of the interval's situation or (``settings[SUM_PER_CASE]``) the steps ``summed``
    while case ``summing`` has stayed matched. The draws are ``uniforms[drawn:]``, enough
    for one cycle. What it did goes into ``found`` (the indices of this module's
    constants) and ``floats[1]`` (the match's similarity).

    Returns :data:`NOT_BEGUN`, :data:`JUDGED`, :data:`LEARNED` or :data:`DONE`.
    """
    for k in range(in_use.shape[0]):
        association[J + k] = in_use[k]
    r = rows[0]
    _inputs(rows, high, goal, start, last, sums, steps, unit_step, association[None, :J])
    depth = buf.shape[0] // 2
    _write_twice(buf, head, head + depth, association)
    alpha, beta, window = rule[0], rule[1], int(rule[2])
    rho = floats[:1]
    if window == 0:
        _towards_goal(rows, goal, start, last, steps, contacts, v_max, dt, alpha, beta, rho)
    elif not _stuck_towards_goal(rows, dst, goal, start, last, steps, contacts, v_max, dt,
                                 alpha, beta, rule[3], rule[4], window, best, first, filled,
                                 anchor, stuck, rho):
        return NOT_BEGUN
    if n_cases == 0:
        return JUDGED
    for i in range(LEARNT, FOUND):
        found[i] = 0
    found[SUMMING] = summing
    two = settings[SQUARE]
    env = buf[head : head + depth]
    k_out = outputs.shape[0] // 2
    placed = False
    if learning and n >= 0:
        reward = 1.0 - floats[0]
        good = contacts[r] == 0 and reward >= 1.0 - settings[GOOD_THRESHOLD]
        if good or settings[REWARD_NONE] != 0.0:
            if on_trial and good and (not has_bar or reward > bar):
                for k in range(trial_outputs.shape[0]):
                    cases[n, q, J + k] = trial_outputs[k]
            extended = _reinforce_case(cases, lengths, pred_used, pred_mean, pred_var, n, q,
                                       env, length, weights, settings[LEARNING_RATE],
                                       int(settings[MAX_CASE_SIZE]), rewards, reward,
                                       settings[REWARD_RATE], two)
            found[LEARNT] = REINFORCE
            found[EXTENDED] = 1 if extended else 0
            bad_run = 0
        else:
            if rewards.shape[0] > 0:
                _update_rewards(rewards[n, 0], env[0, J:], reward, settings[REWARD_RATE])
            found[LEARNT] = BAD
            bad_run = bad_run + 1 if bad_case == n else 1
            bad_case = n
            if bad_run >= settings[EXPLORE_AFTER]:
                chosen = np.empty(k_out)
                drawn = _choose(table[n, 0], int(settings[METHOD]), settings[TEMPERATURE],
                                uniforms, drawn, chosen)
                new = _mix(cases[n, q, J:], floats[0], chosen)
                if settings[COMMIT_BETTER] != 0.0:
                    floats[2] = _table_value(table[n, 0], cases[n, q, J:])
                if settings[PLACE_ON_TRIAL] != 0.0:
                    placed = True
                    for k in range(k_out):
                        explored[k] = new[k]
                else:
                    for k in range(k_out):
                        cases[n, q, J + k] = new[k]
                found[EXPLORED] = 1
                found[ON_TRIAL] = 1 if placed else 0
    found[BAD_RUN], found[BAD_CASE], found[DRAWN] = bad_run, bad_case, drawn
    status, best_n, p, next_q, sm = _match_case(cases, lengths, n_cases, match_used,
                                                match_mean, match_var, env, length, weights,
                                                learning, full, two)
    if status != 0:
        return LEARNED  # the learner raises the scan's error
    if next_q < 0:  # a poor match: a new case, the association and one to recommend
        best_n, p, next_q, sm = n_cases, 0, 1, 0.0
        c = cases[best_n]
        for d in range(c.shape[1]):
            c[0, d] = c[1, d] = env[0, d]
        if settings[NEW_RANDOM] != 0.0:
            for k in range(k_out):
                c[1, J + k] = uniforms[drawn + k]
            drawn += k_out
        c[2:] = 0.0
        lengths[best_n] = 2
        pred_used[best_n] = 0
        pred_mean[best_n] = pred_var[best_n] = 0.0
        table[best_n] = settings[REWARD_PRIOR]
        match_used[best_n], match_mean[best_n], match_var[best_n] = _update_stats(
            0, 0.0, 0.0, 0.0, two)
        found[CREATED] = 1
        found[DRAWN] = drawn
    found[STATUS], found[CASE], found[POSITION], found[INSTALLED] = status, best_n, p, next_q
    floats[1] = sm
    source = explored if placed else cases[best_n, next_q, J:]
    for i in range(k_out):
        x = source[i]
        outputs[i] = 0.0 if x < 0.0 else 1.0 if x > 1.0 else x
    if momentum.shape[0] > 0:
        _step(momentum, association, settings, uniforms, drawn, summed, summing, best_n,
              outputs, k_out)
        found[DRAWN] = drawn + k_out
        if settings[SUM_PER_CASE] != 0.0:
            found[SUMMING] = best_n
    for i in range(k_out):
        outputs[k_out + i] = scale[i] + outputs[i] * scale[k_out + i]
    return DONE


@numba.njit(cache=True, boundscheck=True)
def _step(
    momentum: NDArray[np.float64],
    association: NDArray[np.float64],
    settings: NDArray[np.float64],
    uniforms: NDArray[np.float64],
    drawn: int,
    summed: NDArray[np.float64],
    summing: int,
    case: int,
    outputs: NDArray[np.float64],
    k_out: int,
) -> None:  # pragma: no cover - compiled
    """Learning Momentum's step inside the cases (``learner.momentum``): the outputs
    ``outputs[:k_out]`` plus one draw ``uniforms[drawn:]`` from the delta table's row for
    the interval's situation — or plus the steps ``summed`` (in place) while ``case`` is
    the case ``summing`` they belong to, from zero again when it is not — clipped to
    [0, 1]; the Python cycle (:meth:`sins.cbr.learner.SinsLearner._adapt`) calls it too.
    The draw is :func:`sins.momentum.rules.step`'s arithmetic; the situation is
    :func:`sins.momentum.situation.interval_situation`'s: on the interval's Relative-Motion,
    Motion-Towards-Goal (as progress in [-1, 1]) and Obstacle-Density."""
    density, movement, towards = association[0], association[2], association[3]
    if movement < settings[MOVEMENT_THRESHOLD]:
        row = momentum[0]  # no movement
    elif 2.0 * towards - 1.0 > settings[PROGRESS_THRESHOLD]:
        row = momentum[1]  # progress
    elif density > settings[OBSTACLE_THRESHOLD]:
        row = momentum[2]  # blocked
    else:
        row = momentum[3]  # open
    per_case = settings[SUM_PER_CASE] != 0.0
    if per_case and case != summing:
        for k in range(k_out):
            summed[k] = 0.0
    for k in range(k_out):
        low = row[k, 0]
        change = low + uniforms[drawn + k] * (row[k, 1] - low)
        if per_case:
            total = summed[k] + change
            change = -1.0 if total < -1.0 else 1.0 if total > 1.0 else total
            summed[k] = change
        x = outputs[k] + change
        outputs[k] = 0.0 if x < 0.0 else 1.0 if x > 1.0 else x


# A learner's state while the batched engine runs its cycles (sins.engine.cycles): what
# SinsLearner keeps in Python attributes between cycles, in its ``ints`` (int64) ...
HEAD, LENGTH, MATCH_N, MATCH_P, MATCH_Q, ON_TRIAL_NOW, TRIAL_N, TRIAL_P, TRIAL_Q = range(9)
"""The history's newest row and length; the match in use; the outputs on trial and their
match."""
TRIAL_BAR, STATE_BAD_RUN, STATE_BAD_CASE, STATE_DRAWN, N_CASES, MAX_CASES = range(9, 15)
"""Whether the trial has a bar; the bad run; the next draw; the library's cases."""
LEARNING, PER_CYCLE, BETTER, STATE_SUMMING, NEW_OUTPUTS = range(15, 20)
"""Whether it learns; the draws a cycle may take; whether a trial's bar is the case's
value (commit: better); the case of the summed steps (``momentum_sum: case``); the cycles
that installed outputs since the state was packed."""
COUNT_CYCLES, COUNT_GOOD, COUNT_BAD, COUNT_CREATED = range(20, 24)
COUNT_EXTENDED, COUNT_REINFORCED, COUNT_EXPLORED = range(24, 27)
"""What the cycles since the state was packed did (:class:`sins.cbr.learner.CycleStats`)."""
INTS = 27
"""The length of ``ints``."""
# ... and its ``reals`` (float64)
MATCH_SM, TRIAL_SM, BAR, V_MAX, DT = range(5)
REALS = 5
"""The length of ``reals``."""

SKIPPED = -2
""":func:`interval_ends` left the lane's cycle to the learner (an empty library, or too
few draws left in its block): nothing of it was touched."""


@numba.njit(cache=True, boundscheck=True)
def interval_ends(
    due: NDArray[np.intp],
    packed: NDArray[np.bool_],
    slots: Any,
    lanes: NDArray[np.intp],
    high: NDArray[np.bool_],
    goal: NDArray[np.float64],
    start: NDArray[np.float64],
    last: NDArray[np.float64],
    sums: NDArray[np.float64],
    steps: NDArray[np.int64],
    unit_step: NDArray[np.float64],
    contacts: NDArray[np.int64],
    gains: NDArray[np.float64],
    persistence: NDArray[np.float64],
    status: NDArray[np.int64],
) -> int:  # pragma: no cover - compiled
    """:func:`interval_end` of every ``packed`` lane in ``due``, with what the learner
    does around it (:meth:`sins.cbr.learner.SinsLearner._compiled`), in one call: the
    batched engine's cycles. ``slots[lane]`` is the lane's learner as
    :meth:`~sins.cbr.learner.SinsLearner.lockstep_slot` packs it — its arrays in
    :func:`interval_end`'s order, the outputs in use, the outputs on trial, and its state
    ``ints`` and ``reals`` (this module's constants); the perception arrays ``high`` …
    ``contacts`` are the engine's, shared by every lane, the lane's row of them
    ``lanes[lane]`` (``arange``). The installed gains go
    into ``gains[lane]`` and ``persistence[lane]``, what became of each cycle into
    ``status[i]``: :data:`DONE`, :data:`SKIPPED` (not packed, or left to the learner) or
    :func:`interval_end`'s other codes (the learner raises their errors). Returns how many
    are not :data:`DONE`."""
    left = 0
    for i in range(due.shape[0]):
        lane = due[i]
        if not packed[lane]:
            status[i] = SKIPPED
            left += 1
            continue
        (buf, association, rule, dst, best, first, filled, anchor, stuck, cases, lengths,
         pred_used, pred_mean, pred_var, match_used, match_mean, match_var, table, rewards,
         weights, settings, scale, uniforms, found, floats, outs, explored, momentum, summed,
         in_use, trial_outputs, ints, reals) = slots[lane]
        rows = lanes[lane : lane + 1]
        if ints[N_CASES] == 0 or uniforms.shape[0] - ints[STATE_DRAWN] < ints[PER_CYCLE]:
            status[i] = SKIPPED
            left += 1
            continue
        depth = buf.shape[0] // 2
        head = ints[HEAD] - 1
        if head < 0:
            head += depth
        length = min(ints[LENGTH] + 1, depth)
        ints[HEAD], ints[LENGTH] = head, length
        ints[COUNT_CYCLES] += 1
        on_trial = ints[ON_TRIAL_NOW] != 0
        ints[ON_TRIAL_NOW] = 0  # the trial is judged now
        if on_trial:
            n, p, q, sm = ints[TRIAL_N], ints[TRIAL_P], ints[TRIAL_Q], reals[TRIAL_SM]
        else:
            n, p, q, sm = ints[MATCH_N], ints[MATCH_P], ints[MATCH_Q], reals[MATCH_SM]
        has_bar = on_trial and ints[TRIAL_BAR] != 0
        bar = reals[BAR] if has_bar else 0.0
        tried = trial_outputs if on_trial else in_use
        n_cases = ints[N_CASES]
        full = n_cases >= ints[MAX_CASES]
        learning = ints[LEARNING] != 0
        done = interval_end(
            rows, high, goal, start, last, sums, steps, unit_step, contacts, buf,
            association, rule, dst, best, first, filled, anchor, stuck, cases, lengths,
            pred_used, pred_mean, pred_var, match_used, match_mean, match_var, table,
            rewards, weights, settings, scale, uniforms, found, floats, outs, explored,
            momentum, summed, head, length, in_use, reals[V_MAX], reals[DT], learning, n, q,
            n_cases, full, on_trial, tried, has_bar, bar, ints[STATE_BAD_RUN],
            ints[STATE_BAD_CASE], ints[STATE_DRAWN], ints[STATE_SUMMING],
        )
        status[i] = done
        if done != DONE:
            left += 1
        if done != DONE and done != LEARNED:
            continue
        ints[STATE_BAD_RUN] = found[BAD_RUN]
        ints[STATE_BAD_CASE] = found[BAD_CASE]
        ints[STATE_DRAWN] = found[DRAWN]
        ints[STATE_SUMMING] = found[SUMMING]
        if found[LEARNT] == REINFORCE:
            ints[COUNT_GOOD] += 1
            ints[COUNT_REINFORCED] += 1
            ints[COUNT_EXTENDED] += found[EXTENDED]
        elif found[LEARNT] == BAD:
            ints[COUNT_BAD] += 1
            ints[COUNT_EXPLORED] += found[EXPLORED]
        if found[ON_TRIAL] != 0:  # the explored outputs on trial, for the match just used
            ints[ON_TRIAL_NOW] = 1
            ints[TRIAL_N], ints[TRIAL_P], ints[TRIAL_Q], reals[TRIAL_SM] = n, p, q, sm
            for k in range(trial_outputs.shape[0]):
                trial_outputs[k] = explored[k]
            ints[TRIAL_BAR] = ints[BETTER]
            reals[BAR] = floats[2]
        if done != DONE:
            continue
        if found[CREATED] != 0:
            ints[N_CASES] += 1
            ints[COUNT_CREATED] += 1
        ints[MATCH_N], ints[MATCH_P], ints[MATCH_Q] = found[CASE], found[POSITION], found[INSTALLED]
        reals[MATCH_SM] = floats[1]
        ints[NEW_OUTPUTS] += 1
        k_out = in_use.shape[0]
        for k in range(k_out):
            in_use[k] = outs[k]
        for k in range(3):
            gains[lane, k] = outs[k_out + k]
        persistence[lane] = outs[k_out + 3]
    return left
