"""Statistics for Monte Carlo dispersion studies.

Every function works on plain 1-D numpy arrays holding one entry per Monte Carlo
sample. Failed samples must be filtered out by the caller beforehand; any NaN or
infinite value is rejected with a :class:`ValueError` naming the offending
argument, as are empty inputs and arrays of mismatched length.

Units are SI throughout; names carry their unit (``semi_major_m``,
``cep50_m``...). Impact coordinates are ``x`` = downrange and ``y`` =
crossrange, both in metres; angles are measured from +x toward +y.

Confidence intervals: :func:`quantile_ci` (a median or any quantile, exact and
distribution-free from order statistics, O(n)) and :func:`mean_ci` (Student t) are what
:meth:`chutesim.mc.result.MonteCarloResult.statistics` reports; :func:`bootstrap_ci`
(scipy's bootstrap) serves any other statistic but costs ``n_resamples`` passes over the
data.

``scipy`` is only needed by :func:`bootstrap_ci`, :func:`ci_half_width`,
:func:`quantile_ci`, :func:`mean_ci` and :func:`rank_correlation`, and is imported lazily by
them.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any, Union

import numpy as np

from chutesim.geo.longitude import unwrap_about_mean, wrap

__all__ = [
    "Ellipse",
    "bootstrap_ci",
    "cep",
    "ci_half_width",
    "covariance_ellipse",
    "describe",
    "footprint_summary",
    "mean_ci",
    "quantile_ci",
    "rank_correlation",
]

#: ``about=`` argument of :func:`cep`: ``"mean"`` or an ``(x0, y0)`` point in metres.
About = Union[str, Sequence[float]]

# Upper bound on the number of floats scipy.stats.bootstrap materialises at once.
_BOOTSTRAP_BATCH_FLOATS = 20_000_000


# --------------------------------------------------------------------------- validation


def _as_samples(values: Any, name: str, *, min_n: int = 1) -> np.ndarray:
    """Return ``values`` as a finite 1-D float array, or raise ValueError naming ``name``."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot be converted to a float array ({exc})") from exc
    if arr.ndim != 1:
        raise ValueError(
            f"{name}: expected a 1-D array (one entry per sample), got shape {arr.shape}"
        )
    if arr.size == 0:
        raise ValueError(f"{name}: empty input (no samples)")
    if arr.size < min_n:
        raise ValueError(f"{name}: need at least {min_n} samples, got {arr.size}")
    finite = np.isfinite(arr)
    if not finite.all():
        bad = np.flatnonzero(~finite)
        kind = "NaN" if np.isnan(arr[bad[0]]) else "infinite"
        raise ValueError(
            f"{name}: contains {bad.size} non-finite value(s) (first is {kind} at index "
            f"{bad[0]}); filter failed samples out before computing statistics"
        )
    return arr


def _same_length(**arrays: np.ndarray) -> None:
    lengths = {name: arr.size for name, arr in arrays.items()}
    if len(set(lengths.values())) > 1:
        desc = ", ".join(f"{name} has {n}" for name, n in lengths.items())
        raise ValueError(f"mismatched lengths: {desc} samples")


def _xy(x: Any, y: Any, *, min_n: int = 1) -> tuple[np.ndarray, np.ndarray]:
    xa = _as_samples(x, "x", min_n=min_n)
    ya = _as_samples(y, "y", min_n=min_n)
    _same_length(x=xa, y=ya)
    return xa, ya


def _check_level(level: float, name: str = "level") -> float:
    level = float(level)
    if not 0.0 < level < 1.0:
        raise ValueError(f"{name}: must be strictly between 0 and 1, got {level}")
    return level


def _point(p: Any, name: str) -> tuple[float, float]:
    try:
        px, py = (float(v) for v in p)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected an (x, y) pair of numbers, got {p!r}") from exc
    if not (math.isfinite(px) and math.isfinite(py)):
        raise ValueError(f"{name}: must be finite, got ({px}, {py})")
    return px, py


# --------------------------------------------------------------------------- describe


def describe(
    values: np.ndarray,
    percentiles: Sequence[float] = (1, 5, 50, 95, 99),
    *,
    longitude: bool = False,
) -> dict:
    """Summary statistics of one Monte Carlo output.

    Parameters
    ----------
    values:
        One value per successful sample (any unit; the result keeps it).
    percentiles:
        Percentiles in [0, 100] to report; each becomes a key ``f"p{q:g}"``
        (``p1``, ``p5``, ``p50``, ``p2.5``...), computed with numpy's default
        (linear) interpolation.
    longitude:
        The values are longitudes in degrees: a set spanning more than 180 deg is taken
        as one range across the antimeridian (shifted by whole turns to within 180 deg of
        its circular mean, :func:`chutesim.geo.longitude.unwrap_about_mean`), so that 179.9
        and -179.9 average to 180, not 0; ``mean``, ``min`` (the westernmost), ``max`` (the
        easternmost) and the percentiles are then written in [-180, 180], so across the
        antimeridian ``min`` > ``max``, as in an RFC 7946 bbox. A set that needs no shift
        is described exactly as without the flag.

    Returns
    -------
    dict
        ``n`` (int), ``mean``, ``std`` (sample standard deviation, ddof=1; NaN
        when n == 1), ``min``, ``max`` and one ``p<q>`` entry per percentile,
        all plain Python floats.
    """
    if longitude:
        v = _as_samples(values, "values")
        u = unwrap_about_mean(v)
        d = describe(u, percentiles)
        if u is v:
            return d
        return {k: x if k in ("n", "std") else float(wrap(x)) for k, x in d.items()}
    v = _as_samples(values, "values")
    q = np.asarray(percentiles, dtype=float).ravel()
    if q.size and (not np.isfinite(q).all() or q.min() < 0.0 or q.max() > 100.0):
        raise ValueError(f"percentiles: must lie in [0, 100], got {list(percentiles)}")
    out: dict[str, Any] = {
        "n": int(v.size),
        "mean": float(np.mean(v)),
        # ddof=1 is undefined for a single sample; report NaN rather than warn.
        "std": float(np.std(v, ddof=1)) if v.size > 1 else float("nan"),
        "min": float(np.min(v)),
        "max": float(np.max(v)),
    }
    if q.size:
        for qi, pv in zip(q, np.percentile(v, q)):
            out[f"p{qi:g}"] = float(pv)
    return out


# --------------------------------------------------------------------------- ellipse


def _gaussian_2d_content(n_sigma: float) -> float:
    """Probability that a 2-D Gaussian sample falls inside its n_sigma ellipse."""
    return float(-np.expm1(-0.5 * n_sigma * n_sigma))


@dataclass(frozen=True)
class Ellipse:
    """A covariance (confidence) ellipse of 2-D samples.

    Attributes
    ----------
    center:
        ``(x, y)`` of the ellipse centre, metres (the sample mean).
    semi_major_m, semi_minor_m:
        Semi axes, metres: ``n_sigma * sqrt(eigenvalue)`` of the sample covariance.
    angle_deg:
        Angle of the major axis from +x toward +y, degrees, in (-90, 90].
    n_sigma:
        Scale factor k (Mahalanobis radius) of the ellipse.
    probability:
        Probability content for a 2-D Gaussian: ``1 - exp(-k**2 / 2)``
        (0.3935 / 0.8647 / 0.9889 for k = 1 / 2 / 3).
    """

    center: tuple[float, float]
    semi_major_m: float
    semi_minor_m: float
    angle_deg: float
    n_sigma: float
    probability: float

    def points(self, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
        """``n`` points on the ellipse outline, closed (first == last), for plotting."""
        if int(n) < 2:
            raise ValueError(f"n: need at least 2 points, got {n}")
        t = np.linspace(0.0, 2.0 * np.pi, int(n))
        c, s = np.cos(np.radians(self.angle_deg)), np.sin(np.radians(self.angle_deg))
        u, v = self.semi_major_m * np.cos(t), self.semi_minor_m * np.sin(t)
        return self.center[0] + c * u - s * v, self.center[1] + s * u + c * v

    def contains(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Boolean mask of the points ``(x, y)`` lying inside or on the ellipse.

        A degenerate (zero-width) ellipse contains only the points on its axis segment.
        """
        xa, ya = _xy(x, y)
        c, s = np.cos(np.radians(self.angle_deg)), np.sin(np.radians(self.angle_deg))
        dx, dy = xa - self.center[0], ya - self.center[1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where(u == 0.0, 0.0, (u / self.semi_major_m) ** 2) + np.where(
                v == 0.0, 0.0, (v / self.semi_minor_m) ** 2
            )
        return q <= 1.0

    def to_dict(self) -> dict:
        """Plain-Python dict of the fields (JSON-serialisable; ``center`` as a list)."""
        d = asdict(self)
        d["center"] = [float(self.center[0]), float(self.center[1])]
        return d


def _ellipse_from_cov(mean: np.ndarray, cov: np.ndarray, n_sigma: float) -> Ellipse:
    evals, evecs = np.linalg.eigh(cov)  # ascending eigenvalues
    evals = np.clip(evals, 0.0, None)  # round-off can make a zero eigenvalue slightly negative
    major = evecs[:, 1]
    angle = math.degrees(math.atan2(major[1], major[0])) if evals[1] > 0.0 else 0.0
    # The major axis is a direction, not a vector: fold into (-90, 90].
    if angle <= -90.0:
        angle += 180.0
    elif angle > 90.0:
        angle -= 180.0
    return Ellipse(
        center=(float(mean[0]), float(mean[1])),
        semi_major_m=float(n_sigma * math.sqrt(evals[1])),
        semi_minor_m=float(n_sigma * math.sqrt(evals[0])),
        angle_deg=float(angle),
        n_sigma=float(n_sigma),
        probability=_gaussian_2d_content(n_sigma),
    )


def _check_n_sigma(n_sigma: float) -> float:
    k = float(n_sigma)
    if not (math.isfinite(k) and k > 0.0):
        raise ValueError(f"n_sigma: must be a positive finite number, got {n_sigma!r}")
    return k


def covariance_ellipse(x: np.ndarray, y: np.ndarray, n_sigma: float) -> Ellipse:
    """The ``n_sigma`` covariance ellipse of the 2-D samples ``(x, y)``.

    The ellipse is centred on the sample mean; its axes are the eigenvectors of
    the sample covariance (ddof=1), with semi axes ``n_sigma * sqrt(eigenvalue)``.
    It is the set of points at Mahalanobis distance <= ``n_sigma``, and contains
    a fraction ``1 - exp(-n_sigma**2 / 2)`` of a 2-D Gaussian.

    Parameters
    ----------
    x, y:
        Downrange and crossrange coordinates, metres (at least 2 samples).
    n_sigma:
        Scale k > 0 of the ellipse (1, 2, 3... "sigma").
    """
    xa, ya = _xy(x, y, min_n=2)
    k = _check_n_sigma(n_sigma)
    return _ellipse_from_cov(np.array([xa.mean(), ya.mean()]), np.cov(xa, ya), k)


# --------------------------------------------------------------------------- CEP


def _radial_miss_m(xa: np.ndarray, ya: np.ndarray, about: About) -> np.ndarray:
    if isinstance(about, str):
        if about != "mean":
            raise ValueError(f"about: expected 'mean' or an (x0, y0) point, got {about!r}")
        x0, y0 = float(xa.mean()), float(ya.mean())
    else:
        x0, y0 = _point(about, "about")
    return np.hypot(xa - x0, ya - y0)


def cep(x: np.ndarray, y: np.ndarray, level: float = 0.5, about: About = "mean") -> float:
    """Empirical circular containment radius, metres.

    The ``level`` quantile (numpy's linear interpolation) of the radial miss
    distance ``hypot(x - x0, y - y0)``: ``level=0.5`` gives the CEP (CEP50),
    ``level=0.9`` the CEP90...

    Parameters
    ----------
    x, y:
        Downrange and crossrange impact coordinates, metres.
    level:
        Containment probability, strictly between 0 and 1.
    about:
        ``"mean"`` to measure about the sample mean point (precision), or an
        ``(x0, y0)`` aim point in metres (accuracy, includes the mean offset).
    """
    xa, ya = _xy(x, y)
    p = _check_level(level)
    return float(np.quantile(_radial_miss_m(xa, ya, about), p))


# --------------------------------------------------------------------------- analytic CIs


def quantile_ci(values: np.ndarray, q: float = 0.5, level: float = 0.95) -> tuple[float, float]:
    """Distribution-free confidence interval ``(low, high)`` of the ``q`` quantile.

    The classical order-statistic interval: with ``B ~ Binomial(n, q)`` the number of
    samples below the true quantile, ``low`` is the order statistic of (1-based) rank
    ``l = B.ppf((1 - level) / 2)`` and ``high`` the one of rank ``u = B.ppf((1 + level) / 2)
    + 1``. For any continuous distribution the true quantile lies in
    ``[X(l), X(u)]`` with probability ``P(l <= B < u) >= level`` exactly (not only
    asymptotically; with ties the coverage can only be higher), so the interval is valid
    at every n and needs no resampling or seed. The two order statistics come from one
    ``np.partition`` (O(n) time, one copy of ``values``).

    When n is too small for the level (``l`` would be 0 or ``u`` would exceed n: for the
    median at 95 % that is n <= 5), the bound is clipped to the sample minimum / maximum,
    whose coverage is then below ``level``: ``1 - 2 * 0.5**n`` for the median.

    Parameters
    ----------
    values:
        One value per sample (at least 2).
    q:
        Quantile, strictly between 0 and 1 (0.5: the median).
    level:
        Confidence level, strictly between 0 and 1.
    """
    from scipy import stats

    v = _as_samples(values, "values", min_n=2)
    p = _check_level(q, "q")
    a = 1.0 - _check_level(level)
    n = int(v.size)
    lo_rank = int(stats.binom.ppf(0.5 * a, n, p))  # 1-based rank of the lower bound
    hi_rank = int(stats.binom.ppf(1.0 - 0.5 * a, n, p)) + 1  # 1-based rank of the upper
    lo = min(max(lo_rank, 1), n) - 1
    hi = max(min(hi_rank, n), 1) - 1
    part = np.partition(v, [lo, hi] if lo != hi else [lo])
    return float(part[lo]), float(part[hi])


def mean_ci(
    values: np.ndarray, level: float = 0.95, *, longitude: bool = False
) -> tuple[float, float]:
    """Student-t confidence interval ``(low, high)`` of the mean (of longitudes in degrees,
    with ``longitude``: as :func:`describe` takes them, the ends written in [-180, 180]).

    ``mean -+ t * s / sqrt(n)`` with ``s`` the sample standard deviation (ddof=1) and ``t``
    the ``(1 + level) / 2`` quantile of Student's t with n - 1 degrees of freedom. Exact
    for normal samples, asymptotically exact for any finite-variance distribution (central
    limit theorem); at Monte Carlo sizes it equals the bootstrap percentile interval to
    within the bootstrap's own resampling noise, in one pass over the data. Constant
    values give ``(mean, mean)``.

    Parameters
    ----------
    values:
        One value per sample (at least 2).
    level:
        Confidence level, strictly between 0 and 1.
    """
    from scipy import stats

    v = _as_samples(values, "values", min_n=2)
    if longitude:
        u = unwrap_about_mean(v)
        if u is not v:
            lo, hi = mean_ci(u, level)
            return float(wrap(lo)), float(wrap(hi))
    p = _check_level(level)
    n = int(v.size)
    m = float(np.mean(v))
    half = float(stats.t.ppf(0.5 * (1.0 + p), n - 1)) * float(np.std(v, ddof=1)) / math.sqrt(n)
    return m - half, m + half


# --------------------------------------------------------------------------- bootstrap


def _scipy_bootstrap_rng_kw() -> str:
    # scipy >= 1.15 takes ``rng=``; older versions only ``random_state=``.
    from scipy import stats

    return "rng" if "rng" in inspect.signature(stats.bootstrap).parameters else "random_state"


def bootstrap_ci(
    values: np.ndarray,
    statistic: Callable[..., Any] = np.mean,
    level: float = 0.95,
    n_resamples: int = 2000,
    seed: int | None = 0,
    *,
    method: str = "percentile",
) -> tuple[float, float]:
    """Bootstrap confidence interval ``(low, high)`` of ``statistic(values)``.

    Uses :func:`scipy.stats.bootstrap` with a ``numpy.random.Generator`` seeded
    with ``seed``, so a given (values, seed) pair always gives the same interval.

    Parameters
    ----------
    values:
        One value per sample (at least 2).
    statistic:
        Reduces a 1-D array to a scalar. If it accepts an ``axis`` keyword
        (``np.mean``, ``np.median``, ``np.std``...) it is evaluated vectorised;
        otherwise it is called once per resample.
    level:
        Confidence level, strictly between 0 and 1.
    n_resamples:
        Number of bootstrap resamples.
    seed:
        Seed of the resampling generator (``None``: fresh OS entropy).
    method:
        ``"percentile"`` (default), ``"basic"`` or ``"BCa"`` (see scipy).
    """
    from scipy import stats

    v = _as_samples(values, "values", min_n=2)
    p = _check_level(level)
    n_resamples = int(n_resamples)
    if n_resamples < 1:
        raise ValueError(f"n_resamples: must be >= 1, got {n_resamples}")
    rng = np.random.default_rng(seed)
    res = stats.bootstrap(
        (v,),
        statistic,
        n_resamples=n_resamples,
        batch=max(1, _BOOTSTRAP_BATCH_FLOATS // v.size),
        confidence_level=p,
        method=method,
        **{_scipy_bootstrap_rng_kw(): rng},
    )
    ci = res.confidence_interval
    return float(ci.low), float(ci.high)


def ci_half_width(
    values: np.ndarray,
    statistic: Callable[..., Any] = np.mean,
    level: float = 0.95,
    n_resamples: int = 2000,
    seed: int | None = 0,
    *,
    method: str = "percentile",
) -> float:
    """Half width ``(high - low) / 2`` of :func:`bootstrap_ci`, in the unit of ``values``.

    Intended for run-until-converged loops: keep adding samples until the half
    width drops below a tolerance (absolute, or relative to ``statistic(values)``).
    """
    low, high = bootstrap_ci(values, statistic, level, n_resamples, seed, method=method)
    return 0.5 * (high - low)


# --------------------------------------------------------------------------- sensitivity


def rank_correlation(
    inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray]
) -> dict[str, dict[str, float]]:
    """Spearman rank correlation of every input with every output.

    Parameters
    ----------
    inputs:
        Dispersed input name -> sampled values (one per successful sample).
    outputs:
        Output name -> values, same samples in the same order.

    Returns
    -------
    dict
        ``result[input_name][output_name]`` in [-1, 1]. A constant input or
        output (no variation, hence no ranking information) gives 0.0.
    """
    from scipy import stats

    if not inputs:
        raise ValueError("inputs: empty (no input variables)")
    if not outputs:
        raise ValueError("outputs: empty (no output variables)")
    ins = {k: _as_samples(v, f"inputs[{k!r}]") for k, v in inputs.items()}
    outs = {k: _as_samples(v, f"outputs[{k!r}]") for k, v in outputs.items()}
    _same_length(
        **{f"inputs[{k!r}]": v for k, v in ins.items()},
        **{f"outputs[{k!r}]": v for k, v in outs.items()},
    )

    result = {name: dict.fromkeys(outs, 0.0) for name in ins}
    # Constant columns have no ranks to correlate: leave them at 0.0 and keep
    # them out of spearmanr, which would return NaN with a ConstantInputWarning.
    var_in = [k for k, v in ins.items() if np.ptp(v) > 0.0]
    var_out = [k for k, v in outs.items() if np.ptp(v) > 0.0]
    if not var_in or not var_out:
        return result
    columns = np.column_stack([ins[k] for k in var_in] + [outs[k] for k in var_out])
    rho = stats.spearmanr(columns, axis=0)[0]
    if np.ndim(rho) == 0:  # with exactly 2 columns spearmanr returns a scalar
        rho = np.array([[1.0, rho], [rho, 1.0]])
    n_in = len(var_in)
    for i, name_in in enumerate(var_in):
        for j, name_out in enumerate(var_out):
            result[name_in][name_out] = float(rho[i, n_in + j])
    return result


# --------------------------------------------------------------------------- footprint


def footprint_summary(x: np.ndarray, y: np.ndarray, aim: Sequence[float] = (0.0, 0.0)) -> dict:
    """Summary of an impact footprint.

    Parameters
    ----------
    x, y:
        Downrange and crossrange impact coordinates, metres (at least 2 samples).
    aim:
        Aim (target) point ``(x0, y0)``, metres.

    Returns
    -------
    dict
        ``n``; ``mean_x_m``, ``mean_y_m``, ``std_x_m``, ``std_y_m`` (ddof=1);
        ``corr_xy`` (Pearson; 0.0 if either coordinate is constant);
        ``ellipses``: ``{"1sigma": ..., "2sigma": ..., "3sigma": ...}`` as
        :meth:`Ellipse.to_dict` dicts; ``cep50_m``, ``cep90_m`` about the mean
        point; ``aim_m`` ``[x0, y0]``, ``mean_miss_m`` (distance from the aim to
        the mean point) and ``cep50_aim_m``, ``cep90_aim_m`` about the aim point.
    """
    xa, ya = _xy(x, y, min_n=2)
    aim_xy = _point(aim, "aim")
    mean = np.array([xa.mean(), ya.mean()])
    cov = np.cov(xa, ya)
    sx, sy = math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])
    corr = float(np.clip(cov[0, 1] / (sx * sy), -1.0, 1.0)) if sx > 0.0 and sy > 0.0 else 0.0
    r_mean = _radial_miss_m(xa, ya, "mean")
    r_aim = _radial_miss_m(xa, ya, aim_xy)
    cep_mean = np.quantile(r_mean, [0.5, 0.9])
    cep_aim = np.quantile(r_aim, [0.5, 0.9])
    return {
        "n": int(xa.size),
        "mean_x_m": float(mean[0]),
        "mean_y_m": float(mean[1]),
        "std_x_m": sx,
        "std_y_m": sy,
        "corr_xy": corr,
        "ellipses": {
            f"{k}sigma": _ellipse_from_cov(mean, cov, float(k)).to_dict() for k in (1, 2, 3)
        },
        "cep50_m": float(cep_mean[0]),
        "cep90_m": float(cep_mean[1]),
        "aim_m": [aim_xy[0], aim_xy[1]],
        "mean_miss_m": float(math.hypot(mean[0] - aim_xy[0], mean[1] - aim_xy[1])),
        "cep50_aim_m": float(cep_aim[0]),
        "cep90_aim_m": float(cep_aim[1]),
    }
