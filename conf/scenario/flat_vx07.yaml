# Table III (tab:success_rates): flat ground, vx = 0.7, vy = 0. No course: success = not falling in 10 s.
defaults: [scenario_schema, _self_]   # the schema: sparsevis/schema/
label: "Flat ground, vx = 0.7, vy = 0"
terrain: flat
vx: 0.7                 # m/s, fixed forward command (heading frame)
vy: 0.0                 # m/s, fixed lateral command (+ = left)
yaw_lead: null           # rad; psi_ref kept this far ahead of psi (null: psi_ref = initial yaw)
goal: end
noise_std: 0.0          # m, Gaussian ray noise sigma_n
ablate: []               # 1-based ray numbers forced to 0.1 m
repetitions: 60          # the paper: 60 repeated tests per task
episode_length_s: 10.0    # s
terrain_params: {}
