"""Average a run's snapshots into one policy file (stochastic weight averaging over snapshots:
Izmailov et al. 2018), to read whether the average of a line's oscillating snapshots climbs
better than each of them.

    python scripts/average_policies.py results/training/X/checkpoints/frames_00{54,57,60}000000.pt \\
        --out runs/avg/X_54_57_60.pt
    python -m sparsevis.evaluate checkpoint=runs/avg/X_54_57_60.pt study=risers repetitions=30

The networks' tensors are averaged element-wise (``sparsevis.policy.average_payloads``), the
configs must be the same, the meta is the last snapshot's with ``averaged_from``. An existing
``--out`` is refused unless ``--overwrite``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")  # averaging renders nothing: no GLFW warning without a display

from sparsevis.checkpoint import load_checked, save_checked  # noqa: E402
from sparsevis.policy import average_payloads, load_policy  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python scripts/average_policies.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("policies", nargs="+", help="two or more policy files (snapshots) of one run")
    parser.add_argument("--out", required=True, help="the policy file to write")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    args = parser.parse_args(argv)
    out = Path(args.out)
    if out.exists() and not args.overwrite:
        print(f"average_policies: error: --out {out} exists (--overwrite replaces it)", file=sys.stderr)
        return 2
    try:
        missing = [p for p in args.policies if not Path(p).is_file()]
        if missing:
            raise FileNotFoundError(f"{missing[0]!r} is not a file")
        averaged = average_payloads([load_checked(p) for p in args.policies], args.policies)
    except (FileNotFoundError, ValueError) as err:
        print(f"average_policies: error: {err}", file=sys.stderr)
        return 2
    out.parent.mkdir(parents=True, exist_ok=True)
    save_checked(averaged, out)
    load_policy(out)  # it loads as any policy file
    print(f"wrote {out}: the mean of {len(args.policies)} policies")
    return 0


if __name__ == "__main__":
    sys.exit(main())
