# Paper Fig. 4: swing time per step over 478 steps at alpha = 0.2 m (these defaults); run
# again with --set swing.alpha_m=0.3 for the second series. 478 steps at 5 steps/s take
# 96 s; the run is 100 s so that 478 steps fall after the 5 s settling.
duration_s: 101.0
seed: 0
settle_time_s: 5.0
parameters:
  swing:
    alpha_m: 0.2
