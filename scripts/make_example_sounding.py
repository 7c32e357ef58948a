"""Writes chutesim's example sounding files (python/chutesim/data/soundings/).

The example is SYNTHETIC, not an observation: a mid-latitude summer morning made up for the
examples and tests, built to be physically consistent. Temperature vs geopotential height is
piecewise linear (a 300 m surface inversion, a 6.5 K/km troposphere, a 12 km tropopause, a
slowly warming stratosphere to 30 km); the pressure of each level is the hydrostatic
integral of that temperature from 1008 hPa at the station (150 m); the wind backs from 200 deg
at 8 kt near the ground to 260 deg with a 75 kt jet at 11 km and weakens above. The same
profile is written in the three formats chutesim reads, rounded as each format rounds:

- example_wyoming.txt: the University of Wyoming text listing (PRES HGHT TEMP ... DRCT SKNT);
- example_igra2.txt: one IGRA 2 sounding (PRESS Pa, GPH m, TEMP and WSPD in tenths);
- example_sounding.csv: a CSV with its units in the header (full precision).

Run from the repository root: ``python scripts/make_example_sounding.py``.
"""

from __future__ import annotations

import math
from pathlib import Path

from chutesim.constants import G0_MPS2 as G0
from chutesim.constants import R_AIR_J_KG_K as R_AIR

OUT = Path(__file__).resolve().parent.parent / "python" / "chutesim" / "data" / "soundings"

# (geopotential height m, temperature C) breakpoints; linear between.
T_PROFILE = [
    (150.0, 17.0),
    (450.0, 19.5),
    (12_000.0, 19.5 - 6.5 * 11.55),
    (20_000.0, 19.5 - 6.5 * 11.55),
    (30_000.0, 19.5 - 6.5 * 11.55 + 16.0),
]
# (geopotential height m, from-direction deg, speed kt)
WIND = [
    (150.0, 200.0, 8.0),
    (1_000.0, 215.0, 18.0),
    (3_000.0, 235.0, 30.0),
    (6_000.0, 250.0, 48.0),
    (11_000.0, 260.0, 75.0),
    (16_000.0, 265.0, 35.0),
    (30_000.0, 90.0, 12.0),
]


def _interp(x: float, pts: list[tuple[float, ...]], k: int) -> float:
    for a, b in zip(pts[:-1], pts[1:]):
        if a[0] <= x <= b[0]:
            t = (x - a[0]) / (b[0] - a[0])
            return a[k] + t * (b[k] - a[k])
    return pts[-1][k]


def _levels() -> list[tuple[float, float, float, float, float]]:
    """(p hPa, z gpm, T C, from deg, speed kt) every 50 m integrated, reported at the
    mandatory levels and every ~250 m below 3 km / ~500 m above (significant levels)."""
    z, p = 150.0, 100_800.0
    dz = 10.0
    report = {150.0}
    report |= {float(h) for h in range(250, 3001, 250)}
    report |= {float(h) for h in range(3500, 30_001, 500)}
    out = []
    while z <= 30_000.0 + 1e-9:
        if min(abs(z - r) for r in report) < 1e-6:
            t = _interp(z, T_PROFILE, 1)
            d = _interp(z, WIND, 1)
            s = _interp(z, WIND, 2)
            out.append((p / 100.0, z, t, d, s))
        # Hydrostatic step in geopotential height (exact in H with g0), midpoint temperature.
        tm = _interp(z + 0.5 * dz, T_PROFILE, 1) + 273.15
        p *= math.exp(-G0 * dz / (R_AIR * tm))
        z = round(z + dz, 6)
    return out


def wyoming(levels: list[tuple[float, float, float, float, float]]) -> str:
    head = [
        "99999 XMPL Chutesim Example (SYNTHETIC, not an observation) at 12Z 01 Jun 2025",
        "",
        "-" * 77,
        "   PRES   HGHT   TEMP   DWPT   RELH   MIXR   DRCT   SKNT   THTA   THTE   THTV",
        "    hPa     m      C      C      %    g/kg    deg   knot     K      K      K ",
        "-" * 77,
    ]
    rows = []
    for p, z, t, d, s in levels:
        theta = (t + 273.15) * (1000.0 / p) ** 0.2857
        rows.append(
            f"{p:7.1f}{z:7.0f}{t:7.1f}{'':7}{'':7}{'':7}{d:7.0f}{s:7.0f}{theta:7.1f}{'':7}{'':7}"
        )
    tail = [
        "Station information and sounding indices",
        "                         Station identifier: XMPL",
        "                             Station number: 99999",
        "                           Observation time: 250601/1200",
        "                           Station latitude: 45.00",
        "                          Station longitude: 10.00",
        "                          Station elevation: 150.0",
    ]
    return "\n".join(head + rows + tail) + "\n"


def igra2(levels: list[tuple[float, float, float, float, float]]) -> str:
    lines = [
        f"#XXM00099999 2025 06 01 12 1105 {len(levels):4d} synthetic synthetic  450000  100000"
    ]
    for k, (p, z, t, d, s) in enumerate(levels):
        typ = "21" if k == 0 else "20"
        line = (
            f"{typ} {-9999:5d} {round(p * 100):6d} {round(z):5d} {round(t * 10):5d} "
            f"{-9999:5d} {-9999:5d} {round(d):5d} {round(s * 1852 / 360):5d}"
        )
        lines.append(line)
    return "\n".join(lines) + "\n"


def csv(levels: list[tuple[float, float, float, float, float]]) -> str:
    lines = [
        "# chutesim example sounding: SYNTHETIC (scripts/make_example_sounding.py), not an",
        "# observation. Geopotential height above MSL; meteorological wind (from).",
        "gph [m],pressure [hPa],temperature [C],wind_from [deg],wind_speed [kt]",
    ]
    for p, z, t, d, s in levels:
        lines.append(f"{z!r},{p!r},{t!r},{d!r},{s!r}")
    return "\n".join(lines) + "\n"


def main() -> None:
    levels = _levels()
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "example_wyoming.txt").write_text(wyoming(levels), encoding="utf-8")
    (OUT / "example_igra2.txt").write_text(igra2(levels), encoding="utf-8")
    (OUT / "example_sounding.csv").write_text(csv(levels), encoding="utf-8")
    print(f"wrote {len(levels)} levels to {OUT}")


if __name__ == "__main__":
    main()
