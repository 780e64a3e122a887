# @package env
# Between the paper's fall test and legged_gym's (not the paper's; issue 13's A/B): the base
# and the hips still end the episode, a thigh on the terrain costs c_collision per thigh and
# step instead.  At 14-20 cm risers most falls are a hind thigh (the knee) on a stair edge,
# which ends the episode with discount 0, so a climb that brushes an edge teaches nothing;
# session 6's legged_gym arm, which made the hips non-fatal too, learned to rest a hip on
# the edge, so the hips stay fatal here.  Evaluation keeps the paper's fall test (a thigh
# contact is a fall), so this only changes what training learns from.
# Rejected by session 12's A/B (results/REPORT.md): at +6M frames it climbed 8-14 cm risers
# far less often than its control, its falls a fore thigh resting on a stair edge.
#   python -m sparsevis.train +contacts=thighs ...
termination:
  contact_bodies: [base, LF_HIP, RF_HIP, LH_HIP, RH_HIP]
reward:
  c_collision: -1.0
  collision_bodies: [LF_THIGH, RF_THIGH, LH_THIGH, RH_THIGH]
