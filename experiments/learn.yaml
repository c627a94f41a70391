# Does SINS learn? One cell: the default learner on the 15 % world, 8 independent learners
# x 30 trials (240 trials; about 15 s on 2 idle cores, 50 s at load 10). One learner's
# curve is mostly noise; the median over the learners, with its interquartile range, is the
# learning curve (`make demo` runs these two commands):
#   sins sweep experiments/learn.yaml --out out/learn && sins analyze out/learn
version: 2
worlds:
  - ../worlds/clutter15.yaml
learners: 8
trials: 30
seed: 0
time_limit: 300
