# Config root added to the search path of conf/evaluate.yaml (hydra.searchpath) only: it
# contributes the evaluation's options of the `policy` group (checkpoint, scripted) next to
# the training configs of conf/policy/ (perceptual, blind), so that `policy=scripted` is a
# group choice in `python -m sparsevis.evaluate`. Not a study (names starting with "_" are
# not listed as studies).
