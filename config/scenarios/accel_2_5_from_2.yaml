# Thesis figure 7.4 from below the weave's stability boundary: 2.5 m/s^2
# acceleration (rear drive, thesis 5.1.2) from 2 m/s, where SL2001's
# frozen-time weave is unstable (+3.1 1/s), through its crossing (thesis t2,
# 7.85 m/s) to the thesis's t3, 17.75 m/s.  The thesis starts at 0.25 m/s
# with a 0.1 rad steer offset; with that offset, or from 0.25 m/s, the PID
# lean controller does not hold the machine (see accel_2_5.yaml).  From
# 2 m/s with a 0.001 rad offset it does: the weave oscillation builds up to
# about 1 deg of roll and dies out after the crossing.  Analyse with
#   cycle-analysis markers out/accel_2_5_from_2 --modes weave
name: accel_2_5_from_2
description: 2.5 m/s^2 acceleration from 2 to 17.75 m/s with a 0.001 rad steer offset (thesis fig. 7.4, t1 -> t3)
thesis: {figure: "7.4", acceleration_m_s2: 2.5, steer_offset_rad: 0.001, t2_speed_m_s: 7.85, t3_speed_m_s: 17.75}
machine: sl2001
initial: {speed: 2.0, roll: 0.0, kind: straight, perturb: {steer: 0.001}}
duration: 6.3
mode: lockstep
dt: 0.0005               # low speed: the longitudinal slip is stiff (compliant_contact.py)
exchange_period: 0.01
controller:
  speed: {acceleration: 2.5}
  lean: {roll_ref: 0.0}
road: {type: flat}
