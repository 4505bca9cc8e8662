"""Make a shipped checkpoint from a training run's snapshot and its validation selection.

The shipped file is the snapshot's weights with two more metadata entries: ``recipe`` (the run's
``config.json``: training, environment, observation and network settings, training and
validation maps) and ``selection`` (what ``select_checkpoint.py --json`` reported for the chosen
snapshot, and a line naming the validation maps). Nothing else changes: the file loads and decides
exactly as the snapshot does (tested).

    python benchmarks/ship_checkpoint.py --selection runs/g/select_sighted.json \
        --validation "classic val (seed 4), ... 20 trials" \
        --out quadgsl/search/checkpoints/dqn_generalist.pt

``--selection`` is the file holding ``select_checkpoint.py --json``'s output (its last line); the
snapshot shipped is its ``best``, and the run folder is the snapshot's. ``--out`` is written
atomically; an existing file is replaced only with ``--force``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def shipped_payload(selection: dict[str, Any], validation: str) -> dict[str, Any]:
    """The snapshot chosen in ``selection`` (``select_checkpoint.py --json``) with ``recipe`` and
    ``selection`` added to its metadata."""
    import torch

    from quadgsl import QuadgslError

    best = selection.get("best")
    if not isinstance(best, dict) or "checkpoint" not in best:
        raise QuadgslError("the selection has no 'best' snapshot (select_checkpoint.py --json)")
    snap = Path(best["checkpoint"])
    config = snap.parent / "config.json"
    if not snap.is_file() or not config.is_file():
        raise QuadgslError(f"{snap}: the snapshot or its run's config.json does not exist")
    ck = torch.load(snap, weights_only=True)
    meta = json.loads(ck["meta"])
    if int(meta.get("steps", -1)) != int(best["step"]):
        raise QuadgslError(f"{snap}: holds step {meta.get('steps')}, the selection {best['step']}")
    chosen: dict[str, Any] = {"validation": validation}
    if selection.get("budget") is not None:
        chosen["budget"] = selection["budget"]
        chosen["score"] = "mean over the families of success within the budget"
    else:
        chosen["score"] = "mean over the families of success within the episode budget"
    for key in ("success_within_budget", "success_rate", "mean_steps", "step", "groups"):
        if key in best:
            chosen[key] = best[key]
    meta["recipe"] = json.loads(config.read_text())
    meta["selection"] = chosen
    return {**ck, "meta": json.dumps(meta)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--selection", required=True, help="select_checkpoint.py --json output file")
    ap.add_argument("--validation", required=True, help="one line naming the validation maps")
    ap.add_argument("--out", required=True, help="the shipped .pt file")
    ap.add_argument("--force", action="store_true", help="replace an existing --out")
    args = ap.parse_args(argv)

    from quadgsl import QuadgslError
    from quadgsl.search.checkpoint import save_torch

    try:
        out = Path(args.out)
        if out.exists() and not args.force:
            raise QuadgslError(f"{out} exists (give --force to replace it)")
        lines = Path(args.selection).read_text().strip().splitlines()
        if not lines:
            raise QuadgslError(f"{args.selection}: empty")
        save_torch(shipped_payload(json.loads(lines[-1]), args.validation), out)
    except (QuadgslError, OSError, ValueError) as exc:
        print(f"ship_checkpoint: {exc}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
