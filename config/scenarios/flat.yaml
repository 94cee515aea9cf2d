# Paper section V.A: 300 s of stepping on flat ground, no disturbance.
duration_s: 300.0
seed: 0
settle_time_s: 5.0
