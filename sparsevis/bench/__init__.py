"""Throughput benchmarks that print figures, with ratios against baselines measured in the
same run (never timed assertions in tests).

    python -m sparsevis.bench train     # the training loop taken apart, with its ceiling
    python -m sparsevis.bench train --backend warp [--device cuda]   # a short training on both backends
    python -m sparsevis.bench env       # the env alone against raw physics on its own states
    python -m sparsevis.bench env --backend warp [--device cuda]   # the Warp backend beside it
    python -m sparsevis.bench physics   # solver/contact options on the states training visits
    python -m sparsevis.bench compare --baseline TREE [--variant LABEL TREE OVERRIDES...]
"""
