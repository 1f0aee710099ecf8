#!/usr/bin/env python3
"""usd-core's answer for luxlint's light-encapsulation rule.

    lux_encapsulation_oracle.py < paths.txt

Reads one layer path per line on stdin. For each, opens the stage with usd-core
(`Usd.Stage.Open`, every payload loaded), runs the
`usdLuxValidators:EncapsulationRulesValidator` validator on it the way
`UsdValidation.ValidationContext(...).Validate(stage)` traverses a stage, and prints
one JSON line: {"file": path, "prims": [sorted prim paths with an error],
"errors": [[prim path, error name], ...]} or {"file": path, "skipped": reason} when
usd-core cannot open the stage.
"""

import json
import sys

from pxr import Tf, Usd, UsdValidation

VALIDATOR = "usdLuxValidators:EncapsulationRulesValidator"


def check(path, validators):
    try:
        stage = Usd.Stage.Open(path)
    except Tf.ErrorException as error:
        return {"file": path, "skipped": str(error).strip().splitlines()[-1]}
    if stage is None:
        return {"file": path, "skipped": "usd-core could not open the stage"}
    context = UsdValidation.ValidationContext(validators)
    errors = []
    for error in context.Validate(stage):
        for site in error.GetSites():
            if site.IsPrim():
                errors.append([str(site.GetPrim().GetPath()), str(error.GetName())])
    return {
        "file": path,
        "prims": sorted({prim for prim, _ in errors}),
        "errors": sorted(errors),
    }


def main():
    registry = UsdValidation.ValidationRegistry()
    validators = registry.GetOrLoadValidatorsByName([VALIDATOR])
    if len(validators) != 1:
        raise SystemExit(f"usd-core has no {VALIDATOR} validator")
    for line in sys.stdin:
        path = line.strip()
        if path:
            print(json.dumps(check(path, validators)), flush=True)


if __name__ == "__main__":
    main()
