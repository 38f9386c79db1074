# Thesis figure 8.17 (8.2.6): steady cornering at 13 m/s and 30 deg of roll,
# sinusoidal road forcing of 5 mm peak amplitude beginning at t = 1 s, tuned
# to the front suspension pitch mode at 7.54 rad/s (1.2 Hz):
#   wavelength = 2 pi V / omega = 2 pi 13 / 7.54 = 10.833 m.
# (A single linearisation at this trim names the 7.46 rad/s mode 'weave':
# the cornering modes are coupled; the roll sweep and the bag analysis name
# it by continuation from upright, as front suspension pitch.)
# The road coordinate is the distance travelled by each contact (road.py,
# 'path'): the front contact starts at x = 1.54 m, so the undulation begins
# under it after 13 m, i.e. at t = 1 s, and reaches the rear 1.54 m later.
# The thesis shows about 40 s; the roll angle is held by the lean controller.
name: cornering_13_pitch
description: 30 deg cornering at 13 m/s over a 5 mm sinusoidal road tuned to the front suspension pitch mode (thesis fig. 8.17)
thesis: {figure: "8.17", forcing_rad_s: 7.54, amplitude_m: 0.005}
machine: sl2001
initial: {speed: 13.0, roll_deg: 30.0, kind: trim}
duration: 30.0
mode: lockstep
dt: 0.002
exchange_period: 0.01
controller:
  speed: {acceleration: 0.0}
  lean: {}                      # roll_ref: the trim's 30 deg
road: {type: sine, amplitude: 0.005, wavelength: 10.833, start: 14.54, coordinate: path}
