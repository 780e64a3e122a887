# Table III (tab:success_rates): ramp, vx = 0.8, vy = 0. Length: course <= 6.5 m (goal line), 1.25 x 6.5 m / 0.8 m/s + 2 s, rounded up.
defaults: [scenario_schema, _self_]   # the schema: sparsevis/schema/
label: "Ramp, vx = 0.8, vy = 0"
terrain: ramp
vx: 0.8                 # m/s, fixed forward command (heading frame)
vy: 0.0                 # m/s, fixed lateral command (+ = left)
yaw_lead: null           # rad; psi_ref kept this far ahead of psi (null: psi_ref = initial yaw)
goal: end
noise_std: 0.0          # m, Gaussian ray noise sigma_n
ablate: []               # 1-based ray numbers forced to 0.1 m
repetitions: 60          # the paper: 60 repeated tests per task
episode_length_s: 13.0    # s
terrain_params: {slope_deg: [5.0, 11.0]}  # Sec. III: slopes 5-11 deg
