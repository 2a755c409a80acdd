import pytest
from scipy.stats import binomtest, fisher_exact

from equivdp3.analysis.exceptions import StatsInputError
from equivdp3.analysis.stats import (
    fisher_p,
    median,
    quantile,
    sample_sd,
    wilson_half_width,
    wilson_interval,
)


@pytest.mark.parametrize("n", [1, 7, 100, 150, 200, 300])
def test_wilson_matches_scipy(n):
    for k in sorted({0, 1, n // 3, n // 2, n - 1, n}):
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        lo, hi = wilson_interval(k, n)
        assert lo == pytest.approx(ci.low, abs=1e-12)
        assert hi == pytest.approx(ci.high, abs=1e-12)
    ci90 = binomtest(n // 2, n).proportion_ci(confidence_level=0.9, method="wilson")
    assert wilson_interval(n // 2, n, 0.9) == pytest.approx((ci90.low, ci90.high), abs=1e-12)


def test_wilson_hand_computed_paper_cells():
    # 79/100: z=1.959964, h = z sqrt(.79*.21/100 + z^2/40000) / (1 + z^2/100) = 0.07907
    assert 100 * wilson_half_width(79, 100) == pytest.approx(7.907, abs=1e-3)
    assert round(100 * wilson_half_width(100, 100), 2) == 1.85
    assert round(100 * wilson_half_width(127, 300), 2) == 5.56
    assert round(100 * wilson_half_width(75, 200), 2) == 6.65
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)


@pytest.mark.parametrize(("k", "n"), [(-1, 10), (11, 10), (0, 0), (1.5, 10)])
def test_wilson_rejects_bad_counts(k, n):
    with pytest.raises(StatsInputError):
        wilson_interval(k, n)


def test_fisher_matches_scipy_and_paper():
    for a, b in [((60, 100), (31, 100)), ((3, 17), (9, 20)), ((0, 5), (5, 5))]:
        table = [[a[0], a[1] - a[0]], [b[0], b[1] - b[0]]]
        assert fisher_p(*a, *b) == pytest.approx(fisher_exact(table).pvalue, rel=1e-12)
    # The paper's blind-control tests (Table blind and its text).
    assert fisher_p(60, 100, 31, 100) < 1e-4
    assert fisher_p(99, 100, 78, 100) < 1e-4
    assert round(fisher_p(90, 100, 92, 100), 2) == 0.81
    assert round(fisher_p(96, 100, 94, 100), 2) == 0.75
    assert fisher_p(76, 100, 62, 100) == pytest.approx(0.046, abs=0.002)
    # Hand-computed: [[3, 0], [0, 3]]: each extreme table has probability 1/C(6,3) = 1/20.
    assert fisher_p(3, 3, 0, 3) == pytest.approx(0.1)
    assert fisher_p(1, 2, 1, 2) == pytest.approx(1.0)
    with pytest.raises(StatsInputError):
        fisher_p(5, 4, 1, 2)


def test_small_summaries():
    assert median([3.0, 1.0, 2.0]) == 2.0 and median([1.0, 2.0, 3.0, 10.0]) == 2.5
    assert median([]) is None and sample_sd([1.0]) is None
    assert sample_sd([1.0, 3.0]) == pytest.approx(2**0.5)
    assert quantile([0.0, 10.0], 0.1) == pytest.approx(1.0)
