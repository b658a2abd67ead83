"""The Kaplan-Meier estimator with Greenwood's variance and log-log confidence bands.

Survival here is steps until the battery ran empty: a run that reached ``max_steps`` (or
stopped for any reason other than an empty battery) is *censored* at its last step, not
a death, so "alive at 20,000" is never counted as "died at 20,000".

For distinct death times t_i with n_i runs at risk and d_i deaths:

- S(t) = prod_{t_i <= t} (1 - d_i / n_i)
- Greenwood: Var S(t) = S(t)^2 * sum_{t_i <= t} d_i / (n_i (n_i - d_i))
- log-log band (Kalbfleisch & Prentice), which stays inside [0, 1]:
  S(t) ** exp(+-z * se / log S(t)), se = sqrt(sum d_i / (n_i (n_i - d_i)))
- median: the first t with S(t) <= 0.5; its confidence interval (Brookmeyer & Crowley) is
  where the upper and the lower band first fall to 0.5 or below (None: not reached); where
  every run has died (S = 0) both bands are 0, so the interval ends by the last death.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import attrs
import numpy as np


@attrs.frozen(eq=False)
class KaplanMeier:
    """The estimate at each distinct death time (``times``, ascending)."""

    times: np.ndarray
    at_risk: np.ndarray
    deaths: np.ndarray
    survival: np.ndarray
    greenwood_se: np.ndarray  # standard error of S(t)
    lower: np.ndarray
    upper: np.ndarray
    n: int
    level: float

    def at(self, t: float) -> float:
        """S(t): the estimate just after time ``t`` (1 before the first death)."""
        i = np.searchsorted(self.times, t, side="right")
        return 1.0 if i == 0 else float(self.survival[i - 1])

    def median(self) -> tuple[float | None, float | None, float | None]:
        """(median, lower, upper); None where the curve or band never reaches 0.5."""
        return (_first_below(self.times, self.survival), _first_below(self.times, self.lower),
                _first_below(self.times, self.upper))

    def step_xy(self, end: float) -> tuple[np.ndarray, np.ndarray]:
        """x, y of the curve as a step function from 0 to ``end`` (for drawing)."""
        x = np.concatenate([[0.0], np.repeat(self.times, 2), [end]])
        y = np.concatenate([[1.0, 1.0], np.repeat(self.survival, 2)])[:len(x)]
        return x, y


def _first_below(times: np.ndarray, values: np.ndarray) -> float | None:
    hit = np.flatnonzero(values <= 0.5 + 1e-12)
    return float(times[hit[0]]) if len(hit) else None


def kaplan_meier(durations: np.ndarray | list[float], died: np.ndarray | list[bool],
                 level: float = 0.95) -> KaplanMeier:
    """The estimate from each run's ``durations`` and whether it ``died`` then (False:
    censored). A death and a censoring at the same time: the death is counted first."""
    t = np.asarray(durations, dtype=float)
    e = np.asarray(died, dtype=bool)
    if t.shape != e.shape or t.ndim != 1:
        raise ValueError(f"durations and died must be 1-D and of one length, got "
                         f"{t.shape} and {e.shape}")
    if len(t) and (not np.all(np.isfinite(t)) or t.min() < 0):
        raise ValueError("durations must be finite and >= 0")
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    times = np.unique(t[e])
    at_risk = np.array([(t >= u).sum() for u in times], dtype=float)
    deaths = np.array([(t[e] == u).sum() for u in times], dtype=float)
    survival = np.cumprod(1.0 - deaths / at_risk)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = deaths / (at_risk * (at_risk - deaths))  # inf once everyone has died
        cum = np.cumsum(terms)
        se = survival * np.sqrt(cum)
        z = NormalDist().inv_cdf(0.5 + level / 2)
        log_s = np.log(survival)
        spread = z * np.sqrt(cum) / log_s  # < 0; nan where S = 1 or S = 0
        lower = survival ** np.exp(-spread)
        upper = survival ** np.exp(spread)
    # once every run has died the curve is 0 with no run left to doubt it: the band
    # closes there (carrying the last band on would put the median's upper limit beyond
    # the last death: "not reached" for 100 runs that all died at step 2,500)
    zero = survival <= 0
    se = np.where(zero, 0.0, se)
    lower = np.where(zero, 0.0, lower)
    upper = np.where(zero, 0.0, upper)
    upper = np.where(np.isnan(upper), 1.0, upper)
    lower = np.where(np.isnan(lower), 0.0, lower)
    return KaplanMeier(times, at_risk, deaths, survival, se, lower, upper, len(t), level)


def binomial_ci(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson's interval for a share k / n (None-free: (0, 1) when n = 0)."""
    if n == 0:
        return 0.0, 1.0
    z = NormalDist().inv_cdf(0.5 + level / 2)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)
