# Nonlinear counterpart of steering_damper.yaml: at each steering-damper
# setting and speed, 200 runs from straight running with a random initial
# roll (sd 0.01 rad), stepped together in the batched C stepper; records
# the distributions of peak roll and steer and of the roll-rate decay rate.
name: steering_damper_runs
machine: sl2001
grid:
  Cp_str: [3.7, 7.4, 11.1]                   # N m s/rad, nominal 7.4 (thesis ch. 8)
speeds: [13, 40]
rolls_deg: [0]
compute: [ensemble]
ensemble: {count: 200, duration: 3.0, perturb: {roll: 0.01, steer_rate: 0.05}, seed: 1}
