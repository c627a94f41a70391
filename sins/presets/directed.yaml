# The default learner with Learning Momentum's step inside its cases (not in the paper;
# `sins run --config directed`): every interval the installed gains are the matched
# case's plus the steps of the steady delta table for the intervals' situations, summed
# while the same case stays matched, and a good interval keeps them in the case; new
# cases keep the gains in use, and a case explores only after three bad intervals in a
# row. Chosen on development worlds, judged on others in benchmarks/momentum-steps.md
# (docs/design.md, "Learning Momentum's step in the cases").
version: 4
learner:
  kind: sins
  exploration: trial
  reward_prior: 1.0
  momentum: steady
  momentum_sum: case
  new_case_outputs: current
  explore_after: 3
