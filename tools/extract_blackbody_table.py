#!/usr/bin/env python3
"""Recover usd-core's blackbody knot table and print it as a Rust constant.

usd-core (UsdLux.BlackbodyTemperatureAsRgb) interpolates a table of Rec.709
blackbody colours at 1000 K .. 10000 K in 500 K steps (values from John
Walker's "Colour Rendering of Spectra", specrend.c, each scaled so its largest
channel is 1) and divides the result by its Rec.709 luma.  At a knot the
spline returns the knot itself, so dividing usd-core's answer by its largest
channel gives the knot back; rounding to the table's 6 decimals removes the
float32 noise.  Run:  python3 tools/extract_blackbody_table.py
"""

from pxr import UsdLux

FIRST_KELVIN = 1000
STEP_KELVIN = 500
KNOT_COUNT = 19


def knot(kelvin: float) -> tuple[float, float, float]:
    rgb = tuple(UsdLux.BlackbodyTemperatureAsRgb(kelvin))
    largest = max(rgb)
    return tuple(round(c / largest, 6) for c in rgb)


def main() -> None:
    print(f"pub(super) const KNOTS: [[f32; 3]; {KNOT_COUNT}] = [")
    for i in range(KNOT_COUNT):
        kelvin = FIRST_KELVIN + i * STEP_KELVIN
        r, g, b = knot(kelvin)
        print(f"    [{r:.6f}, {g:.6f}, {b:.6f}], // {kelvin} K")
    print("];")


if __name__ == "__main__":
    main()
