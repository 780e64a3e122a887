"""Helpers of the evaluation tests, in a module of its own name: ``from conftest import``
picked up another folder's conftest when several test folders ran in one session."""

# Few, short episodes: the harness, not the policy, is under test.
SMALL = ["repetitions=3", "episode_length_s=1.5", "plot_opts.width=640", "plot_opts.height=480", "plot_opts.dpi=80"]
