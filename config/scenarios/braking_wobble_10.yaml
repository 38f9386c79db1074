# Thesis figure 7.7 with a lead-in: 2.5 m/s^2 braking (90 % front) from
# 10 m/s, so that the braking state is established by the figure's t1 (8 m/s).
# A run cannot start on the quasi-steady braking state: it starts from
# constant-speed straight running and the PI speed loop builds the braking
# torque up over ~0.5 s (then overshoots the ramp: about -3 m/s^2 at
# 1-1.5 s).  braking_wobble_8 starts at t1 itself, where the frozen-time
# wobble is therefore still the constant-speed one (stable, -0.80 1/s).
# Steer offset 0.0001 rad at the start, as the thesis.  Analyse with
#   cycle-analysis markers out/braking_wobble_10 --every 0.05
# (frozen-time wobble unstable at 8 m/s, stable again below about 5.9 m/s;
# thesis t2 6.48 m/s; the recorded steer oscillation stops growing there).
name: braking_wobble_10
description: 2.5 m/s^2 braking from 10 to 1 m/s, 90 % front, 0.0001 rad steer offset (thesis fig. 7.7 with a lead-in)
thesis: {figure: "7.7", deceleration_m_s2: 2.5, brake_split: 0.9, steer_offset_rad: 0.0001, t1_speed_m_s: 8.0,
         t2_speed_m_s: 6.48, t3_speed_m_s: 1.9, t4_speed_m_s: 0.13}
machine: sl2001
initial: {speed: 10.0, roll: 0.0, kind: straight, perturb: {steer: 0.0001}}
duration: 3.6
mode: lockstep
dt: 0.0002               # low speed: the slip "damper" J|vx|/(Cx r^2) is < 1 ms (compliant_contact.py)
exchange_period: 0.01
controller:
  speed: {acceleration: -2.5, brake_split: 0.9}
  lean: {roll_ref: 0.0}
road: {type: flat}
