# Table V (tab:success_unseen): ditches between 15 cm platforms, gaps 5-40 cm, vx = 0.6, sigma_n = 0.03 m. Course <= 9.3 m: 1.25 x 9.3 / 0.6 + 2 s.
defaults: [scenario_schema, _self_]   # the schema: sparsevis/schema/
label: "Ditches"
terrain: ditches
vx: 0.6                 # m/s, fixed forward command (heading frame)
vy: 0.0                 # m/s, fixed lateral command (+ = left)
yaw_lead: null           # rad; psi_ref kept this far ahead of psi (null: psi_ref = initial yaw)
goal: end
noise_std: 0.03          # m, Gaussian ray noise sigma_n
ablate: []               # 1-based ray numbers forced to 0.1 m
repetitions: 60          # the paper: 60 repeated tests per task
episode_length_s: 22.0    # s
terrain_params: {height: 0.15, gaps: [0.05, 0.10, 0.15, 0.20, 0.30, 0.40]}
