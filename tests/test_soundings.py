"""Soundings: the three file formats, the wind convention, the scenario's atmosphere from a
file, the core's interpolation, the blend into US76 above the top, warnings."""

from __future__ import annotations

import math
import shutil
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from chutesim import Scenario, _core, simulate
from chutesim.environment.soundings import (
    Sounding,
    geometric_from_geopotential_m,
    parse_sounding,
    read_igra2_all,
    read_sounding,
    wind_components,
    wind_from_components,
    write_sounding_csv,
)
from chutesim.errors import ScenarioError

DATA = files("chutesim.data").joinpath("soundings")
KT = 1852.0 / 3600.0
G0 = 9.80665
R_AIR = 8314.32 / 28.9644


def example(fmt: str) -> Sounding:
    name = {
        "wyoming": "example_wyoming.txt",
        "igra2": "example_igra2.txt",
        "csv": "example_sounding.csv",
    }[fmt]
    return parse_sounding(DATA.joinpath(name).read_text(encoding="utf-8"), fmt, name)


def profile(scenario: Scenario, alt_agl: list[float]) -> dict:
    return _core.environment_profile(scenario.to_json(), alt_agl)


# ---------------------------------------------------------------------------------------------
# Wind convention


def test_meteorological_wind_is_converted_to_toward_components():
    # A westerly (from 270 deg) blows toward the east; a northerly (from 0) toward the south.
    n, e = wind_components([270.0, 0.0, 90.0, 180.0, 225.0], [10.0, 10.0, 10.0, 10.0, 10.0])
    np.testing.assert_allclose(n, [0.0, -10.0, 0.0, 10.0, 10 / math.sqrt(2)], atol=1e-12)
    np.testing.assert_allclose(e, [10.0, 0.0, -10.0, 0.0, 10 / math.sqrt(2)], atol=1e-12)


@given(st.floats(0.0, 359.999), st.floats(0.01, 100.0))
def test_wind_conversion_round_trips(from_deg: float, speed: float):
    n, e = wind_components(from_deg, speed)
    d, s = wind_from_components(n, e)
    assert abs(float(s) - speed) < 1e-9 * speed
    assert abs((float(d) - from_deg + 180.0) % 360.0 - 180.0) < 1e-7


def test_sounding_wind_reaches_the_core_as_toward_components(default_scenario):
    # One level of the Wyoming example: 250 m, from 202 deg at 9 kt.
    s = example("wyoming")
    sc = default_scenario.with_values(
        {"environment.atmosphere": s.atmosphere_dict(), "environment.ground_alt_msl_m": 150.0}
    )
    z = float(geometric_from_geopotential_m(250.0))
    out = profile(sc, [z - 150.0])
    d = math.radians(202.0)
    assert out["wind_north_mps"][0] == pytest.approx(-9 * KT * math.cos(d), abs=1e-9)
    assert out["wind_east_mps"][0] == pytest.approx(-9 * KT * math.sin(d), abs=1e-9)
    assert out["warnings"] == []


# ---------------------------------------------------------------------------------------------
# Formats


def test_the_three_example_files_give_the_same_profile():
    w, i, c = example("wyoming"), example("igra2"), example("csv")
    assert len(w.alt_msl_m) == len(i.alt_msl_m) == len(c.alt_msl_m) == 67
    for s in (w, i):
        # Heights to the metre, T to 0.05 K, p to 5 Pa (Wyoming's 0.1 hPa), wind to rounding.
        np.testing.assert_allclose(s.alt_msl_m, c.alt_msl_m, atol=0.51)
        np.testing.assert_allclose(s.temperature_k, c.temperature_k, atol=0.051)
        np.testing.assert_allclose(s.pressure_pa, c.pressure_pa, atol=5.01)
        # Wind: the files round the direction to 1 deg, the speed to 1 kt (0.1 m/s in IGRA 2).
        d, v = wind_from_components(s.wind_north_mps, s.wind_east_mps)
        dc, vc = wind_from_components(c.wind_north_mps, c.wind_east_mps)
        np.testing.assert_allclose(v, vc, atol=0.5 * KT + 1e-9)
        np.testing.assert_allclose((d - dc + 180) % 360 - 180, 0.0, atol=0.5 + 1e-9)
    # Geopotential heights became geometric: 30 km gpm is 30 142 m.
    assert c.alt_msl_m[-1] == pytest.approx(30_000 * 6_356_766 / (6_356_766 - 30_000))
    assert c.alt_msl_m[0] == pytest.approx(150.0035, abs=1e-4)
    # Station level: 1008 hPa, 17 C.
    assert c.pressure_pa[0] == pytest.approx(100_800.0)
    assert c.temperature_k[0] == pytest.approx(290.15)


WYOMING_REAL_LAYOUT = """\
<HTML><BODY><H2>72520 PIT Pittsburgh Observations at 12Z 01 Jun 2023</H2><PRE>
-----------------------------------------------------------------------------
   PRES   HGHT   TEMP   DWPT   RELH   MIXR   DRCT   SKNT   THTA   THTE   THTV
    hPa     m      C      C      %    g/kg    deg   knot     K      K      K
-----------------------------------------------------------------------------
 1000.0     93
  976.0    360   15.6   10.6     72   8.22    240      6  291.0  314.6  292.5
  925.0    807   12.2    8.2     76   7.33    255     14  291.9  313.0  293.2
  850.0   1503    8.4    2.4     66   5.26    270     25  295.0  310.6  296.0
  700.0   3104   -2.9  -12.9     46   2.08    285     33  299.6  306.3  300.0
  500.0   5700  -19.7  -33.7     28   0.43
</PRE><H3>Station information and sounding indices</H3><PRE>
                         Station identifier: PIT
</PRE></BODY></HTML>
"""


def test_wyoming_layout_with_blank_columns():
    # The HTML page as it is served: a level with height only (dropped: no temperature),
    # a top level without wind (wind interpolated: held from below).
    s = parse_sounding(WYOMING_REAL_LAYOUT, "wyoming", "pit")
    assert len(s.alt_msl_m) == 5
    assert s.temperature_k[0] == pytest.approx(288.75)
    assert s.pressure_pa[0] == pytest.approx(97_600.0)
    n, e = wind_components(285.0, 33 * KT)
    assert s.wind_north_mps[-1] == pytest.approx(float(n))
    assert s.wind_east_mps[-1] == pytest.approx(float(e))
    # SPED (m/s) instead of SKNT.
    sped = WYOMING_REAL_LAYOUT.replace("   SKNT", "   SPED").replace("   knot", "    m/s")
    s2 = parse_sounding(sped, "wyoming", "pit")
    np.testing.assert_allclose(s2.wind_east_mps, s.wind_east_mps / KT)


def test_igra2_file_with_several_soundings(tmp_path: Path):
    text = DATA.joinpath("example_igra2.txt").read_text(encoding="utf-8")
    warm = "\n".join(
        ln if ln.startswith("#") else ln[:22] + f"{int(ln[22:27]) + 30:5d}" + ln[27:]
        for ln in text.splitlines()
    )
    f = tmp_path / "station-data.txt"
    f.write_text(text + warm.replace("2025 06 01 12", "2025 06 02 00") + "\n", encoding="utf-8")
    both = read_igra2_all(f)
    assert len(both) == 2
    np.testing.assert_allclose(both[1].temperature_k - both[0].temperature_k, 3.0, atol=1e-9)
    assert "2025 06 02 00" in both[1].source
    # read_sounding takes the first.
    np.testing.assert_array_equal(read_sounding(f, "igra2").temperature_k, both[0].temperature_k)


def test_csv_units_in_the_header():
    si = "alt_msl [m],pressure [Pa],temperature [K],wind_north [m/s],wind_east [m/s]\n"
    si += "0,101325,288.15,1,2\n1000,89874.6,281.65,3,4\n"
    us = "alt_msl_ft,pressure_hPa,temperature (F),wind_north [kt],wind_east [kt]\n"
    us += f"0,1013.25,59,{1 / KT!r},{2 / KT!r}\n"
    us += f"{1000 / 0.3048!r},898.746,{281.65 * 1.8 - 459.67!r},{3 / KT!r},{4 / KT!r}\n"
    a, b = parse_sounding(si, "csv"), parse_sounding(us, "csv")
    for x, y in zip(
        (a.alt_msl_m, a.pressure_pa, a.temperature_k, a.wind_north_mps, a.wind_east_mps),
        (b.alt_msl_m, b.pressure_pa, b.temperature_k, b.wind_north_mps, b.wind_east_mps),
    ):
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("alt_msl [m],pressure [Pa]\n0,1\n1,0.5\n", "no temperature"),
        ("height [m],pressure [Pa],temperature [K]\n0,1,2\n1,0.5,2\n", "unknown quantity"),
        ("alt_msl,pressure [Pa],temperature [K]\n0,1,2\n1,0.5,2\n", "no unit"),
        ("alt_msl [s],pressure [Pa],temperature [K]\n0,1,2\n1,0.5,2\n", "not a unit of length"),
        ("alt_msl [m],pressure [Pa],temperature [K]\n0,1,2\n1,2,2\n", "rises with height"),
        (
            "alt_msl [m],pressure [Pa],temperature [K],wind_from [deg]\n0,2,2,1\n1,1,2,1\n",
            "incomplete wind",
        ),
        ("alt_msl [m],pressure [Pa],temperature [K]\n0,2,x\n1,1,2\n", "not a number"),
    ],
)
def test_bad_csv_soundings_name_the_problem(text: str, match: str):
    with pytest.raises(ScenarioError, match=match):
        parse_sounding(text, "csv", "bad.csv")


def test_csv_writer_round_trips(tmp_path: Path):
    s = example("csv")
    back = read_sounding(write_sounding_csv(tmp_path / "s.csv", s, "test"), "csv")
    for name in ("alt_msl_m", "temperature_k", "pressure_pa", "wind_north_mps", "wind_east_mps"):
        np.testing.assert_array_equal(getattr(back, name), getattr(s, name))


# ---------------------------------------------------------------------------------------------
# The scenario's atmosphere from a file


def _scenario_dir(tmp_path: Path, atmosphere: str, extra: str = "") -> Path:
    Scenario.write_default(tmp_path)
    shutil.copy(str(DATA.joinpath("example_wyoming.txt")), tmp_path / "sonde.txt")
    toml = (tmp_path / "scenario.toml").read_text(encoding="utf-8")
    toml = toml.replace(
        "ground_alt_msl_m = 0.0", f"ground_alt_msl_m = 150.0\natmosphere = {atmosphere}\n{extra}"
    )
    (tmp_path / "scenario.toml").write_text(toml, encoding="utf-8")
    return tmp_path / "scenario.toml"


def test_scenario_reads_a_sounding_file(default_scenario, tmp_path: Path):
    path = _scenario_dir(tmp_path, '{ kind = "sounding", file = "sonde.txt", format = "wyoming" }')
    sc = Scenario.from_toml(path)
    atm = sc.environment.atmosphere
    assert atm.kind == "sounding" and atm.source == "wyoming:sonde.txt"
    s = example("wyoming")
    np.testing.assert_array_equal(atm.alt_m, s.alt_msl_m)
    # The core at the levels (AGL = MSL - ground): the file's temperature and pressure.
    out = profile(sc, list(s.alt_msl_m[:40] - 150.0))
    np.testing.assert_allclose(out["temperature_k"], s.temperature_k[:40], rtol=1e-14)
    np.testing.assert_allclose(out["pressure_pa"], s.pressure_pa[:40], rtol=1e-13)
    rho = s.pressure_pa[:40] / (R_AIR * s.temperature_k[:40])
    np.testing.assert_allclose(out["density_kg_m3"], rho, rtol=1e-13)
    np.testing.assert_allclose(
        out["speed_of_sound_mps"], np.sqrt(1.4 * R_AIR * s.temperature_k[:40]), rtol=1e-14
    )
    traj = simulate(sc)
    assert traj.ok and traj.summary()["warnings"] == []
    # It flies differently from US76 (warmer, lower density: a different impact).
    default = simulate(default_scenario).summary()["impact_downrange_m"]
    assert traj.summary()["impact_downrange_m"] != default
    # Written back with its profile as CSV beside the TOML, it reads back equal.
    out_dir = tmp_path / "written"
    sc.to_toml(out_dir / "s.toml")
    assert (out_dir / "sounding.csv").exists()
    assert Scenario.from_toml(out_dir / "s.toml") == sc
    sc.to_toml(out_dir / "inline.toml", tables="inline")
    assert Scenario.from_toml(out_dir / "inline.toml") == sc
    assert Scenario.from_json(sc.to_json()) == sc


def test_between_levels_the_pressure_is_hydrostatic(default_scenario):
    # The example's levels are hydrostatic (T linear in geopotential height): halfway between
    # two levels the core's pressure matches a fine hydrostatic integration to 2e-6, where a
    # log-linear interpolation would be off by more than 5e-6 (levels 250-500 m apart).
    s = example("csv")
    sc = default_scenario.with_value("environment.atmosphere", s.atmosphere_dict())
    # Layers without a kink of the temperature (the example's inversion tops out at 450 m).
    mid_h = 0.5 * (
        np.array([500.0, 750.0, 2750.0, 9000.0]) + np.array([750.0, 1000.0, 3000.0, 9500.0])
    )
    z_mid = geometric_from_geopotential_m(mid_h)
    got = np.array(profile(sc, list(z_mid))["pressure_pa"])
    # Reference: integrate dp/dH = -g0 p / (R T(H)) from the level below with T linear in H.
    h_lev = np.array([500.0, 750.0, 2750.0, 9000.0])
    k = np.searchsorted(s.alt_msl_m, geometric_from_geopotential_m(h_lev) - 1e-6)
    want = []
    for j, (h0, h1) in enumerate(zip(h_lev, mid_h)):
        t0 = s.temperature_k[k[j]]
        t1 = np.interp(geometric_from_geopotential_m(h1), s.alt_msl_m, s.temperature_k)
        hs = np.linspace(h0, h1, 2001)
        ts = t0 + (t1 - t0) * (hs - h0) / (h1 - h0)
        f = 1.0 / ts
        integral = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(hs)))
        want.append(s.pressure_pa[k[j]] * math.exp(-G0 / R_AIR * integral))
    np.testing.assert_allclose(got, want, rtol=2e-6)
    loglin = np.exp(np.interp(z_mid, s.alt_msl_m, np.log(s.pressure_pa)))
    assert np.max(np.abs(loglin / np.array(want) - 1)) > 5e-6


def test_above_the_top_the_air_blends_into_us76(default_scenario):
    s = example("csv")
    top = float(s.alt_msl_m[-1])
    sc = default_scenario.with_value("environment.atmosphere", s.atmosphere_dict(3000.0))
    z = [top - 1e-3, top, top + 1e-3, top + 1500.0, top + 3000.0, top + 5000.0]
    out = profile(sc, z)
    us = _core.atmosphere(z)
    # Continuous at the top (T, p, rho, a), the sounding's own value there.
    for key in ("temperature_k", "pressure_pa", "density_kg_m3", "speed_of_sound_mps"):
        v = out[key]
        assert v[1] == pytest.approx(v[2], rel=1e-6) and v[0] == pytest.approx(v[1], rel=1e-6)
    assert out["temperature_k"][1] == pytest.approx(s.temperature_k[-1], rel=1e-14)
    # Halfway, the smoothstep weight is 1/2: T halfway between the sounding's offset and US76.
    dt_top = s.temperature_k[-1] - us[1][0]
    assert out["temperature_k"][3] - us[3][0] == pytest.approx(0.5 * dt_top, rel=1e-9)
    # US76 itself from top + blend depth on.
    for i in (4, 5):
        assert out["temperature_k"][i] == pytest.approx(us[i][0], rel=1e-15)
        assert out["pressure_pa"][i] == pytest.approx(us[i][1], rel=1e-14)


def test_below_the_lowest_level_the_air_is_isothermal_and_hydrostatic(default_scenario):
    s = example("csv")
    sc = default_scenario.with_value("environment.atmosphere", s.atmosphere_dict())
    out = profile(sc, [0.0])  # ground at MSL, 150 m below the station
    assert out["temperature_k"][0] == pytest.approx(s.temperature_k[0])
    dz = s.alt_msl_m[0]
    want = s.pressure_pa[0] * math.exp(G0 * dz / (R_AIR * s.temperature_k[0]))
    assert out["pressure_pa"][0] == pytest.approx(want, rel=1e-13)
    assert any(w.startswith("sounding_short: the ground at 0.0 m MSL") for w in out["warnings"])


def test_temperature_offset_applies_to_a_sounding(default_scenario):
    s = example("csv")
    base = default_scenario.with_value("environment.atmosphere", s.atmosphere_dict())
    hot = base.with_value("environment.temperature_offset_k", 10.0)
    a, b = profile(base, [500.0]), profile(hot, [500.0])
    assert b["temperature_k"][0] == pytest.approx(a["temperature_k"][0] + 10.0, rel=1e-15)
    assert b["pressure_pa"][0] == a["pressure_pa"][0]


def test_explicit_wind_overrides_the_sounding_with_a_warning(default_scenario):
    s = example("csv")
    sc = default_scenario.with_values(
        {
            "environment.atmosphere": s.atmosphere_dict(),
            "environment.ground_alt_msl_m": 150.0,
            "environment.wind": {
                "alt_m": [0.0, 1000.0],
                "north_mps": [1.0, 1.0],
                "east_mps": [2.0, 2.0],
            },
        }
    )
    out = profile(sc, [30.0])
    assert (out["wind_north_mps"][0], out["wind_east_mps"][0]) == (1.0, 2.0)
    assert [w.split(":")[0] for w in out["warnings"]] == ["wind_overridden"]
    traj = simulate(sc)
    assert any(w.startswith("wind_overridden") for w in traj.summary()["warnings"])


def test_release_above_the_top_warns(default_scenario):
    # A sounding that ends 30 m above the ground, below the release at 60 m.
    s = example("csv")
    s = s.on_grid([s.alt_msl_m[0], 160.0, 180.0])
    sc = default_scenario.with_values(
        {"environment.atmosphere": s.atmosphere_dict(), "environment.ground_alt_msl_m": 150.0}
    )
    out = profile(sc, [0.0])
    codes = [w.split(":")[0] for w in out["warnings"]]
    assert "sounding_short" in codes and "wind_table_short" in codes


def test_bad_sounding_references_name_the_field(tmp_path: Path):
    for atm, field, match in [
        ('{ kind = "sounding", file = "sonde.txt", format = "grib" }', "format", "unknown"),
        ('{ kind = "sounding", file = "missing.txt", format = "wyoming" }', "file", "cannot read"),
        ('{ kind = "us76", file = "sonde.txt", format = "wyoming" }', "kind", "kind = 'sounding'"),
        (
            '{ kind = "sounding", file = "sonde.txt", format = "wyoming", alt_m = [1.0] }',
            "alt_m",
            "only",
        ),
        ('{ kind = "sounding", file = "sonde.txt", format = "igra2" }', "file", "IGRA 2"),
    ]:
        path = _scenario_dir(tmp_path / field / match.replace(" ", "_").replace("'", ""), atm)
        with pytest.raises(ScenarioError, match=match) as info:
            Scenario.from_toml(path)
        assert info.value.field == f"environment.atmosphere.{field}", atm


def test_core_checks_the_profile_arrays(default_scenario):
    bad = {"kind": "sounding", "alt_m": [0.0, 100.0], "temperature_k": [280.0, 279.0],
           "pressure_pa": [1e5, 1.1e5]}  # fmt: skip
    # The core's rule, applied once when the scenario is built.
    with pytest.raises(ScenarioError, match="decrease"):
        default_scenario.with_value("environment.atmosphere", bad)


def test_flat_default_is_unchanged_bit_for_bit(default_scenario):
    traj = simulate(default_scenario)
    assert traj.summary()["impact_speed_mps"] == 20.770091368013905


def test_a_wind_on_its_own_levels_reaches_the_core_and_round_trips(
    default_scenario, tmp_path: Path
):
    # The wind at 100, 600 and 2600 m MSL, the temperature at 100, 1100 and 2100 m: the core
    # interpolates the wind on its own levels (its ends held).
    atm = {"kind": "sounding", "alt_m": [100.0, 1100.0, 2100.0],
           "temperature_k": [290.0, 283.0, 276.0], "pressure_pa": [100_000.0, 89_000.0, 79_000.0],
           "wind_alt_m": [100.0, 600.0, 2600.0], "wind_north_mps": [2.0, 7.0, -3.0],
           "wind_east_mps": [0.0, 1.0, 0.0]}  # fmt: skip
    sc = default_scenario.with_values(
        {"environment.atmosphere": atm, "environment.ground_alt_msl_m": 100.0}
    )
    out = profile(sc, [0.0, 250.0, 500.0, 1500.0, 3000.0])
    assert out["wind_north_mps"] == pytest.approx([2.0, 4.5, 7.0, 2.0, -3.0], abs=1e-12)
    assert out["wind_east_mps"] == pytest.approx([0.0, 0.5, 1.0, 0.5, 0.0], abs=1e-12)
    # Written with CSV tables, the wind goes to its own file (grid column wind_alt_m).
    sc.to_toml(tmp_path / "csv" / "s.toml")
    wind_csv = (tmp_path / "csv" / "sounding_wind.csv").read_text(encoding="utf-8")
    assert "wind_alt_m,wind_north_mps,wind_east_mps" in wind_csv
    thermo_csv = (tmp_path / "csv" / "sounding.csv").read_text(encoding="utf-8")
    assert "\nalt_m,temperature_k,pressure_pa\n" in thermo_csv
    assert Scenario.from_toml(tmp_path / "csv" / "s.toml") == sc
    sc.to_toml(tmp_path / "inline" / "s.toml", tables="inline")
    assert Scenario.from_toml(tmp_path / "inline" / "s.toml") == sc
    assert Scenario.from_json(sc.to_json()) == sc
    # Without wind_alt_m the wind is on alt_m, and must have its length.
    bad = {**atm, "wind_north_mps": [2.0, 7.0], "wind_east_mps": [0.0, 1.0]}
    del bad["wind_alt_m"]
    with pytest.raises(ScenarioError, match="alt_m, wind_north_mps and wind_east_mps"):
        default_scenario.with_value("environment.atmosphere", bad)
