#!/usr/bin/env python3
"""usd-core's view of every light's emission inputs, and the emission they give.

Reads {"files": [path, ...]} on stdin; writes {"files": [...]} on stdout with, for
each file, its lights in Usd.PrimRange order (instance proxies included) and for
each light one evaluation at Usd.TimeCode.Default() followed by one at each stage
time in the union of the time samples of the inputs that feed its emission
(LightAPI's emission inputs, the shape's size attributes, a mesh light's points and
topology, and the xformOps its and its ancestors' xformOpOrder names: the order itself
is uniform, read at the default time, and its own samples do not count, as in
UsdGeom.Xformable.GetTimeSamples).

Attribute values (fallbacks included), world transforms and the blackbody colour
come from usd-core; the size factor and the product come from mpmath
(tools/emission_reference.py, 50 digits), so nothing here shares code with luxlint.
Numbers travel as strings ("inf", "nan" included).

A `.sdf` file is imported as usda text (as shared/conformance/oracle.py does), with
the working directory set to the file's folder.
"""

import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

try:
    import mpmath as mp

    import emission_reference as reference
    from pxr import Gf, Sdf, Usd, UsdGeom, UsdLux
except ImportError as error:  # reported to the caller, which skips
    json.dump({"skip": f"usd-core or mpmath is not importable: {error}"}, sys.stdout)
    sys.exit(0)

EMISSION_INPUTS = [
    "inputs:intensity",
    "inputs:exposure",
    "inputs:color",
    "inputs:enableColorTemperature",
    "inputs:colorTemperature",
    "inputs:normalize",
]

FAMILIES = [
    ("rect", UsdLux.RectLight, ["inputs:width", "inputs:height"]),
    ("disk", UsdLux.DiskLight, ["inputs:radius"]),
    ("sphere", UsdLux.SphereLight, ["inputs:radius"]),
    ("cylinder", UsdLux.CylinderLight, ["inputs:length", "inputs:radius"]),
    ("distant", UsdLux.DistantLight, ["inputs:angle"]),
    ("dome", UsdLux.DomeLight, []),
    ("dome", UsdLux.DomeLight_1, []),
    ("dome", UsdLux.PortalLight, []),
]

MESH_INPUTS = ["points", "faceVertexCounts", "faceVertexIndices"]


def family(prim):
    if prim.IsA(UsdGeom.Mesh):
        return ("mesh", MESH_INPUTS) if prim.HasAPI(UsdLux.MeshLightAPI) else ("unsized", [])
    for name, schema, attributes in FAMILIES:
        if prim.IsA(schema):
            return name, attributes
    return "unsized", []


def times_of(prim, names):
    times = set()
    for name in names:
        attribute = prim.GetAttribute(name)
        if attribute:
            times.update(attribute.GetTimeSamples())
    ancestor = prim
    while ancestor and not ancestor.IsPseudoRoot():
        if ancestor.IsA(UsdGeom.Xformable):
            xformable = UsdGeom.Xformable(ancestor)
            order = xformable.GetXformOpOrderAttr().Get() or []
            for entry in order:
                attribute = ancestor.GetAttribute(str(entry).replace("!invert!", ""))
                if attribute:
                    times.update(attribute.GetTimeSamples())
        ancestor = ancestor.GetParent()
    return sorted(times)


def matrix(prim, time):
    """16 numbers, glam column-major: column j is the world image of local axis j,
    which is row j of Gf's row-vector matrix."""
    if not prim.IsA(UsdGeom.Xformable):
        m = Gf.Matrix4d(1.0)
    else:
        m = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(time)
    return [m[row][col] for row in range(4) for col in range(4)]


def get(prim, name, time):
    """Get(time); a block (None in usd-core) reads as the schema's fallback, which
    is what luxlint assumes a renderer uses."""
    attribute = prim.GetAttribute(name)
    value = attribute.Get(time) if attribute else None
    if value is None:
        value = prim.GetPrimDefinition().GetAttributeFallbackValue(name)
    return value


def divide(numerator, denominator):
    """IEEE division, which mpmath refuses for a zero denominator."""
    if denominator != 0 or mp.isnan(denominator):
        return numerator / denominator
    if numerator == 0 or mp.isnan(numerator):
        return mp.nan
    return mp.inf * mp.sign(numerator) * (-1 if str(denominator).startswith("-") else 1)


def evaluate(prim, time, kind, size_names):
    intensity = mp.mpf(get(prim, "inputs:intensity", time))
    exposure = mp.mpf(get(prim, "inputs:exposure", time))
    color = [mp.mpf(c) for c in get(prim, "inputs:color", time)]
    normalize = bool(get(prim, "inputs:normalize", time))
    blackbody = [mp.mpf(1)] * 3
    if get(prim, "inputs:enableColorTemperature", time):
        kelvin = get(prim, "inputs:colorTemperature", time)
        blackbody = [mp.mpf(c) for c in UsdLux.BlackbodyTemperatureAsRgb(kelvin)]
    size = mp.mpf(1)
    if normalize and kind not in ("dome", "unsized"):
        request = {"shape": kind, "matrix": matrix(prim, time)}
        if kind == "mesh":
            request["points"] = [list(p) for p in (get(prim, "points", time) or [])]
            request["counts"] = list(get(prim, "faceVertexCounts", time) or [])
            request["indices"] = list(get(prim, "faceVertexIndices", time) or [])
            if sum(request["counts"]) != len(request["indices"]) or any(
                c < 0 for c in request["counts"]
            ) or any(not 0 <= i < len(request["points"]) for i in request["indices"]):
                return {"skip": "broken mesh topology"}
        else:
            for name in size_names:
                request[name.split(":")[1]] = float(get(prim, name, time))
        size = reference.size_factor(request)
    rgb = [divide(intensity * mp.power(2, exposure) * color[c] * blackbody[c], size) for c in range(3)]
    return {
        "rgb": [reference.out(v) for v in rgb],
        "log2": [reference.out(reference.log2_abs(v)) for v in rgb],
        "sizeFactor": reference.out(size),
    }


def open_stage(path):
    if path.endswith(".sdf"):
        with open(path, encoding="utf-8") as handle:
            layer = Sdf.Layer.CreateAnonymous(os.path.basename(path) + ".usda")
            layer.ImportFromString(handle.read())
        return Usd.Stage.Open(layer)
    return Usd.Stage.Open(path)


def file_record(path):
    cwd = os.getcwd()
    os.chdir(os.path.dirname(os.path.abspath(path)))
    try:
        stage = open_stage(os.path.abspath(os.path.join(cwd, path)))
    except Exception as error:  # noqa: BLE001 - usd-core raises Tf.ErrorException
        return {"file": path, "error": (str(error).splitlines() or [repr(error)])[0]}
    finally:
        os.chdir(cwd)
    lights = []
    predicate = Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)
    for prim in Usd.PrimRange.Stage(stage, predicate):
        if not prim.HasAPI(UsdLux.LightAPI):
            continue
        kind, size_names = family(prim)
        evaluations = [dict(evaluate(prim, Usd.TimeCode.Default(), kind, size_names), time=None)]
        for t in times_of(prim, EMISSION_INPUTS + size_names):
            evaluations.append(dict(evaluate(prim, Usd.TimeCode(t), kind, size_names), time=repr(t)))
        lights.append({"path": str(prim.GetPath()), "kind": kind, "evaluations": evaluations})
    return {"file": path, "lights": lights}


def main() -> None:
    files = json.load(sys.stdin)["files"]
    json.dump({"files": [file_record(f) for f in files]}, sys.stdout)


if __name__ == "__main__":
    main()
