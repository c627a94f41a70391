"""SINS' cycle at the end of a control interval as one compiled call, where it can be.

:meth:`sins.cbr.learner.SinsLearner._cycle` is five steps (paper Algorithm 1): perceive,
judge the outcome, learn, retrieve, adapt. Each is a small compiled rule of its own
module — the perceiver's inputs (:mod:`sins.agent.perception`), the outcome rules
(:mod:`sins.cbr.outcome`), the history (:mod:`sins.cbr.history`), the learning rules
(:mod:`sins.cbr.learning`) — and called one by one from Python, the calls and the
Python between them cost several times their arithmetic (a cycle runs on a handful of
numbers). :func:`interval_end` calls the same rules, in the same order, from one
compiled function: it perceives and judges every interval, and goes on to learn,
retrieve and adapt when the interval needs nothing the compiled code does not do —

* the interval was good (or every interval is reinforced, ``reward: none``): the
  outputs on trial in it are kept or not and the case is reinforced (and extended), not
  explored (exploration draws from the learner's random stream, in Python);
* the best match is good enough, or the library is full: no case is created (a new
  case's outputs are random, in Python).

Otherwise it stops after judging, having changed nothing the rest of the cycle reads, and
the learner goes on in Python from there. The rules are the same functions whichever way,
so the numbers are the same bits (``tests/cbr/test_cycle_identity.py``).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from sins.agent.perception import J, _inputs
from sins.cbr.history import _write_twice
from sins.cbr.learning import _match_case, _reinforce_case
from sins.cbr.outcome import _stuck, _towards_goal

NOT_BEGUN = -1
""":func:`interval_end` judged nothing: the stuck rule's trial has not begun."""
JUDGED = 0
"""It perceived and judged the interval, and did nothing else."""
REINFORCED = 1
"""It also reinforced the case used (and extended it): retrieval is still to do."""
DONE = 2
"""It also retrieved a match and adapted: the cycle is over."""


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
    rewards: NDArray[np.float64],
    weights: NDArray[np.float64],
    settings: NDArray[np.float64],
    scale: NDArray[np.float64],
    found: NDArray[np.int64],
    floats: NDArray[np.float64],
    outputs: NDArray[np.float64],
    head: int,
    length: int,
    in_use: NDArray[np.float64],
    v_max: float,
    dt: float,
    learn: bool,
    n: int,
    q: int,
    n_cases: int,
    full: bool,
    on_trial: bool,
    trial_outputs: NDArray[np.float64],
    has_bar: bool,
    bar: float,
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

    Then, when ``learn`` (the learner learns and used case ``n`` at position ``q``), the
    library holds cases (``n_cases``) and the interval is good by ``settings`` =
    ``[good_threshold, reward_none, learning_rate, reward_rate, max_case_size, square]``
    (or every interval is reinforced): keep the outputs ``on_trial`` in the interval,
    ``trial_outputs``, as the case's if the interval was good and its reward beats
    ``bar`` (when it ``has_bar``: :func:`sins.cbr.exploration.accepts`); reinforce case ``n``
    (and its expected rewards ``rewards``, unless that holds no case; ``found[4]`` ←
    whether the interval was good, ``found[5]`` ← whether the case was extended);
    retrieve (``found[:4]`` ← ``[status, n, p, q]``, ``floats[1]`` ← the similarity);
    and, unless the scan failed or a case must be created (``q = -1``; the library is
    ``full`` or not), write the outputs of the match's position ``q`` clipped to [0, 1]
    into ``outputs[:K]`` and their physical values by ``scale`` = ``[low…, span…]`` into
    ``outputs[K:]``.

    Returns what it did: :data:`NOT_BEGUN`, :data:`JUDGED`, :data:`REINFORCED` or
    :data:`DONE`.
    """
    for k in range(in_use.shape[0]):
        association[J + k] = in_use[k]
    r = rows[0]
    _inputs(rows, high, goal, start, last, sums, steps, unit_step, association[None, :J])
    depth = buf.shape[0] // 2
    _write_twice(buf, head, head + depth, association)
    alpha, beta, window = rule[0], rule[1], int(rule[2])
    if window > 0 and filled[dst[0]] == 0:
        return NOT_BEGUN
    rho = floats[:1]
    _towards_goal(rows, goal, start, last, steps, contacts, v_max, dt, alpha, beta, rho)
    if window > 0:
        _stuck(rows, dst, goal, start, last, steps, contacts, v_max, dt, rule[3], rule[4],
               window, best, first, filled, anchor, stuck, rho)
    if not learn or n_cases == 0:
        return JUDGED
    reward = 1.0 - floats[0]
    good = contacts[r] == 0 and reward >= 1.0 - settings[0]
    if not (good or settings[1] != 0.0):
        return JUDGED
    if on_trial and good and (not has_bar or reward > bar):
        for k in range(trial_outputs.shape[0]):
            cases[n, q, J + k] = trial_outputs[k]
    two = settings[5]
    env = buf[head : head + depth]
    extended = _reinforce_case(cases, lengths, pred_used, pred_mean, pred_var, n, q, env,
                               length, weights, settings[2], int(settings[4]), rewards, reward,
                               settings[3], two)
    found[4] = 1 if good else 0
    found[5] = 1 if extended else 0
    status, best_n, p, next_q, sm = _match_case(cases, lengths, n_cases, match_used,
                                                match_mean, match_var, env, length, weights,
                                                True, full, two)
    if status != 0 or next_q < 0:
        return REINFORCED  # the match is left to the learner (its error, or a new case)
    found[0], found[1], found[2], found[3] = status, best_n, p, next_q
    floats[1] = sm
    k = outputs.shape[0] // 2
    for i in range(k):
        x = cases[best_n, next_q, J + i]
        u = 0.0 if x < 0.0 else 1.0 if x > 1.0 else x
        outputs[i] = u
        outputs[k + i] = scale[i] + u * scale[k + i]
    return DONE
