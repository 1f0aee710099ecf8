#!/usr/bin/env python3
"""High-precision references for luxlint's emission numerics (mpmath, 50 digits).

Reads one JSON object {"requests": [...]} on stdin and writes
{"answers": [...]} on stdout, one answer per request. Every number travels as
a string (Python float syntax, so "inf" and "nan" work); answers are decimal
strings from mpmath, with log2 values where the result may lie beyond f64.

Requests ("op" and its fields):
  perimeter   a, b                  -> [perimeter]           4a E(1 - b^2/a^2)
  ellipsoid   axes [a, b, c]        -> [area]                4 pi abc R_G(a^-2, b^-2, c^-2)
  planck      kelvin                -> [r, g, b]             Planck x CIE 1931 (1 nm table),
                                                             linear Rec.709, unit Rec.709 luma
  usd_blackbody kelvin              -> [r, g, b] from usd-core (or {"skip": reason})
  size_factor shape, matrix, ...    -> {"log2": ..., "value": ...}
  emission    inputs                -> [{"log2", "sign", "range", "factor"} per channel]

Matrices are 16 numbers in glam's column-major order: columns 0..2 are the
world images of the local X, Y, Z axes. Only mpmath (and, for usd_blackbody,
usd-core) is needed.
"""

import json
import os
import struct
import sys

import mpmath as mp

mp.mp.dps = 50

HERE = os.path.dirname(os.path.abspath(__file__))
CMF_CSV = os.path.join(HERE, "data", "cie1931_2deg_1nm.csv")
SECOND_RADIATION_NM_K = mp.mpf("6.62607015e-34") * 299792458 / mp.mpf("1.380649e-23") * 10**9


def f32(value: float) -> float:
    return struct.unpack("f", struct.pack("f", value))[0]


def num(text) -> mp.mpf:
    return mp.mpf(float(text))


def out(value) -> str:
    if mp.isnan(value):
        return "nan"
    if mp.isinf(value):
        return "inf" if value > 0 else "-inf"
    return mp.nstr(value, 40, min_fixed=1, max_fixed=0)


# ---------------------------------------------------------------- ellipses

def perimeter(a, b):
    a, b = abs(a), abs(b)
    if a < b:
        a, b = b, a
    if a == 0:
        return mp.mpf(0)
    return 4 * a * mp.ellipe(1 - (b / a) ** 2)


def ellipsoid_area(axes):
    a, b, c = sorted((abs(x) for x in axes), reverse=True)
    if b == 0:
        return mp.mpf(0)
    if c == 0:
        return 2 * mp.pi * a * b
    return 4 * mp.pi * a * b * c * mp.elliprg(1 / a**2, 1 / b**2, 1 / c**2)


# ---------------------------------------------------------------- blackbody

def cmf_table():
    rows = []
    with open(CMF_CSV, encoding="utf-8") as handle:
        for line in handle:
            if line.startswith("#") or line.startswith("nm"):
                continue
            nm, x, y, z = line.strip().split(",")
            rows.append((mp.mpf(nm), mp.mpf(x), mp.mpf(y), mp.mpf(z)))
    return rows


def xyz_to_rec709():
    def column(x, y):
        x, y = mp.mpf(x), mp.mpf(y)
        return [x / y, mp.mpf(1), (1 - x - y) / y]

    primaries = mp.matrix([column("0.64", "0.33"), column("0.30", "0.60"), column("0.15", "0.06")]).T
    white = mp.matrix(column("0.3127", "0.3290"))
    weights = mp.lu_solve(primaries, white)
    rgb_to_xyz = primaries * mp.diag(weights)
    return rgb_to_xyz**-1


LUMA = [mp.mpf(f32(w)) for w in (0.2126, 0.7152, 0.0722)]


def planck_rgb(kelvin, table, matrix):
    kelvin = min(max(mp.mpf(f32(float(kelvin))), 1000), 10000)
    xyz = [mp.mpf(0)] * 3
    for nm, x, y, z in table:
        radiance = nm**-5 / mp.expm1(SECOND_RADIATION_NM_K / (nm * kelvin))
        xyz = [xyz[0] + x * radiance, xyz[1] + y * radiance, xyz[2] + z * radiance]
    rgb = matrix * mp.matrix(xyz)
    luma = sum(rgb[i] * LUMA[i] for i in range(3))
    return [rgb[i] / luma for i in range(3)]


def usd_blackbody(kelvin):
    try:
        from pxr import UsdLux
    except ImportError as error:
        return {"skip": f"usd-core is not importable: {error}"}
    return [repr(v) for v in UsdLux.BlackbodyTemperatureAsRgb(float(kelvin))]


# ---------------------------------------------------------------- size factors

def columns(matrix):
    m = [num(v) for v in matrix]
    return [mp.matrix(m[0:3]), mp.matrix(m[4:7]), mp.matrix(m[8:11])]


def cross(a, b):
    return mp.matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def norm(v):
    return mp.sqrt(sum(x * x for x in v))


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def conjugate_perimeter(p, q):
    """Perimeter of cos(t) p + sin(t) q: semi-axes from the 2x2 Gram matrix."""
    pp, qq, pq = dot(p, p), dot(q, q), dot(p, q)
    half_trace = (pp + qq) / 2
    root = mp.sqrt(((pp - qq) / 2) ** 2 + pq**2)
    major2 = half_trace + root
    if major2 == 0:
        return mp.mpf(0)
    minor2 = (pp * qq - pq**2) / major2  # det / major^2, no cancellation
    return perimeter(mp.sqrt(major2), mp.sqrt(max(minor2, 0)))


def cylinder_by_quadrature(length, radius, x, y, z):
    """The lateral area straight from its definition, for cross-checking."""
    def element(t):
        tangent = [radius * (-mp.sin(t) * y[i] + mp.cos(t) * z[i]) for i in range(3)]
        return norm(cross(x, tangent))

    pi = mp.pi
    return abs(length) * mp.quad(element, [0, pi / 2, pi, 3 * pi / 2, 2 * pi])


def polygon_area(corners):
    origin = corners[0]
    edges = [mp.matrix([c[i] - origin[i] for i in range(3)]) for c in corners[1:]]
    fan = [cross(edges[i], edges[i + 1]) for i in range(len(edges) - 1)]
    if not fan:
        return mp.mpf(0)
    vector = mp.matrix([sum(t[i] for t in fan) for i in range(3)])
    fan_area = sum(norm(t) for t in fan) / 2
    if len(fan) == 1 or norm(vector) == 0:
        return fan_area
    unit = vector / norm(vector)
    planar = all(norm(cross(t, unit)) <= mp.mpf("1e-4") * norm(t) for t in fan)
    return norm(vector) / 2 if planar else fan_area


def size_factor(request):
    shape = request["shape"]
    if shape == "distant":
        angle = num(request["angle"])
        if mp.isnan(angle):
            return mp.nan
        theta = min(max(mp.radians(angle) / 2, 0), mp.pi)
        if theta == 0:
            return mp.mpf(1)
        s2 = mp.sin(theta) ** 2
        return mp.pi * s2 if theta <= mp.pi / 2 else (2 - s2) * mp.pi
    x, y, z = columns(request["matrix"])
    if shape == "rect":
        return abs(num(request["width"])) * abs(num(request["height"])) * norm(cross(x, y))
    if shape == "disk":
        return mp.pi * num(request["radius"]) ** 2 * norm(cross(x, y))
    if shape == "sphere":
        linear = mp.matrix([[x[i], y[i], z[i]] for i in range(3)])
        sigma = mp.svd_r(linear, compute_uv=False)
        r = abs(num(request["radius"]))
        return r * r * ellipsoid_area([sigma[0], sigma[1], sigma[2]])
    if shape == "cylinder":
        length, radius = num(request["length"]), abs(num(request["radius"]))
        exact = abs(length) * radius * conjugate_perimeter(cross(x, z), cross(x, y))
        if request.get("cross_check"):
            return exact, cylinder_by_quadrature(length, radius, x, y, z)
        return exact
    if shape == "mesh":
        points = [[num(c) for c in p] for p in request["points"]]
        world = [[sum(col[i] * p[k] for k, col in enumerate((x, y, z))) for i in range(3)] for p in points]
        total, start = mp.mpf(0), 0
        for count in request["counts"]:
            corners = [world[int(i)] for i in request["indices"][start:start + count]]
            start += count
            total += polygon_area(corners) if count >= 3 else 0
        return total
    raise ValueError(f"unknown shape {shape}")


# ---------------------------------------------------------------- emission

F32_OVERFLOW = 2**mp.mpf(128) - 2**mp.mpf(103)   # halfway from FLT_MAX to 2^128
F32_NORMAL = 2**mp.mpf(-126) - 2**mp.mpf(-150)   # rounds up to FLT_MIN from here
F32_ZERO = 2**mp.mpf(-150)                       # rounds (ties-to-even) to 0 at or below


def log2_abs(value):
    if mp.isnan(value):
        return mp.nan
    if value == 0:
        return -mp.inf
    if mp.isinf(value):
        return mp.inf
    return mp.log(abs(value), 2)


def classify(value, contributions):
    """The same rule luxlint documents, computed independently in mpmath."""
    for factor, log2 in contributions:
        if mp.isnan(log2):
            return "nan", factor
    infinite = [f for f, l in contributions if l == mp.inf]
    vanishing = [f for f, l in contributions if l == -mp.inf]
    if infinite and vanishing:
        return "indeterminate", infinite[0] + "/" + vanishing[0]
    if infinite:
        return "overflow", infinite[0]
    if vanishing:
        return "zero", vanishing[0]
    largest = max(contributions, key=lambda c: c[1])[0]
    smallest = min(contributions, key=lambda c: c[1])[0]
    magnitude = abs(value)
    if magnitude >= F32_OVERFLOW:
        return "overflow", largest
    if magnitude <= F32_ZERO:
        return "underflow", smallest
    if magnitude < F32_NORMAL:
        return "denormal", smallest
    return "normal", ""


def emission(request):
    intensity, exposure = num(request["intensity"]), num(request["exposure"])
    color = [num(c) for c in request["color"]]
    blackbody = [mp.mpf(1)] * 3
    if "kelvin" in request:
        usd = usd_blackbody(request["kelvin"])
        if isinstance(usd, dict):
            return usd
        blackbody = [mp.mpf(float(v)) for v in usd]
    size = size_factor(request["size"]) if "size" in request else mp.mpf(1)
    channels = []
    for c in range(3):
        contributions = [
            ("intensity", log2_abs(intensity)),
            ("exposure", exposure),
            ("color", log2_abs(color[c])),
            ("color_temperature", log2_abs(blackbody[c])),
            ("size_factor", -log2_abs(size)),
        ]
        signs = [intensity, color[c]]
        sign = 0 if any(mp.isnan(v) for v in signs) else int(mp.sign(signs[0]) * mp.sign(signs[1]))
        logs = [l for _, l in contributions]
        if any(mp.isnan(l) for l in logs) or (mp.inf in logs and -mp.inf in logs):
            log2 = mp.nan
        elif mp.inf in logs or -mp.inf in logs:
            log2 = mp.inf if mp.inf in logs else -mp.inf
        else:
            log2 = sum(logs)
        value = sign * mp.power(2, log2) if mp.isfinite(log2) else mp.nan
        range_, factor = classify(value, contributions)
        channels.append({"log2": out(log2), "sign": sign, "range": range_, "factor": factor})
    return channels


def answer(request, cache):
    op = request["op"]
    if op == "perimeter":
        return [out(perimeter(num(request["a"]), num(request["b"])))]
    if op == "ellipsoid":
        return [out(ellipsoid_area([num(v) for v in request["axes"]]))]
    if op == "planck":
        if "cmf" not in cache:
            cache["cmf"], cache["matrix"] = cmf_table(), xyz_to_rec709()
        return [out(v) for v in planck_rgb(request["kelvin"], cache["cmf"], cache["matrix"])]
    if op == "usd_blackbody":
        return usd_blackbody(request["kelvin"])
    if op == "size_factor":
        result = size_factor(request)
        if isinstance(result, tuple):
            return {"log2": out(log2_abs(result[0])), "quadrature_log2": out(log2_abs(result[1]))}
        return {"log2": out(log2_abs(result)), "value": out(result)}
    if op == "emission":
        return emission(request)
    raise ValueError(f"unknown op {op}")


def main() -> None:
    requests = json.load(sys.stdin)["requests"]
    cache = {}
    json.dump({"answers": [answer(r, cache) for r in requests]}, sys.stdout)


if __name__ == "__main__":
    main()
