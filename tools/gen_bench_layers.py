#!/usr/bin/env python3
"""Writes deterministic USDA layers for benchmarking the reader and linter against usd-core.

    gen_bench_layers.py OUTDIR [--mb 100] [--seed 7] [--check]

Writes three layers into OUTDIR:

- light-heavy.usda (about --mb MB): lights of every UsdLux type in nested Xform rigs,
  with realistic inputs, ShapingAPI / ShadowAPI on some, light filters, light and
  shadow link collections (relationship and pathExpression forms), LightListAPI,
  xformOps of every kind, time samples, and a sprinkling of questionable values
  (negative intensity, a double-typed radius, a light under a shader) that a linter
  and usd-core's validators should report.
- geometry-heavy.usda (about --mb MB): a handful of lights and large meshes with points,
  normals, indexed uv primvars, display colors and subsets.
- light-1mb.usda (about 1 MB): the light-heavy content, small.

The text is generated directly (no usd-core needed) from a seeded random stream, so the
same arguments give byte-identical files. --check opens every layer with usd-core and
fails unless it parses with no errors and holds the lights written; use it on a small
run (--mb 1).
"""

import argparse
import math
import os
import random
import sys

LIGHT_TYPES = [
    # (type, weight, boundable)
    ("SphereLight", 30, True),
    ("RectLight", 20, True),
    ("DiskLight", 15, True),
    ("CylinderLight", 10, True),
    ("DistantLight", 5, False),
    ("DomeLight", 2, False),
    ("DomeLight_1", 2, False),
    ("PortalLight", 4, True),
    ("GeometryLight", 2, False),
    ("PluginLight", 2, False),
    ("MeshLight", 8, True),  # a Mesh with MeshLightAPI
]

SYNC_MODES = ["noMaterialResponse", "materialGlowTintsLight", "independent"]


def number(value):
    """A float as exporters write it: up to 7 significant digits, no trailing zeros."""
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    return f"{value:.7g}"


def vec(values):
    return "(" + ", ".join(number(v) for v in values) + ")"


class Writer:
    """Buffers text and counts bytes, so callers can stop at a target size."""

    def __init__(self, path):
        self.file = open(path, "w", encoding="utf-8", newline="\n")
        self.size = 0
        self.parts = []

    def write(self, text):
        self.parts.append(text)
        self.size += len(text)
        if len(self.parts) > 4096:
            self.flush()

    def flush(self):
        self.file.write("".join(self.parts))
        self.parts = []

    def close(self):
        self.flush()
        self.file.close()


def header(doc):
    return (
        "#usda 1.0\n(\n"
        f'    doc = """{doc}"""\n'
        '    defaultPrim = "World"\n'
        "    endTimeCode = 24\n"
        "    metersPerUnit = 0.01\n"
        "    startTimeCode = 0\n"
        "    timeCodesPerSecond = 24\n"
        '    upAxis = "Y"\n'
        ")\n\n"
    )


class LightLayer:
    """The light-heavy layer: /World/Geo (link targets), /World/Filters, /World/Lights."""

    def __init__(self, rng, writer, target_bytes):
        self.rng = rng
        self.out = writer
        self.target = target_bytes
        self.lights = 0
        self.filters = 40
        self.props = 64

    def xform_ops(self, indent, animated=False):
        """A random, realistic xformOp stack with its xformOpOrder."""
        rng = self.rng
        pad = " " * indent
        lines = []
        order = []
        style = rng.random()
        if style < 0.45:
            t = [rng.uniform(-500, 500) for _ in range(3)]
            lines.append(f"{pad}double3 xformOp:translate = {vec(t)}\n")
            if animated:
                samples = ", ".join(
                    f"{frame}: {vec([c + frame * 0.5 for c in t])}" for frame in (0, 12, 24)
                )
                lines.append(f"{pad}double3 xformOp:translate.timeSamples = {{ {samples} }}\n")
            r = [rng.choice([0, 0, rng.uniform(-180, 180)]) for _ in range(3)]
            lines.append(f"{pad}float3 xformOp:rotateXYZ = {vec(r)}\n")
            s = rng.choice([[1, 1, 1], [rng.uniform(0.5, 2)] * 3,
                            [rng.uniform(0.5, 2) for _ in range(3)]])
            lines.append(f"{pad}float3 xformOp:scale = {vec(s)}\n")
            order = ["xformOp:translate", "xformOp:rotateXYZ", "xformOp:scale"]
        elif style < 0.6:
            p = [rng.uniform(-5, 5) for _ in range(3)]
            lines.append(f"{pad}double3 xformOp:translate = {vec([rng.uniform(-500, 500) for _ in range(3)])}\n")
            lines.append(f"{pad}float3 xformOp:translate:pivot = {vec(p)}\n")
            kind = rng.choice(["rotateXYZ", "rotateZXY", "rotateYXZ", "rotateZYX"])
            lines.append(f"{pad}float3 xformOp:{kind} = {vec([rng.uniform(-90, 90) for _ in range(3)])}\n")
            order = ["xformOp:translate", "xformOp:translate:pivot", f"xformOp:{kind}",
                     "!invert!xformOp:translate:pivot"]
        elif style < 0.75:
            q = [rng.gauss(0, 1) for _ in range(4)]
            length = math.sqrt(sum(x * x for x in q))
            q = [x / length for x in q]
            lines.append(f"{pad}double3 xformOp:translate = {vec([rng.uniform(-500, 500) for _ in range(3)])}\n")
            lines.append(f"{pad}quatf xformOp:orient = {vec(q)}\n")
            order = ["xformOp:translate", "xformOp:orient"]
        elif style < 0.9:
            angle = math.radians(rng.uniform(0, 360))
            c, s = math.cos(angle), math.sin(angle)
            t = [rng.uniform(-500, 500) for _ in range(3)]
            rows = [(c, 0, -s, 0), (0, 1, 0, 0), (s, 0, c, 0), (t[0], t[1], t[2], 1)]
            matrix = "(" + ", ".join(vec(row) for row in rows) + ")"
            lines.append(f"{pad}matrix4d xformOp:transform = {matrix}\n")
            order = ["xformOp:transform"]
        else:
            lines.append(f"{pad}float xformOp:rotateY = {number(rng.uniform(-180, 180))}\n")
            lines.append(f"{pad}half3 xformOp:translate = {vec([round(rng.uniform(-100, 100), 1) for _ in range(3)])}\n")
            order = ["xformOp:translate", "xformOp:rotateY"]
            if rng.random() < 0.2:
                order.insert(0, "!resetXformStack!")
        quoted = ", ".join(f'"{op}"' for op in order)
        lines.append(f"{pad}uniform token[] xformOpOrder = [{quoted}]\n")
        return "".join(lines)

    def geo(self):
        out = self.out
        out.write('    def Scope "Geo"\n    {\n')
        for index in range(self.props):
            size = number(self.rng.uniform(0.5, 20))
            out.write(f'        def Cube "Prop_{index:03d}"\n        {{\n'
                      f"            double size = {size}\n"
                      + self.xform_ops(12) + "        }\n")
        out.write("    }\n\n")

    def filters_scope(self):
        out = self.out
        out.write('    def Scope "Filters"\n    {\n')
        for index in range(self.filters):
            rng = self.rng
            out.write(f'        def LightFilter "Filter_{index:03d}"\n        {{\n'
                      f'            uniform token lightFilter:shaderId = "{rng.choice(["barnDoor", "gobo", "blocker"])}"\n'
                      "            uniform bool collection:filterLink:includeRoot = 0\n"
                      f"            rel collection:filterLink:includes = </World/Geo/Prop_{rng.randrange(self.props):03d}>\n"
                      + self.xform_ops(12) + "        }\n")
        out.write("    }\n\n")

    def common_inputs(self, pad, kind):
        rng = self.rng
        lines = []
        intensity = rng.choice([1, 5, 10, 50, 100, 500, rng.uniform(0.1, 2000)])
        if kind == "DistantLight":
            intensity = rng.uniform(1, 50000)
        if rng.random() < 0.01:
            intensity = -intensity  # questionable: negative intensity
        lines.append(f"{pad}float inputs:intensity = {number(intensity)}\n")
        if rng.random() < 0.05:
            samples = ", ".join(f"{f}: {number(intensity * (1 + 0.1 * f))}" for f in (0, 6, 12, 24))
            lines.append(f"{pad}float inputs:intensity.timeSamples = {{ {samples} }}\n")
        if rng.random() < 0.5:
            lines.append(f"{pad}float inputs:exposure = {number(rng.choice([0, 1, -1, 2.5, rng.uniform(-4, 8)]))}\n")
        if rng.random() < 0.4:
            lines.append(f"{pad}color3f inputs:color = {vec([rng.uniform(0.5, 1) for _ in range(3)])}\n")
        if rng.random() < 0.3:
            temperature = rng.uniform(1800, 12000) if rng.random() > 0.02 else 500
            lines.append(f"{pad}bool inputs:enableColorTemperature = 1\n")
            lines.append(f"{pad}float inputs:colorTemperature = {number(temperature)}\n")
        if rng.random() < 0.2:
            lines.append(f"{pad}bool inputs:normalize = {rng.choice([0, 1])}\n")
        if rng.random() < 0.15:
            lines.append(f"{pad}float inputs:diffuse = {number(rng.uniform(0, 1))}\n")
            lines.append(f"{pad}float inputs:specular = {number(rng.uniform(0, 1))}\n")
        if rng.random() < 0.1:
            lines.append(f'{pad}uniform token light:materialSyncMode = "{rng.choice(SYNC_MODES)}"\n')
        return lines

    def shape_inputs(self, pad, kind):
        rng = self.rng
        lines = []
        radius_type = "double" if rng.random() < 0.002 else "float"  # questionable: type mismatch
        if kind in ("SphereLight", "DiskLight"):
            lines.append(f"{pad}{radius_type} inputs:radius = {number(rng.uniform(0.01, 2))}\n")
            if kind == "SphereLight" and rng.random() < 0.1:
                lines.append(f"{pad}bool treatAsPoint = 1\n")
        elif kind in ("RectLight", "PortalLight"):
            lines.append(f"{pad}float inputs:width = {number(rng.uniform(0.1, 10))}\n")
            lines.append(f"{pad}float inputs:height = {number(rng.uniform(0.1, 10))}\n")
            if kind == "RectLight" and rng.random() < 0.1:
                lines.append(f"{pad}asset inputs:texture:file = @textures/softbox_{rng.randrange(8)}.exr@\n")
        elif kind == "CylinderLight":
            lines.append(f"{pad}float inputs:length = {number(rng.uniform(0.1, 5))}\n")
            lines.append(f"{pad}{radius_type} inputs:radius = {number(rng.uniform(0.01, 0.5))}\n")
            if rng.random() < 0.1:
                lines.append(f"{pad}bool treatAsLine = 1\n")
        elif kind == "DistantLight":
            lines.append(f"{pad}float inputs:angle = {number(rng.uniform(0.1, 5))}\n")
        elif kind in ("DomeLight", "DomeLight_1"):
            lines.append(f"{pad}asset inputs:texture:file = @textures/sky_{rng.randrange(20):02d}.exr@\n")
            lines.append(f'{pad}token inputs:texture:format = "{rng.choice(["automatic", "latlong", "angular"])}"\n')
            lines.append(f"{pad}float guideRadius = {number(rng.choice([1e5, 5000]))}\n")
            if kind == "DomeLight_1":
                lines.append(f'{pad}uniform token poleAxis = "{rng.choice(["scene", "Y", "Z"])}"\n')
        elif kind == "GeometryLight":
            lines.append(f"{pad}rel geometry = </World/Geo/Prop_{rng.randrange(self.props):03d}>\n")
        elif kind == "PluginLight":
            lines.append(f'{pad}uniform token info:implementationSource = "id"\n')
            lines.append(f'{pad}uniform token info:id = "StudioAreaLight"\n')
        return lines

    def shaping_inputs(self, pad):
        rng = self.rng
        lines = [f"{pad}float inputs:shaping:cone:angle = {number(rng.uniform(5, 90))}\n",
                 f"{pad}float inputs:shaping:cone:softness = {number(rng.uniform(0, 1))}\n"]
        if rng.random() < 0.5:
            lines.append(f"{pad}float inputs:shaping:focus = {number(rng.uniform(0, 10))}\n")
            lines.append(f"{pad}color3f inputs:shaping:focusTint = {vec([rng.uniform(0, 1) for _ in range(3)])}\n")
        if rng.random() < 0.4:
            lines.append(f"{pad}asset inputs:shaping:ies:file = @ies/fixture_{rng.randrange(30):02d}.ies@\n")
            lines.append(f"{pad}float inputs:shaping:ies:angleScale = {number(rng.uniform(-1, 1))}\n")
            lines.append(f"{pad}bool inputs:shaping:ies:normalize = {rng.choice([0, 1])}\n")
        return lines

    def shadow_inputs(self, pad):
        rng = self.rng
        lines = [f"{pad}bool inputs:shadow:enable = {rng.choice([0, 1, 1])}\n"]
        if rng.random() < 0.5:
            lines.append(f"{pad}color3f inputs:shadow:color = {vec([rng.uniform(0, 0.3) for _ in range(3)])}\n")
            lines.append(f"{pad}float inputs:shadow:distance = {number(rng.choice([-1, rng.uniform(1, 1000)]))}\n")
            lines.append(f"{pad}float inputs:shadow:falloff = {number(rng.choice([-1, rng.uniform(1, 100)]))}\n")
            lines.append(f"{pad}float inputs:shadow:falloffGamma = {number(rng.uniform(0.5, 2))}\n")
        return lines

    def link_inputs(self, pad):
        rng = self.rng
        lines = []
        roll = rng.random()
        if roll < 0.15:
            targets = sorted(rng.sample(range(self.props), rng.randint(1, 4)))
            joined = ", ".join(f"</World/Geo/Prop_{t:03d}>" for t in targets)
            lines.append(f"{pad}uniform bool collection:lightLink:includeRoot = 0\n")
            lines.append(f"{pad}rel collection:lightLink:includes = [{joined}]\n")
        elif roll < 0.22:
            lines.append(f"{pad}rel collection:lightLink:excludes = </World/Geo/Prop_{rng.randrange(self.props):03d}>\n")
        elif roll < 0.27:
            lines.append(f'{pad}uniform token collection:lightLink:expansionRule = "expandPrims"\n')
            lines.append(f'{pad}uniform pathExpression collection:lightLink:membershipExpression = '
                         f'"/World/Geo/Prop_0{rng.randrange(6)}* - /World/Geo/Prop_00{rng.randrange(10)}"\n')
        if rng.random() < 0.08:
            lines.append(f"{pad}uniform bool collection:shadowLink:includeRoot = 0\n")
            lines.append(f"{pad}rel collection:shadowLink:includes = </World/Geo/Prop_{rng.randrange(self.props):03d}>\n")
        if rng.random() < 0.1:
            chosen = rng.sample(range(self.filters), rng.randint(1, 3))
            joined = ", ".join(f"</World/Filters/Filter_{f:03d}>" for f in chosen)
            lines.append(f"{pad}rel light:filters = [{joined}]\n")
        return lines

    def light(self, indent, name, kind):
        rng = self.rng
        pad = " " * indent
        inner = pad + "    "
        schemas = []
        if kind == "MeshLight":
            schemas.append("MeshLightAPI")
        shaping = kind not in ("DistantLight", "DomeLight", "DomeLight_1", "PortalLight") and rng.random() < 0.25
        shadow = rng.random() < 0.2
        if shaping:
            schemas.append("ShapingAPI")
        if shadow:
            schemas.append("ShadowAPI")
        type_name = "Mesh" if kind == "MeshLight" else kind
        text = [f'{pad}def {type_name} "{name}"']
        if schemas:
            joined = ", ".join(f'"{s}"' for s in schemas)
            text.append(f" (\n{inner}prepend apiSchemas = [{joined}]\n{pad})")
        text.append(f"\n{pad}{{\n")
        if kind == "MeshLight":
            text.append(f"{inner}int[] faceVertexCounts = [4]\n"
                        f"{inner}int[] faceVertexIndices = [0, 1, 2, 3]\n"
                        f"{inner}point3f[] points = [(-1, 0, -1), (1, 0, -1), (1, 0, 1), (-1, 0, 1)]\n")
        text.extend(self.common_inputs(inner, kind))
        text.extend(self.shape_inputs(inner, kind))
        if shaping:
            text.extend(self.shaping_inputs(inner))
        if shadow:
            text.extend(self.shadow_inputs(inner))
        text.extend(self.link_inputs(inner))
        if kind in ("DomeLight", "DomeLight_1") and rng.random() < 0.5:
            text.append(f"{inner}rel portals = </World/Lights/Portals/Portal_{rng.randrange(4)}>\n")
        if kind not in ("DomeLight", "DomeLight_1") or rng.random() < 0.3:
            text.append(self.xform_ops(indent + 4, animated=rng.random() < 0.03))
        text.append(f"{pad}}}\n")
        self.lights += 1
        return "".join(text)

    def pick_kind(self):
        weights = [w for _, w, _ in LIGHT_TYPES]
        return self.rng.choices([t for t, _, _ in LIGHT_TYPES], weights)[0]

    def write(self):
        out = self.out
        out.write(header("luxlint benchmark layer: light-heavy"))
        out.write('def Xform "World"\n{\n')
        self.geo()
        self.filters_scope()
        out.write('    def Xform "Lights"\n    {\n')
        out.write('        def Scope "Portals"\n        {\n')
        for index in range(4):
            out.write(self.light(12, f"Portal_{index}", "PortalLight"))
        out.write("        }\n")
        zone = 0
        while out.size < self.target:
            names = []
            out.write(f'        def Xform "Zone_{zone:04d}" (\n'
                      '            prepend apiSchemas = ["LightListAPI"]\n'
                      "        )\n        {\n" + self.xform_ops(12))
            for rig in range(self.rng.randint(2, 12)):
                out.write(f'            def Xform "Rig_{rig:02d}"\n            {{\n' + self.xform_ops(16))
                for index in range(self.rng.randint(5, 60)):
                    name = f"Light_{self.lights:06d}"
                    out.write(self.light(16, name, self.pick_kind()))
                    names.append(f"Rig_{rig:02d}/{name}")
                    if out.size >= self.target:
                        break
                if self.rng.random() < 0.01:
                    # Questionable: a light inside a shader (usd-core's
                    # EncapsulationRulesValidator reports it).
                    out.write('                def Shader "Gel"\n                {\n'
                              '                    uniform token info:id = "UsdPreviewSurface"\n')
                    out.write(self.light(20, f"Light_{self.lights:06d}", "SphereLight"))
                    out.write("                }\n")
                out.write("            }\n")
                if out.size >= self.target:
                    break
            base = f"/World/Lights/Zone_{zone:04d}"
            joined = ", ".join(f"<{base}/{n}>" for n in names)
            out.write(f'            uniform token lightList:cacheBehavior = "consumeAndContinue"\n'
                      f"            rel lightList = [{joined}]\n")
            out.write("        }\n")
            zone += 1
        out.write("    }\n}\n")


def write_light_layer(path, rng, megabytes):
    writer = Writer(path)
    layer = LightLayer(rng, writer, int(megabytes * 1e6))
    layer.write()
    writer.close()
    return layer.lights


def mesh(rng, out, name, target_bytes):
    """A perturbed grid mesh with normals, indexed uvs, colors and a subset."""
    # About 120 bytes of text per grid vertex across all arrays.
    side = max(2, int(math.sqrt(target_bytes / 120)))
    amplitude = rng.uniform(0.1, 3)
    frequency = rng.uniform(0.5, 4)
    origin = [rng.uniform(-1000, 1000), 0, rng.uniform(-1000, 1000)]
    size = rng.uniform(10, 200)
    out.write(f'    def Mesh "{name}"\n    {{\n')
    counts = ", ".join(["4"] * ((side - 1) * (side - 1)))
    out.write(f"        int[] faceVertexCounts = [{counts}]\n")
    indices = []
    for row in range(side - 1):
        for col in range(side - 1):
            a = row * side + col
            indices.append(f"{a}, {a + 1}, {a + side + 1}, {a + side}")
    out.write(f"        int[] faceVertexIndices = [{', '.join(indices)}]\n")
    points = []
    normals = []
    for row in range(side):
        for col in range(side):
            u, v = col / (side - 1), row / (side - 1)
            height = amplitude * math.sin(frequency * u * 6.283) * math.cos(frequency * v * 6.283)
            points.append(vec([origin[0] + u * size, height + rng.uniform(-0.01, 0.01), origin[2] + v * size]))
            nx, nz = rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)
            length = math.sqrt(nx * nx + 1 + nz * nz)
            normals.append(vec([nx / length, 1 / length, nz / length]))
    lo = [origin[0], -amplitude - 0.01, origin[2]]
    hi = [origin[0] + size, amplitude + 0.01, origin[2] + size]
    out.write(f"        float3[] extent = [{vec(lo)}, {vec(hi)}]\n")
    out.write(f"        point3f[] points = [{', '.join(points)}]\n")
    out.write(f"        normal3f[] normals = [{', '.join(normals)}] (\n"
              '            interpolation = "vertex"\n        )\n')
    uv_count = side * side
    uvs = ", ".join(vec([(i % side) / (side - 1), (i // side) / (side - 1)]) for i in range(uv_count))
    out.write(f"        texCoord2f[] primvars:st = [{uvs}] (\n"
              '            interpolation = "faceVarying"\n        )\n')
    st_indices = []
    for row in range(side - 1):
        for col in range(side - 1):
            a = row * side + col
            st_indices.append(f"{a}, {a + 1}, {a + side + 1}, {a + side}")
    out.write(f"        int[] primvars:st:indices = [{', '.join(st_indices)}]\n")
    color = vec([rng.uniform(0, 1) for _ in range(3)])
    out.write(f"        color3f[] primvars:displayColor = [{color}] (\n"
              '            interpolation = "constant"\n        )\n')
    out.write('        uniform token subdivisionScheme = "none"\n')
    half = (side - 1) * (side - 1) // 2
    subset = ", ".join(str(i) for i in range(0, half, 3))
    out.write(f'        def GeomSubset "trim"\n        {{\n'
              '            uniform token elementType = "face"\n'
              '            uniform token familyName = "materialBind"\n'
              f"            int[] indices = [{subset}]\n        }}\n")
    out.write("    }\n")


def write_geometry_layer(path, rng, megabytes):
    out = Writer(path)
    target = int(megabytes * 1e6)
    out.write(header("luxlint benchmark layer: geometry-heavy"))
    out.write('def Xform "World"\n{\n')
    lights = 0
    out.write('    def DomeLight "Sky"\n    {\n'
              "        asset inputs:texture:file = @textures/sky_00.exr@\n"
              "        float inputs:intensity = 1\n    }\n")
    lights += 1
    for index in range(12):
        kind = ["SphereLight", "RectLight", "DiskLight", "DistantLight"][index % 4]
        t = [rng.uniform(-500, 500) for _ in range(3)]
        out.write(f'    def {kind} "Key_{index:02d}"\n    {{\n'
                  f"        float inputs:intensity = {number(rng.uniform(1, 100))}\n"
                  f"        double3 xformOp:translate = {vec(t)}\n"
                  '        uniform token[] xformOpOrder = ["xformOp:translate"]\n    }\n')
        lights += 1
    # A dozen or so meshes of a few MB each (at least 8 meshes even for small runs).
    per_mesh = max(target // 12, 40_000)
    index = 0
    while out.size < target:
        mesh(rng, out, f"Terrain_{index:03d}", min(per_mesh, target - out.size + 1000))
        index += 1
    out.write("}\n")
    out.close()
    return lights


def check(paths_and_lights):
    """Opens each layer with usd-core: no errors, and the lights are all there."""
    try:
        from pxr import Tf, Usd, UsdLux
    except ImportError as error:
        print(f"--check needs usd-core (pxr): {error}", file=sys.stderr)
        return 3
    for path, expected in paths_and_lights:
        try:
            stage = Usd.Stage.Open(path)
        except Tf.ErrorException as error:
            print(f"{path}: usd-core cannot open it: {error}", file=sys.stderr)
            return 1
        errors = stage.GetCompositionErrors()
        if errors:
            print(f"{path}: composition errors: {errors[:3]}", file=sys.stderr)
            return 1
        lights = sum(1 for prim in stage.Traverse() if prim.HasAPI(UsdLux.LightAPI))
        if lights != expected:
            print(f"{path}: usd-core sees {lights} lights, {expected} were written",
                  file=sys.stderr)
            return 1
        print(f"{path}: ok, {lights} lights, {os.path.getsize(path)} bytes")
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdir")
    parser.add_argument("--mb", type=float, default=100.0,
                        help="size of the two large layers in MB (default 100)")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--check", action="store_true",
                        help="open every layer with usd-core afterwards")
    args = parser.parse_args()
    os.makedirs(args.outdir, exist_ok=True)

    written = []
    for name, writer, megabytes in (
        ("light-heavy.usda", write_light_layer, args.mb),
        ("geometry-heavy.usda", write_geometry_layer, args.mb),
        ("light-1mb.usda", write_light_layer, 1.0),
    ):
        path = os.path.join(args.outdir, name)
        # Each layer has its own stream, so one layer's size does not change another.
        rng = random.Random(f"{args.seed}:{name}")
        lights = writer(path, rng, megabytes)
        written.append((path, lights))
        print(f"wrote {path}: {os.path.getsize(path)} bytes, {lights} lights")
    if args.check:
        return check(written)
    return 0


if __name__ == "__main__":
    sys.exit(main())
