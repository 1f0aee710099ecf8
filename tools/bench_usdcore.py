#!/usr/bin/env python3
"""Times usd-core reading and validating layers: the baseline luxlint is benchmarked against.

    bench_usdcore.py [--repeat N] [--timeout S] [--modes sdf_read,...] FILE...

For each file, three measurements, each in a fresh python3 subprocess so caches and
memory do not carry over:

- sdf_read: Sdf.Layer.FindOrOpen, timed inside the process (interpreter start and
  `import pxr` excluded).
- validate_lux: the whole process, wall clock from spawn to exit: start python,
  import pxr, Usd.Stage.Open, then run usd-core's usdLuxValidators:* and
  usdValidation:AttributeTypeMismatch validators on the stage.
- validate_all: the same with every validator usd-core has registered.

Each line of output is one JSON object: file, bytes, mode, seconds (the in-process
time of the measured step; for the validate modes open plus validation),
step_cpu_seconds (the CPU time of that step, all threads: on a busy machine the
comparable number), wall_seconds
(the whole subprocess), open_seconds / validate_seconds (validate modes), errors
(validation errors found), validators (how many ran), cpu_seconds (the child's user
plus system time) and peak_rss_mb (MiB). Peak RSS is the
child's ru_maxrss from os.wait4 on that child alone: the per-child form of
getrusage(RUSAGE_CHILDREN).ru_maxrss, which would otherwise report the maximum over
all children so far. With --repeat N each measurement runs N times and the fastest
run is reported (with every run's seconds in `runs`).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time

LUX_EXTRA = ["usdValidation:AttributeTypeMismatch"]
MODES = ("sdf_read", "validate_lux", "validate_all")


def child(mode, path):
    """Runs one measurement in this process and prints its JSON line."""
    from pxr import Sdf, Usd, UsdValidation

    result = {"usd_version": ".".join(str(part) for part in Usd.GetVersion())}
    if mode == "sdf_read":
        start, start_cpu = time.perf_counter(), time.process_time()
        layer = Sdf.Layer.FindOrOpen(path)
        result["seconds"] = time.perf_counter() - start
        result["step_cpu_seconds"] = time.process_time() - start_cpu
        if layer is None:
            raise SystemExit(f"usd-core could not read {path}")
    else:
        registry = UsdValidation.ValidationRegistry()
        if mode == "validate_lux":
            names = [meta.name for meta in registry.GetAllValidatorMetadata()
                     if meta.name.startswith("usdLuxValidators:")] + LUX_EXTRA
            validators = registry.GetOrLoadValidatorsByName(names)
        else:
            validators = registry.GetOrLoadAllValidators()
        start, start_cpu = time.perf_counter(), time.process_time()
        stage = Usd.Stage.Open(path)
        opened = time.perf_counter()
        context = UsdValidation.ValidationContext(validators)
        errors = context.Validate(stage)
        done = time.perf_counter()
        result["step_cpu_seconds"] = time.process_time() - start_cpu
        result.update(seconds=done - start, open_seconds=opened - start,
                      validate_seconds=done - opened, errors=len(errors),
                      validators=len(validators))
        kinds = {}
        for error in errors:
            name = error.GetValidator().GetMetadata().name if error.GetValidator() else "?"
            kinds[name] = kinds.get(name, 0) + 1
        result["errors_by_validator"] = kinds
    print(json.dumps(result))


def measure(mode, path, timeout):
    """Spawns one child; returns its report plus wall time and peak RSS."""
    with tempfile.TemporaryFile("w+") as stdout, tempfile.TemporaryFile("w+") as stderr:
        start = time.perf_counter()
        process = subprocess.Popen(
            [sys.executable, os.path.abspath(__file__), "--child", mode, path],
            stdout=stdout, stderr=stderr, text=True)
        timer = threading.Timer(timeout, process.kill)
        timer.start()
        # wait4 rather than Popen.wait: it returns this child's own rusage.
        _, status, usage = os.wait4(process.pid, 0)
        wall = time.perf_counter() - start
        timer.cancel()
        process.returncode = os.waitstatus_to_exitcode(status)
        stdout.seek(0)
        stderr.seek(0)
        out, err = stdout.read(), stderr.read().strip()
    if process.returncode != 0:
        reason = err.splitlines()[-1] if err else f"exit status {process.returncode}"
        if process.returncode < 0 and wall >= timeout:
            reason = f"timed out after {timeout} s"
        return {"error": reason}
    report = json.loads(out.strip().splitlines()[-1])
    report["wall_seconds"] = wall
    # Linux reports ru_maxrss in KiB.
    report["peak_rss_mb"] = usage.ru_maxrss / 1024
    report["cpu_seconds"] = usage.ru_utime + usage.ru_stime
    return report


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=900)
    parser.add_argument("--modes", default=",".join(MODES),
                        help="comma-separated subset of " + ", ".join(MODES))
    parser.add_argument("--child", nargs=2, metavar=("MODE", "FILE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return 0
    if not args.files:
        parser.error("give at least one FILE")
    modes = args.modes.split(",")
    unknown = set(modes) - set(MODES)
    if unknown:
        parser.error(f"unknown modes {sorted(unknown)}")
    for path in args.files:
        for mode in modes:
            runs = [measure(mode, path, args.timeout) for _ in range(args.repeat)]
            good = [run for run in runs if "error" not in run]
            line = {"file": path, "bytes": os.path.getsize(path), "mode": mode}
            if not good:
                line["error"] = runs[0]["error"]
            else:
                best = min(good, key=lambda run: run["seconds"])
                line.update(best)
                if args.repeat > 1:
                    line["runs"] = [run["seconds"] for run in good]
            print(json.dumps(line), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
