#!/usr/bin/env python3
"""Writes a directory of small deterministic light layers: the many-files benchmark case.

    gen_small_layers.py OUTDIR [--count 5000] [--seed 7] [--min-kb 2] [--max-kb 12]

Each layer is the light-heavy content of gen_bench_layers.py scaled down (a few link
targets and filters, one zone of lights) to a random size between --min-kb and
--max-kb, in subdirectories of 500 files (shot_000/layer_00000.usda, ...). The same
arguments give byte-identical files. Prints one JSON line: files, bytes, lights.
"""

import argparse
import json
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gen_bench_layers  # noqa: E402  (a sibling script, found through the path above)

FILES_PER_DIRECTORY = 500


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdir")
    parser.add_argument("--count", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--min-kb", type=float, default=2.0)
    parser.add_argument("--max-kb", type=float, default=12.0)
    args = parser.parse_args()
    total_bytes = 0
    total_lights = 0
    for index in range(args.count):
        rng = random.Random(f"{args.seed}:small:{index}")
        directory = os.path.join(args.outdir, f"shot_{index // FILES_PER_DIRECTORY:03d}")
        os.makedirs(directory, exist_ok=True)
        path = os.path.join(directory, f"layer_{index:05d}.usda")
        writer = gen_bench_layers.Writer(path)
        target = int(rng.uniform(args.min_kb, args.max_kb) * 1000)
        layer = gen_bench_layers.LightLayer(rng, writer, target)
        # Few link targets and filters keep the fixed part of each layer small; the
        # generator samples up to 4 props and 3 filters per link.
        layer.props = 4
        layer.filters = 3
        layer.write()
        writer.close()
        total_bytes += os.path.getsize(path)
        total_lights += layer.lights
    print(json.dumps({"files": args.count, "bytes": total_bytes, "lights": total_lights}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
