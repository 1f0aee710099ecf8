#!/usr/bin/env python3
"""Writes layers whose size is in one dimension at a time: the shapes where a linear
search per item turns quadratic (many siblings, properties, keys, targets, instances,
a long reference chain...). `cargo bench --bench scale` checks each with luxlint and
opens it with usd-core, so a shape that scales worse than usd-core shows up as a ratio.

    gen_scale_layers.py OUTDIR

Prints one JSON object per layer: {"name", "path", "what"}. Deterministic.
"""

import json
import os
import sys

LIGHT = 'def SphereLight "L{i}"\n{{\n    float inputs:intensity = 1\n}}\n'


def indent(text, depth):
    pad = "    " * depth
    return "".join(pad + line if line.strip() else line for line in text.splitlines(True))


def shapes():
    """(name, what, {relative path: text}); the first path is the one checked."""
    yield ("siblings", "50,000 lights under one prim", {
        "siblings.usda": '#usda 1.0\ndef Xform "W"\n{\n'
        + "".join(indent(LIGHT.format(i=i), 1) for i in range(50_000)) + "}\n"})
    yield ("root-prims", "20,000 root lights with a legacy input each", {
        "root-prims.usda": "#usda 1.0\n" + "".join(
            'def SphereLight "L%d"\n{\n    float intensity = 5\n}\n' % i for i in range(20_000))})
    yield ("properties", "50,000 attributes on one light", {
        "properties.usda": '#usda 1.0\ndef SphereLight "L"\n{\n'
        + "".join("    float inputs:custom%d = 1\n" % i for i in range(50_000)) + "}\n"})
    weak = '#usda 1.0\ndef SphereLight "L"\n{\n' + "".join(
        "    float inputs:custom%d = 1\n" % i for i in range(20_000)) + "}\n"
    yield ("properties-2-layers", "20,000 attributes, half overridden in a stronger layer", {
        "properties-2-layers.usda": '#usda 1.0\n(\n    subLayers = [@./properties-weak.usda@]\n)\n'
        'over "L"\n{\n' + "".join("    float inputs:custom%d = 2\n" % i for i in range(0, 40_000, 2))
        + "}\n",
        "properties-weak.usda": weak})
    yield ("dictionary", "a customData dictionary of 50,000 keys", {
        "dictionary.usda": '#usda 1.0\ndef SphereLight "L" (\n    customData = {\n'
        + "".join("        int k%d = %d\n" % (i, i) for i in range(50_000)) + "    }\n)\n{\n}\n"})
    yield ("targets", "one lightLink includes list of 30,000 paths, all on one line", {
        "targets.usda": '#usda 1.0\ndef SphereLight "L"\n{\n    rel collection:lightLink:includes = ['
        + ", ".join("</W/P%d>" % i for i in range(30_000)) + "]\n}\n"})
    geometry = "".join('    def Sphere "G%d"\n    {\n    }\n' % i for i in range(2_000))
    members = ", ".join("</W/G%d>" % i for i in range(0, 2_000, 2))
    lights = "".join(
        '    def SphereLight "L%d"\n    {\n        uniform bool collection:lightLink:includeRoot = 0\n'
        "        rel collection:lightLink:includes = [%s]\n"
        "        rel collection:shadowLink:excludes = [%s]\n    }\n" % (i, members, members)
        for i in range(300))
    yield ("linking", "300 lights linking 1,000 of 2,000 spheres each", {
        "linking.usda": '#usda 1.0\ndef Xform "W"\n{\n' + geometry + lights + "}\n"})
    yield ("inherits", "20,000 prims inheriting one class with a light", {
        "inherits.usda": '#usda 1.0\nclass "Proto"\n{\n' + indent(LIGHT.format(i=0), 1) + "}\n"
        + "".join('def Xform "I%d" (\n    inherits = </Proto>\n)\n{\n}\n' % i for i in range(20_000))})
    proto = 'class "Proto"\n{\n' + "".join(indent(LIGHT.format(i=i), 1) for i in range(10)) + "}\n"
    yield ("instances", "10,000 instanceable prims of a 10-light prototype", {
        "instances.usda": "#usda 1.0\n" + proto + "".join(
            'def Xform "I%d" (\n    instanceable = true\n    inherits = </Proto>\n)\n{\n}\n' % i
            for i in range(10_000))})
    chain = {}
    for i in range(1_000):
        arc = "    references = @./chain-%d.usda@\n" % (i + 1) if i + 1 < 1_000 else ""
        chain["chain-%d.usda" % i] = (
            '#usda 1.0\n(\n    defaultPrim = "A"\n)\ndef Xform "A" (\n%s)\n{\n%s}\n'
            % (arc, indent(LIGHT.format(i=i), 1)))
    yield ("reference-chain", "a chain of 1,000 layers, each referencing the next", chain)
    yield ("time-samples", "a light with 100,000 intensity samples", {
        "time-samples.usda": '#usda 1.0\ndef SphereLight "L"\n{\n    float inputs:intensity.timeSamples = {\n'
        + "".join("        %d: %d,\n" % (i, i % 7) for i in range(100_000)) + "    }\n}\n"})
    variants = "".join(
        '        "v%d" {\n%s        }\n' % (i, indent(LIGHT.format(i=i), 3)) for i in range(5_000))
    yield ("variants", "a variant set of 5,000 variants, the last selected", {
        "variants.usda": '#usda 1.0\ndef Xform "R" (\n    variants = {\n        string v = "v4999"\n    }\n'
        '    prepend variantSets = "v"\n)\n{\n    variantSet "v" = {\n' + variants + "    }\n}\n"})


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    for name, what, files in shapes():
        folder = os.path.join(out, name)
        os.makedirs(folder, exist_ok=True)
        for rel, text in files.items():
            with open(os.path.join(folder, rel), "w") as f:
                f.write(text)
        first = os.path.join(folder, next(iter(files)))
        print(json.dumps({"name": name, "path": first, "what": what}))


if __name__ == "__main__":
    main()
