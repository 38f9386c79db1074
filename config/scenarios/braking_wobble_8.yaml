# Thesis figure 7.7: 2.5 m/s^2 deceleration from 8 m/s (the t1 of figure
# 7.5) with a steer angle offset of 0.0001 rad at the start; the wobble
# oscillation grows until about 1.9 m/s and decays after (t2 6.48 m/s,
# t3 1.9 m/s, t4 0.13 m/s).  Front-dominated braking (lambda = 0.9).
# The run starts in the quasi-steady braking state itself (initial.acceleration:
# the trim of thesis 7.2, torques split as the controller splits them), so the
# speed follows 8 - 2.5 t from t = 0 instead of a PI build-up of the braking.
# Below about 6 m/s SL2001 is unstable upright and the default lean gains do
# not stabilise it: watch the roll angle; the run stops at 1 m/s.
name: braking_wobble_8
description: 2.5 m/s^2 braking from 8 m/s with a 0.0001 rad steer offset (thesis fig. 7.7)
thesis: {figure: "7.7", deceleration_m_s2: 2.5, steer_offset_rad: 0.0001}
machine: sl2001
initial: {speed: 8.0, roll: 0.0, kind: straight, perturb: {steer: 0.0001}, acceleration: -2.5, brake_split: 0.9}
duration: 2.8
mode: lockstep
dt: 0.0002               # low speed: the slip "damper" J|vx|/(Cx r^2) is < 1 ms (compliant_contact.py)
exchange_period: 0.01
controller:
  speed: {acceleration: -2.5, brake_split: 0.9}
  lean: {roll_ref: 0.0}
road: {type: flat}
