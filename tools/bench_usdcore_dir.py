#!/usr/bin/env python3
"""Validates every layer under a directory with usd-core in one process: the many-files
baseline for `luxlint check DIR`.

    bench_usdcore_dir.py DIR [--mode validate_lux|validate_all]

Imports pxr and loads the validators once, then for each .usda file under DIR (sorted)
opens a stage and runs the validators on it, as bench_usdcore.py's validate modes do
for one file: validate_lux runs usdLuxValidators:* and
usdValidation:AttributeTypeMismatch, validate_all every registered validator. Prints
one JSON line: files, errors, validators, seconds (open plus validation, in process),
step_cpu_seconds (their CPU time), open_seconds, validate_seconds, usd_version. The
caller times the whole process (and reads its CPU time and peak RSS) itself.
"""

import argparse
import json
import os
import sys
import time

LUX_EXTRA = ["usdValidation:AttributeTypeMismatch"]


def layer_files(root):
    found = []
    for directory, _, names in os.walk(root):
        found.extend(os.path.join(directory, name) for name in names if name.endswith(".usda"))
    return sorted(found)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory")
    parser.add_argument("--mode", choices=("validate_lux", "validate_all"), default="validate_lux")
    args = parser.parse_args()
    from pxr import Usd, UsdValidation

    registry = UsdValidation.ValidationRegistry()
    if args.mode == "validate_lux":
        names = [meta.name for meta in registry.GetAllValidatorMetadata()
                 if meta.name.startswith("usdLuxValidators:")] + LUX_EXTRA
        validators = registry.GetOrLoadValidatorsByName(names)
    else:
        validators = registry.GetOrLoadAllValidators()
    context = UsdValidation.ValidationContext(validators)
    files = layer_files(args.directory)
    opening = validating = 0.0
    errors = 0
    start_cpu = time.process_time()
    for path in files:
        start = time.perf_counter()
        stage = Usd.Stage.Open(path)
        opened = time.perf_counter()
        errors += len(context.Validate(stage))
        validating += time.perf_counter() - opened
        opening += opened - start
    print(json.dumps({
        "files": len(files), "errors": errors, "validators": len(validators),
        "seconds": opening + validating, "open_seconds": opening,
        "step_cpu_seconds": time.process_time() - start_cpu,
        "validate_seconds": validating,
        "usd_version": ".".join(str(part) for part in Usd.GetVersion()),
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
