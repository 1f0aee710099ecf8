#!/usr/bin/env python3
"""High-precision reference for the power of an IES profile (luxlint test oracle).

Reads one JSON object per line on stdin:

    {"polar_degrees": [...], "azimuth_degrees": [...], "columns": [[...], ...],
     "symmetry": "rotational" | "quadrant" | "bilateral" | "bilateral_90_270" | "none"
                 | "lateral" | "hemisphere",
     "vertical_mirrored": false}

`columns[h][k]` is the candela at azimuth h and polar angle k. The intensity between
samples is the bilinear interpolant. For each column the polar integral of
intensity * sin(t) is computed with mpmath's tanh-sinh quadrature at 40 digits, cell by
cell; the azimuthal integral of a function linear between samples is its trapezoid sum.
Writes the power (lumens) per input line, as a decimal string with 30 digits.
"""

import json
import sys

import mpmath as mp

mp.mp.dps = 40

SYMMETRY_FACTOR = {
    "quadrant": 4,
    "bilateral": 2,
    "bilateral_90_270": 2,
    "lateral": 2,
    "none": 1,
    "hemisphere": 1,
}


def polar_integral(polar, column):
    total = mp.mpf(0)
    for k in range(len(polar) - 1):
        a, b = mp.radians(mp.mpf(polar[k])), mp.radians(mp.mpf(polar[k + 1]))
        fa, fb = mp.mpf(column[k]), mp.mpf(column[k + 1])
        total += mp.quad(lambda t: (fa + (fb - fa) * (t - a) / (b - a)) * mp.sin(t), [a, b])
    return total


def power(profile):
    polar = profile["polar_degrees"]
    azimuth = profile["azimuth_degrees"]
    integrals = [polar_integral(polar, column) for column in profile["columns"]]
    if profile["symmetry"] == "rotational":
        total = 2 * mp.pi * integrals[0]
    else:
        total = mp.mpf(0)
        for h in range(len(azimuth) - 1):
            width = mp.radians(mp.mpf(azimuth[h + 1]) - mp.mpf(azimuth[h]))
            total += width * (integrals[h] + integrals[h + 1]) / 2
        total *= SYMMETRY_FACTOR[profile["symmetry"]]
    if profile.get("vertical_mirrored"):
        total *= 2
    return total


def main():
    for line in sys.stdin:
        if line.strip():
            print(mp.nstr(power(json.loads(line)), 30))


if __name__ == "__main__":
    main()
