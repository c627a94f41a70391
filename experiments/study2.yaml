# Study 2 (paper 5.7): input representation × adaptation method on the 15 % world.
version: 2
worlds:
  - ../worlds/clutter15.yaml
factors:
  learner.representation: [high, low]
  learner.adaptation: [stochastic, select-best]
learners: 5
trials: 30
seed: 1
time_limit: 300
