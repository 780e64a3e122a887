#!/usr/bin/env bash
# The stairs campaign (issues 13 and 27) on one axis: study=risers of each run's snapshots, each run offset
# by the frames of the run it started from (from the session-8 recipe's start). Extra arguments
# go to sparsevis.evaluation.curves (e.g. --overwrite).
cd "$(dirname "$0")/.."
E=results/eval
P=(); L=(); O=()
add() { local label=$1 off=$2; shift 2; for d in "$@"; do [ -f $d/summary.json ] && { P+=($d); L+=("$label"); O+=($off); }; done; }
add "recipe (session 8), fixed rate" 0 $E/ab_sinking/reach_paper_probs/frames_*/risers $E/ab_reach_paper_course/reach_paper_probs/frames_*/risers
add "fixed rate, from its 16M" 16e6 $E/ab_thighs/control/frames_*/risers
add "desired_kl=0.01, from its 16M (adopted)" 16e6 $E/ab_kl/kl/frames_*/risers
add "desired_kl, from kl's 15M" 31e6 $E/ab_revisit/control/frames_*/risers
add "desired_kl + revisit_fraction=0.2, from kl's 15M (adopted: the line)" 31e6 $E/ab_revisit/revisit/frames_*/risers
add "+ algo.symmetry=augment, from the line's 11.78M" 31e6 $E/ab_sym15/augment/frames_*/risers
add "+ feet_stumble=legged_gym, from the line's 18M" 31e6 $E/ab_stumble/stumble/frames_*/risers
add "+ feet_clearance=swing, from the line's 35.91M" 31e6 $E/ab_clear/clearance/frames_*/risers
add "+ teacher=privileged, from the line's 44M" 31e6 $E/ab_teacher/teacher/frames_*/risers
python -m sparsevis.evaluation.curves "${P[@]}" --labels "${L[@]}" --offsets "${O[@]}" --out $E/campaign_curves/plot "$@"
