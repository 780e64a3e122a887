# Table V (tab:success_unseen): alternating stairs, first block only (goal first_block), vx = 0.6, sigma_n = 0.03 m. First block <= 6.08 m: 1.25 x 6.08 / 0.6 + 2 s.
defaults: [scenario_schema, _self_]   # the schema: sparsevis/schema/
label: "Alternating stairs (first block)"
terrain: alternating_stairs
vx: 0.6                 # m/s, fixed forward command (heading frame)
vy: 0.0                 # m/s, fixed lateral command (+ = left)
yaw_lead: null           # rad; psi_ref kept this far ahead of psi (null: psi_ref = initial yaw)
goal: first_block
noise_std: 0.03          # m, Gaussian ray noise sigma_n
ablate: []               # 1-based ray numbers forced to 0.1 m
repetitions: 60          # the paper: 60 repeated tests per task
episode_length_s: 15.0    # s
terrain_params: {tread: [0.20, 0.55]}
