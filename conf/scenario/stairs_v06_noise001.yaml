# Table IV (tab:success_rates_noise): stairs, vx = 0.6, vy = 0, Gaussian ray noise sigma_n = 0.01 m. Length as stairs_v06.
defaults: [scenario_schema, _self_]   # the schema: sparsevis/schema/
label: "Stairs, vx = 0.6, vy = 0, sigma_n = 0.01 m"
terrain: stairs
vx: 0.6                 # m/s, fixed forward command (heading frame)
vy: 0.0                 # m/s, fixed lateral command (+ = left)
yaw_lead: null           # rad; psi_ref kept this far ahead of psi (null: psi_ref = initial yaw)
goal: end
noise_std: 0.01          # m, Gaussian ray noise sigma_n
ablate: []               # 1-based ray numbers forced to 0.1 m
repetitions: 60          # the paper: 60 repeated tests per task
episode_length_s: 14.0    # s
terrain_params: {riser: [0.10, 0.20], tread: 0.30}  # Sec. III: heights 10-20 cm; Sec. II-C: treads 30 cm
