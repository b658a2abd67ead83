"""The Kaplan-Meier estimator against a textbook example and its invariants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cambrain.report.km import binomial_ci, kaplan_meier

# Freireich et al. (1963), 6-MP arm of the leukaemia remission trial, as in Klein &
# Moeschberger, "Survival Analysis", and Kleinbaum & Klein: weeks, 0 = censored.
WEEKS = [6, 6, 6, 6, 7, 9, 10, 10, 11, 13, 16, 17, 19, 20, 22, 23, 25, 32, 32, 34, 35]
RELAPSED = [1, 1, 1, 0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 0, 1, 1, 0, 0, 0, 0, 0]
# the textbook's table: time, at risk, deaths, S(t), Greenwood standard error
TABLE = [(6, 21, 3, 0.857, 0.076), (7, 17, 1, 0.807, 0.087), (10, 15, 1, 0.753, 0.096),
         (13, 12, 1, 0.690, 0.107), (16, 11, 1, 0.627, 0.114), (22, 7, 1, 0.538, 0.128),
         (23, 6, 1, 0.448, 0.135)]


def test_the_6mp_arm_gives_the_textbook_table():
    km = kaplan_meier(WEEKS, [bool(r) for r in RELAPSED])
    assert km.times.tolist() == [t for t, *_ in TABLE]
    assert km.at_risk.tolist() == [n for _, n, *_ in TABLE]
    assert km.deaths.tolist() == [d for _, _, d, *_ in TABLE]
    assert km.survival == pytest.approx([s for *_, s, _ in TABLE], abs=5e-4)
    assert km.greenwood_se == pytest.approx([se for *_, se in TABLE], abs=5e-4)
    assert km.median() == (23.0, 13.0, None)  # the upper band never falls to 0.5
    assert km.at(5) == 1.0 and km.at(6) == pytest.approx(18 / 21) and km.at(30) == km.at(23)


def test_the_log_log_band_at_the_first_death():
    """S = 18/21; se(log -log S) = sqrt(3 / (21 * 18)) / |log S|; 95 %: z = 1.95996."""
    km = kaplan_meier(WEEKS, [bool(r) for r in RELAPSED])
    s = 18 / 21
    width = 1.959964 * np.sqrt(3 / (21 * 18)) / abs(np.log(s))
    assert km.lower[0] == pytest.approx(s ** np.exp(width), abs=1e-6)
    assert km.upper[0] == pytest.approx(s ** np.exp(-width), abs=1e-6)
    assert (km.lower[0], km.upper[0]) == pytest.approx((0.620, 0.952), abs=1e-3)


durations = st.lists(st.tuples(st.integers(0, 50), st.booleans()), min_size=1, max_size=40)


@given(durations)
def test_the_curve_falls_and_the_band_holds_it(data):
    t, died = zip(*data, strict=True)
    km = kaplan_meier(list(t), list(died))
    assert np.all(np.diff(km.survival) <= 1e-12)
    assert np.all((km.lower >= 0) & (km.lower <= km.survival + 1e-12))
    assert np.all((km.upper <= 1) & (km.upper >= km.survival - 1e-12))
    assert len(km.times) == len(set(x for x, d in data if d))


@given(st.lists(st.integers(1, 50), min_size=1, max_size=40))
def test_without_censoring_it_is_the_share_still_alive(t):
    km = kaplan_meier(t, [True] * len(t))
    for u in range(0, 52):
        assert km.at(u) == pytest.approx(sum(x > u for x in t) / len(t))


def test_when_all_die_at_one_step_the_median_and_its_interval_are_that_step():
    km = kaplan_meier([2500] * 100, [True] * 100)
    assert km.median() == (2500.0, 2500.0, 2500.0)


@given(st.lists(st.integers(1, 50), min_size=1, max_size=40))
def test_when_every_run_dies_the_interval_ends_by_the_last_death(t):
    median, low, high = kaplan_meier(t, [True] * len(t)).median()
    assert low <= median <= high <= max(t)


def test_all_censored_is_all_alive_and_no_median():
    km = kaplan_meier([5, 9, 20000], [False, False, False])
    assert km.at(1e9) == 1.0 and km.median() == (None, None, None)


@pytest.mark.parametrize("args, message", [
    (([1, 2], [True]), "of one length"),
    (([-1], [True]), "finite and >= 0"),
    (([float("nan")], [True]), "finite and >= 0"),
])
def test_bad_input_is_refused(args, message):
    with pytest.raises(ValueError, match=message):
        kaplan_meier(*args)


def test_wilson_interval_known_value():
    """95 of 100: Wilson's 95 % interval is 88.8 %-97.8 %."""
    assert binomial_ci(95, 100) == pytest.approx((0.8883, 0.9785), abs=5e-4)
    assert binomial_ci(0, 0) == (0.0, 1.0)
