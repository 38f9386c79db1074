name: braking_rear_18_to_8
description: 2.5 m/s^2 braking from 18 m/s, 10 % front (test, fig. 7.11)
machine: sl2001
initial: {speed: 18.0, roll: 0.0, kind: straight, perturb: {roll: 0.0005}}
duration: 4.0
mode: lockstep
dt: 0.002
exchange_period: 0.01
controller:
  speed: {acceleration: -2.5, brake_split: 0.1}
  lean: {roll_ref: 0.0}
road: {type: flat}
