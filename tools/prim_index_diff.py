#!/usr/bin/env python3
"""Diffs usd-core's prim index graphs against luxlint's for every prim of a stage.

Prims are those usd-core's stage lists (all of them, inactive and abstract ones and
instance proxies too, payloads loaded; `--no-instance-proxies` leaves the proxies out:
the fuzz test compares them, and their indexes differ where their instances' do not);
for each, tools/prim_index_dump.py's graph is compared with the one
`examples/prim_index.rs` prints, and the prims whose graphs differ are shown with a
unified diff (first --limit of them, shallowest first: a difference in a parent repeats
in its children).

Usage: prim_index_diff.py ROOT_LAYER [--limit N] [--no-instance-proxies]
                          [--luxlint PATH_TO_EXAMPLE_BINARY]
The example binary defaults to target/debug/examples/prim_index (build it with
`cargo build --example prim_index`). Exit status 1 when some graph differs, 3 if
usd-core cannot be imported.
"""

import argparse
import difflib
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def graphs(text):
    out, name = {}, None
    for line in text.splitlines():
        if line.startswith("# "):
            name = line[2:]
            out[name] = []
        elif name is not None:
            out[name].append(line)
    return out


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("root")
    parser.add_argument("--limit", type=int, default=3)
    parser.add_argument("--no-instance-proxies", action="store_true")
    parser.add_argument("--luxlint", default=os.path.join(
        HERE, "..", "target", "debug", "examples", "prim_index"))
    args = parser.parse_args(argv)
    try:
        from pxr import Usd
    except ImportError as error:
        print("usd-core cannot be imported: %s" % error, file=sys.stderr)
        return 3
    stage = Usd.Stage.Open(args.root)
    predicate = Usd.PrimAllPrimsPredicate
    if not args.no_instance_proxies:
        predicate = Usd.TraverseInstanceProxies(predicate)
    prims = [str(p.GetPath()) for p in Usd.PrimRange.Stage(stage, predicate)]
    if not prims:
        print("no prims")
        return 0
    theirs = subprocess.run([sys.executable, os.path.join(HERE, "prim_index_dump.py"),
                             args.root] + prims, capture_output=True, text=True).stdout
    ours = subprocess.run([args.luxlint, args.root] + prims, capture_output=True,
                          text=True).stdout
    theirs, ours = graphs(theirs), graphs(ours)
    differing = [p for p in prims if theirs.get(p) != ours.get(p)]
    differing.sort(key=lambda p: p.count("/"))
    for prim in differing[:args.limit]:
        print("".join(difflib.unified_diff(
            [l + "\n" for l in theirs.get(prim, [])], [l + "\n" for l in ours.get(prim, [])],
            "usd-core " + prim, "luxlint " + prim)))
    print("%d of %d prim indexes differ" % (len(differing), len(prims)))
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
