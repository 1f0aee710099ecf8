#!/usr/bin/env python3
"""Writes the synthetic IES test corpus under corpus/ies/.

Every profile here is made up from a closed-form intensity (cos^n lobes, rings, isotropic)
so tests can check peak, aim, beam angle and power against values derived by hand. The
broken files are hand-made defects. Run from the repository root:

    python3 tools/gen_ies_corpus.py
"""

import math
import os

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "corpus", "ies")


def number(x):
    text = "%.6f" % x
    text = text.rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def wrap(values, per_line):
    return [" ".join(number(v) for v in values[i : i + per_line]) for i in range(0, len(values), per_line)]


def frange(start, stop, step):
    count = int(round((stop - start) / step))
    return [start + i * step for i in range(count + 1)]


def profile(header, vertical, horizontal, intensity, kind=1, multiplier=1.0, lumens=1000.0,
            sixth=1.0, tilt="TILT=NONE", per_line=10, newline="\n", trailing=""):
    """The text of an LM-63 file; intensity(v, h) gives the file's candela value."""
    lines = list(header) + [tilt]
    lines.append("1 %s %s %d %d %d 2 0.1 0.1 0.05" % (number(lumens), number(multiplier),
                                                      len(vertical), len(horizontal), kind))
    lines.append("1.0 %s 20" % number(sixth))
    lines += wrap(vertical, per_line)
    lines += wrap(horizontal, per_line)
    for h in horizontal:
        lines += wrap([intensity(v, h) for v in vertical], per_line)
    return newline.join(lines) + newline + trailing


def write(name, text):
    data = text if isinstance(text, bytes) else text.encode("latin-1")
    with open(os.path.join(OUT, name), "wb") as out:
        out.write(data)


def cos_power(angle_degrees, power):
    return max(0.0, math.cos(math.radians(angle_degrees))) ** power


def main():
    os.makedirs(OUT, exist_ok=True)
    lm2002 = ["IESNA:LM-63-2002", "[TEST] LUXLINT-SYNTHETIC", "[MANUFAC] luxlint test corpus"]

    # Downlight: I = 1000 cos^4(V), rotationally symmetric; stored at half with multiplier 2.
    write("downlight.ies", profile(
        lm2002 + ["[LUMINAIRE] cos^4 downlight", "[LAMP] synthetic"],
        frange(0, 90, 1), [0], lambda v, h: 500 * cos_power(v, 4), multiplier=2.0))

    # Uplight: I = 800 cos^2(V) over V 90..180, full 0..360 horizontal coverage.
    write("uplight.ies", profile(
        ["IESNA:LM-63-1995", "[TEST] LUXLINT-UP", "[MANUFAC] luxlint test corpus"],
        frange(90, 180, 5), frange(0, 360, 90), lambda v, h: 800 * math.cos(math.radians(v)) ** 2))

    # Asymmetric: 100 cd everywhere plus a cos^8 lobe around (V=30, H=120); absolute
    # photometry; the 2019 file generation type 1.1 must not scale the candela values.
    def lobe(v, h):
        def direction(v, h):
            v, h = math.radians(v), math.radians(h)
            return (math.sin(v) * math.cos(h), math.sin(v) * math.sin(h), -math.cos(v))
        a, d = direction(30, 120), direction(v, h)
        return 100 + 900 * max(0.0, sum(x * y for x, y in zip(a, d))) ** 8
    write("asymmetric.ies", profile(
        ["IES:LM-63-2019", "[TEST] LUXLINT-ASYM", "[TESTLAB] luxlint", "[ISSUEDATE] 2026-01-01",
         "[MANUFAC] luxlint test corpus", "[OTHER] a tilted lobe on an isotropic base,",
         "[MORE] continued on a second line"],
        frange(0, 180, 10), frange(0, 360, 30), lobe, lumens=-1, sixth=1.1))

    # Sideways ring: I = 1000 sin^6(V), quadrant symmetric, LM-63-1991.
    write("sideways.ies", profile(
        ["IESNA91", "[TEST] LUXLINT-RING", "[MANUFAC] luxlint test corpus"],
        frange(0, 180, 2.5), frange(0, 90, 22.5), lambda v, h: 1000 * math.sin(math.radians(v)) ** 6))

    # Isotropic 100 cd, bilateral 0..180, LM-63-1986 (free text, no format line).
    write("full_sphere.ies", profile(
        ["Synthetic isotropic source for luxlint tests", "100 candela in every direction"],
        frange(0, 180, 45), [0, 90, 180], lambda v, h: 100))

    # Tilt included, with the block split across lines.
    write("tilt_include.ies", profile(
        lm2002, frange(0, 90, 15), [0], lambda v, h: 1000 * cos_power(v, 1),
        tilt="TILT=INCLUDE\n1\n7\n0 15 30 45\n60 75 90\n1.0 0.98 0.95\n0.9 0.85 0.8 0.7"))

    # Tilt in an external file next to the IES file.
    write("tilt_external.ies", profile(
        lm2002, frange(0, 90, 15), [0], lambda v, h: 1000 * cos_power(v, 1), tilt="TILT=lamp_tilt.dat"))
    write("lamp_tilt.dat", "2\n4\n0 30 60 90\n1 0.9 0.8 0.7\n")

    # Type B floodlight: I = 1000 (cos V cos H)^2, a cos^2 lobe around nadir, H and V -90..90.
    def flood(v, h):
        return 1000 * (math.cos(math.radians(v)) * math.cos(math.radians(h))) ** 2
    write("type_b_flood.ies", profile(lm2002, frange(-90, 90, 5), frange(-90, 90, 10), flood, kind=2))
    # The same lobe stored as one quarter (H 0..90, V 0..90).
    write("type_b_quarter.ies", profile(lm2002, frange(0, 90, 5), frange(0, 90, 10), flood, kind=2))
    # Type A: the same formula is a cos^2 lobe around photometric horizontal.
    write("type_a.ies", profile(
        ["IESNA:LM-63-1995", "[TEST] LUXLINT-A", "[MANUFAC] luxlint test corpus"],
        frange(-90, 90, 5), frange(0, 90, 10), flood, kind=3))

    # CRLF line ends, Latin-1 text, commas, numbers broken across lines anywhere, trailing data.
    text = "\r\n".join([
        "IESNA:LM-63-2002", "[TEST] CRLF", "[MANUFAC] Leuchten f\xfcr B\xfcros", "TILT=NONE",
        "1 1000", "1 4", "1 1 2 0", "0", "0 1 1", "20", "0,30,60", "90 0", "100, 86.6, 50,", "0",
        "END OF DATA",
    ]) + "\r\n"
    write("crlf_latin1.ies", text)

    # Broken files. Line numbers of the defects are asserted in tests/ies.rs.
    good = profile(lm2002, [0, 45, 90], [0], lambda v, h: 100 - v)
    write("broken_empty.ies", "")
    downlight = open(os.path.join(OUT, "downlight.ies"), encoding="latin-1").read()
    write("broken_truncated.ies", "\n".join(downlight.split("\n")[:22]) + "\n")
    write("broken_zero_count.ies", good.replace("1 1000 1 3 1 1", "1 1000 1 0 1 1"))
    write("broken_nonmonotonic.ies", profile(lm2002, [0, 10, 5, 90], [0], lambda v, h: 10))
    write("broken_garbage.ies", good.replace("100 55 10", "100 abc 10"))
    write("broken_no_tilt.ies", "IESNA:LM-63-2002\n[TEST] no tilt line\n1 1000 1 3 1 1 2 0 0 0\n")
    write("broken_type.ies", good.replace("1 1000 1 3 1 1", "1 1000 1 3 1 4"))
    write("broken_last_angle.ies", profile(lm2002, [0, 45, 90], [0, 45], lambda v, h: 10))
    write("broken_nan.ies", good.replace("100 55 10", "100 nan 10"))
    write("broken_more.ies", "IESNA:LM-63-2002\n[MORE] nothing to continue\nTILT=NONE\n")
    write("broken_huge_count.ies", good.replace("1 1000 1 3 1 1", "1 1000 1 100000 100000 1"))
    write("broken_tilt.ies", profile(lm2002, [0, 45, 90], [0], lambda v, h: 10,
                                     tilt="TILT=INCLUDE\n1\n3\n0 45\n"))
    write("broken_binary.ies", bytes((i * 37 + 11) % 256 for i in range(512)).replace(b"TILT=", b"TILT-"))


if __name__ == "__main__":
    main()
