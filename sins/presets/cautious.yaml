# The default learner made cautious for a navigator that starts from good gains
# (`sins run --config cautious --params ...`): new cases keep the gains in use,
# a case explores only after three bad intervals in a row, and explored gains replace
# a case's only when they beat what its own gains have earned. Measured in
# benchmarks/learning.md: close to the tuned fixed navigator when started from its
# gains, but it learns less from a poor start than the default (docs/design.md).
version: 4
learner:
  kind: sins
  exploration: trial
  reward_prior: 1.0
  new_case_outputs: current
  commit: better
  explore_after: 3
