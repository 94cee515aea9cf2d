# Paper V.B, Figs. 6-7: a 2100 N push lasting 0.002 s (4.2 N s) at t = 20 s on the right
# side of the torso, pointing left (+y), through the torso's centre of mass.
duration_s: 40.0
seed: 0
settle_time_s: 5.0
push:
  enabled: true
  time_s: 20.0
  impulse_Ns: 4.2
  duration_s: 0.002
  direction_deg: 90.0
