#!/usr/bin/env python
"""Regenerates the figures and numbers of ``docs/environment.md`` (into
``docs/img/weather/``): the example sounding against US76 with the blend above its top, the
turbulence's RMS against MIL-HDBK-1797 and its spectrum against the model's (horizontal, and
vertical in ``turbulence_vertical.png``), and the footprint
of a small weather-ensemble study. Everything goes through chutesim's Python API.

    python scripts/weather_figures.py [--out DIR] [--realisations N]
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from importlib.resources import files
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT / "tests") not in sys.path:
    sys.path.insert(0, str(ROOT / "tests"))

from validation import turbulence  # noqa: E402

from chutesim import Scenario, _core  # noqa: E402
from chutesim.environment.soundings import read_sounding  # noqa: E402

EXAMPLE = Path(str(files("chutesim.data").joinpath("soundings").joinpath("example_sounding.csv")))
KINDS = ("dryden", "von_karman")
#: The turbulence seed of every figure.
SEED = 2025
#: Altitudes above ground (m) of the RMS panels.
RMS_ALTS = np.array([3, 10, 30, 60, 100, 150, 200, 300, 400, 500, 610, 800, 1000, 1500, 2000.0])

#: MIL-HDBK-1797's intensity and scale length at (h_m, severity, kind).
Sigma = Callable[[float, str, str], tuple[float, float]]


def component(vertical: bool) -> tuple[Sigma, tuple[str, ...]]:
    """The intensity and the profile channels of the vertical or the horizontal gust."""
    return (
        (turbulence.mil_sigma_w_and_scale, turbulence.VERTICAL)
        if vertical
        else (turbulence.mil_sigma_and_scale, turbulence.HORIZONTAL)
    )


def save(fig: Figure, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_sounding(out: Path) -> dict[str, float]:
    s = read_sounding(EXAMPLE, "csv")
    sc = Scenario.default().with_value("environment.atmosphere", s.atmosphere_dict())
    z = np.linspace(0.0, 40_000.0, 801)
    prof = _core.environment_profile(sc.to_json(), list(z))
    us = np.array(_core.atmosphere(list(z)))
    top = float(s.alt_msl_m[-1])
    fig, ax = plt.subplots(1, 3, figsize=(12, 5), sharey=True)
    ax[0].plot(us[:, 0], z / 1e3, "k--", label="US76")
    ax[0].plot(prof["temperature_k"], z / 1e3, "C0", label="core (example sounding)")
    ax[0].plot(s.temperature_k, s.alt_msl_m / 1e3, "C1.", ms=4, label="sounding levels")
    ax[0].set_xlabel("temperature, K")
    ax[0].set_ylabel("altitude above MSL, km")
    ratio = np.array(prof["density_kg_m3"]) / us[:, 2]
    ax[1].plot(ratio, z / 1e3, "C0")
    ax[1].axvline(1.0, color="k", ls="--")
    ax[1].set_xlabel("density / US76 density")
    ax[2].plot(prof["wind_north_mps"], z / 1e3, "C2", label="north")
    ax[2].plot(prof["wind_east_mps"], z / 1e3, "C3", label="east")
    ax[2].set_xlabel("wind toward, m/s")
    for a in ax:
        a.axhspan(top / 1e3, (top + 5000.0) / 1e3, color="0.85", zorder=0)
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    ax[2].legend(fontsize=8)
    ax[1].text(1.0, (top + 2500) / 1e3, " blend into US76", va="center", fontsize=8)
    fig.suptitle("Example sounding (synthetic) through the core; shaded: blend above its top")
    save(fig, out / "sounding_profile.png")
    i = int(np.searchsorted(z, top))
    return {
        "top_m": top,
        "rho_ratio_below_top": float(ratio[i - 1]),
        "rho_ratio_35km": float(ratio[700]),
    }


def rms_panel(ax: Axes, n: int, vertical: bool, numbers: dict[str, float]) -> None:
    """The gust's RMS over n realisations (moderate) against MIL-HDBK-1797's intensity, per
    spectrum, over the altitude; the largest relative deviation into ``numbers``."""
    sigma, channels = component(vertical)
    prefix, name, what = (
        ("vertical_", "sigma_w", "vertical") if vertical else ("", "sigma", "horizontal")
    )
    for kind, col in zip(KINDS, ("C0", "C1")):
        g = turbulence.gust_profiles(
            kind, "moderate", RMS_ALTS, n, release_m=2000.0, seed=SEED, channels=channels
        )
        rms = np.sqrt(np.mean(g**2, axis=(0, 1)))
        sig = np.array([sigma(h, "moderate", kind)[0] for h in RMS_ALTS])
        ax.plot(rms, RMS_ALTS, "o", color=col, ms=4, label=f"{kind}: field RMS ({n} realisations)")
        ax.plot(sig, RMS_ALTS, "-", color=col, lw=1, label=f"{kind}: MIL-HDBK-1797 {name}")
        numbers[f"{prefix}{kind}_rms_over_sigma_max_dev"] = float(np.max(np.abs(rms / sig - 1)))
    ax.set_yscale("log")
    ax.set_xlabel(f"{what} gust RMS, m/s (moderate)")
    ax.set_ylabel("altitude above ground, m")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")


def psd_along_altitude(kind: str, vertical: bool, n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """The spectrum along the altitude where the scale length L is constant (> 2000 ft): the
    light field normalised by sigma(h) on 1024 levels over 8 L above 700 m, Hann-windowed,
    its one-sided PSD in Omega averaged over the profiles. Returns kappa = Omega L, the PSD
    (the zero frequency dropped) and L."""
    sigma, channels = component(vertical)
    _, L = sigma(1500.0, "light", kind)
    m = 1024
    h = 700.0 + np.arange(m) * (8.0 * L / m)
    g = turbulence.gust_profiles(
        kind, "light", h, n, release_m=700.0 + 8.0 * L, seed=SEED, channels=channels
    )
    x = (g / np.array([sigma(v, "light", kind)[0] for v in h])).reshape(-1, m)
    w = np.hanning(m)
    dh = h[1] - h[0]
    spec = np.abs(np.fft.rfft(x * w, axis=1)) ** 2
    psd = spec.mean(axis=0) * dh / (math.pi * m * np.mean(w**2))  # one-sided in Omega
    kap = 2 * math.pi * np.fft.rfftfreq(m, dh)[1:] * L
    return kap, psd[1:], L


def spectrum_axes(ax: Axes, xlabel: str, ylabel: str, title: str) -> None:
    ax.axvline(100.0, color="0.6", ls=":", label="band limit kappa = 100")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")


def turbulence_figure(n: int, vertical: bool) -> tuple[Figure, np.ndarray, dict[str, float]]:
    """A row of three panels: the vertical or horizontal gust's RMS panel on the left (its
    numbers in the dictionary returned), the spectra of the two kinds to come."""
    numbers: dict[str, float] = {}
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.8))
    rms_panel(ax[0], n, vertical, numbers)
    return fig, ax, numbers


def fig_vertical_turbulence(out: Path, n: int) -> dict[str, float]:
    fig, ax, numbers = turbulence_figure(n, True)
    for j, kind in enumerate(KINDS):
        kap, psd, L = psd_along_altitude(kind, True, n)
        model = L * turbulence.longitudinal_unit_spectrum(kap, kind)
        lateral = L * turbulence.lateral_unit_spectrum(kap, kind)
        ax[1 + j].loglog(kap, psd, "C0", lw=1, label=f"generated field ({n} profiles)")
        ax[1 + j].loglog(kap, model, "k--", label="longitudinal form (along the path)")
        ax[1 + j].loglog(kap, lateral, "C3:", lw=1, label="lateral form (for comparison)")
        spectrum_axes(
            ax[1 + j],
            "kappa = Omega L_w",
            "PSD / sigma_w^2, m/rad",
            f"vertical gust, {kind}, L_w = {L:.0f} m",
        )
        sel = (kap > 0.5) & (kap < 30)
        numbers[f"vertical_{kind}_psd_ratio_median"] = float(np.median(psd[sel] / model[sel]))
    save(fig, out / "turbulence_vertical.png")
    return numbers


def fig_turbulence(out: Path, n: int) -> dict[str, float]:
    fig, ax, numbers = turbulence_figure(n, False)
    for j, kind in enumerate(KINDS):
        kap, psd, L = psd_along_altitude(kind, False, n)
        model = L * turbulence.lateral_unit_spectrum(kap, kind)
        ax[1 + j].loglog(kap, psd, "C0", lw=1, label=f"generated field ({n} x 2 profiles)")
        ax[1 + j].loglog(kap, model, "k--", label="MIL-HDBK-1797 lateral form")
        spectrum_axes(
            ax[1 + j], "kappa = Omega L_u", "PSD / sigma^2, m/rad", f"{kind}, L_u = {L:.0f} m"
        )
        sel = (kap > 0.5) & (kap < 30)
        numbers[f"{kind}_psd_ratio_median"] = float(np.median(psd[sel] / model[sel]))
        # Power in half-decade bands.
        for lo, hi in ((0.5, 1.58), (1.58, 5.0), (5.0, 15.8)):
            b = (kap >= lo) & (kap < hi)
            numbers[f"{kind}_band_{lo}_{hi}"] = float(np.sum(psd[b]) / np.sum(model[b]))
    save(fig, out / "turbulence.png")
    return numbers


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img" / "weather")
    ap.add_argument("--realisations", type=int, default=300)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    nums = fig_sounding(args.out)
    nums.update(fig_turbulence(args.out, args.realisations))
    nums.update(fig_vertical_turbulence(args.out, args.realisations))
    for k, v in nums.items():
        print(f"{k}: {v:.4f}")


if __name__ == "__main__":
    main()
