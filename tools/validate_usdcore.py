#!/usr/bin/env python3
"""Runs usd-core validators on layers and prints what they report: the oracle luxlint's
rules that have a usd-core equivalent are cross-checked against.

    validate_usdcore.py [--validators NAME,...] [--time] FILE...

Each FILE is opened as a stage the way ../shared/conformance/oracle.py does it:
`.usda` / `.usd` with `Usd.Stage.Open(path)`; `.sdf` (usda text with an `#sdf` cookie, which
usd-core 26.11 has no file format for) by importing its text into an anonymous layer and
opening that, with the working directory set to the file's folder so relative asset paths
resolve as they would from the file. Every payload is loaded.

The validators (default `usdValidation:AttributeTypeMismatch`) are loaded with
`UsdValidation.ValidationRegistry().GetOrLoadValidatorsByName` and run with
`ValidationContext(validators).Validate(stage)`: the default traversal (active, loaded,
defined, non-abstract prims, instance proxies included).

One JSON line per file: {"file", "opens", "error", "errors": [{"validator", "path",
"layer", "message"}]}. `path` is the error site's property or prim path; for sites made of
a layer and a path (AttributeTypeMismatch builds those, and the site API does not expose
the path) it is the `<path>` the message names. With --time each record also has
`open_seconds` (Usd.Stage.Open) and `validate_seconds` (Validate), wall clock in this
process (interpreter start and `import pxr` excluded).

With --timeout SECONDS each file is validated in a forked child with that much CPU time:
a stage usd-core does not finish (some random scenes compose for minutes) gets
{"opens": false, "error": "timeout"} instead of stopping the run.
"""

import argparse
import json
import os
import re
import resource
import sys
import time

DEFAULT_VALIDATORS = ["usdValidation:AttributeTypeMismatch"]

# The first `<...>` of a message: the path usd-core's messages quote.
QUOTED_PATH = re.compile(r"<([^<>]*)>")


def open_stage(path):
    """The composed stage of `path`, read as the conformance oracle reads it."""
    from pxr import Sdf, Usd

    if path.endswith(".sdf"):
        with open(path, encoding="utf-8", errors="replace") as handle:
            text = handle.read()
        layer = Sdf.Layer.CreateAnonymous(os.path.basename(path) + ".usda")
        if not layer.ImportFromString(text):
            raise RuntimeError("usd-core could not read the text")
        return Usd.Stage.Open(layer, Usd.Stage.LoadAll)
    return Usd.Stage.Open(path, Usd.Stage.LoadAll)


def site_path(site, message):
    """The path an error site names."""
    try:
        prop = site.GetProperty()
        if prop:
            return str(prop.GetPath())
        prim = site.GetPrim()
        if prim:
            return str(prim.GetPath())
    except Exception:  # a layer-only site: fall back to the message
        pass
    match = QUOTED_PATH.search(message)
    return match.group(1) if match else None


def validate(path, context, timed=False):
    """One file's report."""
    from pxr import Tf

    record = {"file": path, "opens": False, "error": None, "errors": []}
    cwd = os.getcwd()
    absolute = os.path.abspath(path)
    try:
        os.chdir(os.path.dirname(absolute))
        start = time.perf_counter()
        stage = open_stage(absolute)
        opened = time.perf_counter()
        record["opens"] = stage is not None
        if stage is None:
            record["error"] = "Usd.Stage.Open returned None"
            return record
        errors = context.Validate(stage)
        if timed:
            record["open_seconds"] = opened - start
            record["validate_seconds"] = time.perf_counter() - opened
        for error in errors:
            validator = error.GetValidator()
            name = validator.GetMetadata().name if validator else None
            message = error.GetMessage()
            for site in error.GetSites():
                layer = site.GetLayer()
                record["errors"].append({
                    "validator": name,
                    "path": site_path(site, message),
                    "layer": layer.identifier if layer else None,
                    "message": message,
                })
    except (Tf.ErrorException, RuntimeError) as error:
        record["error"] = str(error).strip().splitlines()[0] if str(error).strip() else "error"
    finally:
        os.chdir(cwd)
    return record


def validate_in_child(path, context, timed, seconds):
    """`validate` in a forked child limited to `seconds` of CPU time."""
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(read_end)
        resource.setrlimit(resource.RLIMIT_CPU, (seconds, seconds + 1))
        with os.fdopen(write_end, "w") as out:
            out.write(json.dumps(validate(path, context, timed)))
        os._exit(0)
    os.close(write_end)
    with os.fdopen(read_end) as answer:
        text = answer.read()
    os.waitpid(pid, 0)
    if not text:
        return {"file": path, "opens": False, "error": "timeout", "errors": []}
    return json.loads(text)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+")
    parser.add_argument("--validators", default=",".join(DEFAULT_VALIDATORS))
    parser.add_argument("--time", action="store_true", help="add open/validate seconds")
    parser.add_argument("--timeout", type=int, help="CPU seconds per file (forked child)")
    args = parser.parse_args()
    from pxr import UsdValidation

    names = [name for name in args.validators.split(",") if name]
    validators = UsdValidation.ValidationRegistry().GetOrLoadValidatorsByName(names)
    if len(validators) != len(names):
        raise SystemExit(f"usd-core has {len(validators)} of the validators {names}")
    context = UsdValidation.ValidationContext(validators)
    for path in args.files:
        if args.timeout:
            record = validate_in_child(path, context, args.time, args.timeout)
        else:
            record = validate(path, context, args.time)
        print(json.dumps(record), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
