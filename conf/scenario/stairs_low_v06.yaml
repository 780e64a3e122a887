# Not a paper row: the stairs of stairs_v06 with risers of 2-5 cm (the paper's are 10-20 cm),
# the easiest band of study=risers. Shows a policy stepping up and down stairs at all.
defaults: [scenario_schema, _self_]   # the schema: sparsevis/schema/
label: "Stairs, 2-5 cm risers (not in the paper), vx = 0.6, vy = 0"
terrain: stairs
vx: 0.6                 # m/s, fixed forward command (heading frame)
vy: 0.0                 # m/s, fixed lateral command (+ = left)
yaw_lead: null
goal: end
noise_std: 0.0
ablate: []
repetitions: 60
episode_length_s: 14.0  # s, as stairs_v06 (same course length)
terrain_params: {riser: [0.02, 0.05], tread: 0.30}
