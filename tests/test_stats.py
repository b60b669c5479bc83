"""The paper's tests against answers computed by hand: Kruskal-Wallis, chi-square, Dunn-Holm,
mean ranks; the undefined cases give NaN; CD diagrams are written as PNG."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as ss

from neatnc_mj.studies import stats as st

# Three groups with ties (three 2s, two 4s, two 5s, two 8s), N = 14.
TIED = {"a": [1, 2, 2, 3, 5], "b": [2, 4, 4, 6], "c": [5, 7, 8, 8, 9]}
# Their pooled ranks, worked out by hand (ties get the mean of the ranks they span).
TIED_RANKS = {"a": [1, 3, 3, 5, 8.5], "b": [3, 6.5, 6.5, 10], "c": [8.5, 11, 12.5, 12.5, 14]}
TIES = [3, 2, 2, 2]  # sizes of the tie groups


def test_hand_ranks_are_right() -> None:
    pooled = np.concatenate([TIED[k] for k in TIED])
    np.testing.assert_array_equal(
        ss.rankdata(pooled), np.concatenate([TIED_RANKS[k] for k in TIED])
    )


def test_kruskal_matches_rank_sum_formula() -> None:
    n_total = 14
    # H = 12 / (N (N + 1)) * sum(R_i^2 / n_i) - 3 (N + 1), divided by the tie correction
    # C = 1 - sum(t^3 - t) / (N^3 - N); p from chi-square with k - 1 = 2 df.
    h = 12 / (n_total * (n_total + 1)) * sum(
        sum(r) ** 2 / len(r) for r in TIED_RANKS.values()
    ) - 3 * (n_total + 1)
    c = 1 - sum(t**3 - t for t in TIES) / (n_total**3 - n_total)
    assert [sum(r) for r in TIED_RANKS.values()] == [20.5, 26, 58.5]
    assert st.kruskal_p(TIED) == pytest.approx(ss.chi2.sf(h / c, 2), rel=1e-12, abs=1e-12)
    # NaN values and empty groups are dropped, not counted
    padded = {**TIED, "a": [*TIED["a"], math.nan], "empty": []}
    assert st.kruskal_p(padded) == pytest.approx(st.kruskal_p(TIED), abs=1e-15)


def test_kruskal_undefined_is_nan() -> None:
    assert math.isnan(st.kruskal_p({"a": [1, 2, 3]}))
    assert math.isnan(st.kruskal_p({"a": [1, 2, 3], "b": []}))
    assert math.isnan(st.kruskal_p({"a": [4, 4], "b": [4, 4, 4]}))
    assert math.isnan(st.kruskal_p({}))
    assert st.kruskal_undefined({"a": [4, 4], "b": [4]}) == "all values are identical"
    assert st.kruskal_undefined(TIED) is None


def test_chi_square_3x2_by_hand() -> None:
    succ = {
        "a": [True] * 8 + [False] * 2,
        "b": [True] * 5 + [False] * 5,
        "c": [True] * 2 + [False] * 8,
    }
    observed = np.array([[8, 2], [5, 5], [2, 8]])
    expected = observed.sum(1, keepdims=True) * observed.sum(0) / observed.sum()
    chi2 = ((observed - expected) ** 2 / expected).sum()
    assert chi2 == pytest.approx(7.2)  # every expected count is 5; six cells of 3^2 / 5
    p = ss.chi2.sf(chi2, 2)
    assert p == pytest.approx(math.exp(-3.6), rel=1e-12)  # chi2(2 df).sf(x) = exp(-x / 2)
    assert st.chi_square_p(succ) == pytest.approx(p, rel=1e-12, abs=1e-12)
    np.testing.assert_array_equal(st.contingency_table(succ).to_numpy(), observed)


def test_chi_square_2x2_uses_yates() -> None:
    succ = {"a": [True] * 8 + [False] * 2, "b": [True] * 2 + [False] * 8}
    # E = 5 in every cell, |O - E| = 3: Yates gives 4 * (3 - 0.5)^2 / 5 = 5.0, df 1
    assert st.chi_square_p(succ) == pytest.approx(ss.chi2.sf(5.0, 1), rel=1e-12)
    assert st.chi_square_p(succ) != pytest.approx(ss.chi2.sf(7.2, 1))  # the uncorrected one


def test_chi_square_undefined_is_nan() -> None:
    assert math.isnan(st.chi_square_p({"a": [True, True], "b": [True]}))
    assert math.isnan(st.chi_square_p({"a": [False, False], "b": [False]}))
    assert math.isnan(st.chi_square_p({"a": [True, False]}))
    assert math.isnan(st.chi_square_p({"a": [True, False], "b": []}))
    assert st.chi_square_undefined({"a": [True], "b": [True]}) == "every run succeeded"
    assert st.chi_square_undefined({"a": [False], "b": [False]}) == "no run succeeded"


def _dunn_by_hand(groups: dict[str, list[float]]) -> dict[tuple[str, str], float]:
    """Dunn's z with the tie correction, two-sided normal p, then Holm's step-down."""
    names = list(groups)
    pooled = np.concatenate([groups[k] for k in names])
    n = len(pooled)
    ranks = ss.rankdata(pooled)
    parts = np.split(ranks, np.cumsum([len(groups[k]) for k in names])[:-1])
    rbar = {k: r.mean() for k, r in zip(names, parts, strict=True)}
    _, counts = np.unique(pooled, return_counts=True)
    var = n * (n + 1) / 12 - (counts**3 - counts).sum() / (12 * (n - 1))
    raw = {}
    for i, j in itertools.combinations(names, 2):
        z = (rbar[i] - rbar[j]) / math.sqrt(var * (1 / len(groups[i]) + 1 / len(groups[j])))
        raw[i, j] = 2 * ss.norm.sf(abs(z))
    order = sorted(raw, key=raw.get)
    m = len(order)
    holm, running = {}, 0.0
    for rank, pair in enumerate(order):
        running = max(running, min(1.0, (m - rank) * raw[pair]))
        holm[pair] = running
    return holm


def test_dunn_holm_matches_independent_implementation() -> None:
    groups = {"c": TIED["c"], "a": TIED["a"], "b": TIED["b"]}  # order kept, not sorted
    d = st.dunn(groups)
    assert list(d.index) == list(d.columns) == ["c", "a", "b"]
    np.testing.assert_array_equal(np.diag(d.to_numpy()), 1.0)
    for (i, j), p in _dunn_by_hand(groups).items():
        assert d.loc[i, j] == pytest.approx(p, rel=1e-12, abs=1e-12)
        assert d.loc[j, i] == d.loc[i, j]
    # with no adjustment, the smallest p is the raw one, a third of its Holm value here
    raw = st.dunn(groups, p_adjust=None)
    assert raw.loc["a", "c"] == pytest.approx(d.loc["a", "c"] / 3, rel=1e-12)


def test_dunn_undefined_is_nan_off_diagonal() -> None:
    d = st.dunn({"a": [1, 1], "b": [1, 1, 1]})
    assert d.loc["a", "a"] == 1.0
    assert math.isnan(d.loc["a", "b"])


def test_mean_ranks_by_hand_both_directions() -> None:
    groups = {"x": [10, 20], "y": [30, 30], "z": [5]}
    # ascending: 5 -> 1, 10 -> 2, 20 -> 3, 30, 30 -> 4.5
    assert st.mean_ranks(groups, higher_is_better=False) == {"x": 2.5, "y": 4.5, "z": 1.0}
    # descending: 30, 30 -> 1.5, 20 -> 3, 10 -> 4, 5 -> 5
    assert st.mean_ranks(groups, higher_is_better=True) == {"x": 3.5, "y": 1.5, "z": 5.0}
    assert st.mean_ranks({"x": []}, higher_is_better=True) == {}


def test_maze_tests_uses_rows() -> None:
    rows = [
        {"algo": a, "maze": "smaze", "fitness": f, "path_length": 100.0 + f, "success": f > 4}
        for a, vals in TIED.items()
        for f in vals
    ]
    t = st.maze_tests(rows)
    assert t["n"] == {"a": 5, "b": 4, "c": 5}
    assert t["fitness"] == st.kruskal_p(TIED)
    # path lengths of the successful runs only (fitness > 4); a shift keeps the ranks
    assert t["path"] == pytest.approx(
        st.kruskal_p({a: [f for f in v if f > 4] for a, v in TIED.items()}), rel=1e-12
    )
    succ = {a: [f > 4 for f in v] for a, v in TIED.items()}
    assert t["success"] == st.chi_square_p(succ)
    assert t["undefined"] == {"fitness": None, "path": None, "success": None}
    with pytest.raises(ValueError, match="one maze"):
        st.maze_tests([*rows, {**rows[0], "maze": "zigzag"}])


def test_sort_algos_paper_order_first() -> None:
    assert st.sort_algos(["ppo", "zz", "neat", "aa", "neat-nc"]) == [
        "neat-nc",
        "neat",
        "ppo",
        "aa",
        "zz",
    ]


@pytest.mark.parametrize(
    "groups",
    [
        TIED,
        {"a": [1.0, 2.0, 3.0], "b": [4.0, 5.0, 6.0]},  # two algorithms
        {"a": [1.0, 1.0], "b": [1.0, 1.0], "c": [1.0]},  # Dunn undefined: no difference
        {"a": [1.0, 2.0], "b": [1.5, 2.5]},  # every p is 1
    ],
)
def test_cd_diagram_writes_png(groups: dict[str, list[float]], tmp_path: Path) -> None:
    out = st.cd_diagram(groups, True, tmp_path / "cd.png", "title")
    assert out == tmp_path / "cd.png"
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n")
    assert len(data) > 2000
    assert [p.name for p in tmp_path.iterdir()] == ["cd.png"]  # no temporary file left


def test_cd_diagram_without_values_raises(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no values"):
        st.cd_diagram({"a": []}, True, tmp_path / "cd.png", "empty")
    assert not (tmp_path / "cd.png").exists()


# Comparisons over runs: against scipy and against answers worked out by hand.


def test_per_run_rates() -> None:
    np.testing.assert_array_equal(st.per_run_rates([18, 0, 16], 20), [0.9, 0.0, 0.8])
    np.testing.assert_array_equal(st.per_run_rates([1, 3], [2, 4]), [0.5, 0.75])
    with pytest.raises(ValueError, match="successes"):
        st.per_run_rates([21], 20)


def test_permutation_p_by_hand() -> None:
    # [1, 2] against [3, 4]: the 6 splits of {1, 2, 3, 4} give mean(a) - mean(b) = -2, -1, 0, 0,
    # 1, 2; the observed -2 is the lowest of 6, so two-sided p = 2 * 1/6
    assert st.permutation_p([1, 2], [3, 4]) == pytest.approx(1 / 3, abs=1e-12)
    # 5 runs a side, completely separated: 2 of the 252 splits are as extreme
    assert st.permutation_p([1, 1, 1, 1, 0.9], [0, 0, 0, 0, 0.1]) == pytest.approx(2 / 252)
    assert math.isnan(st.permutation_p([0.5, 0.5], [0.5]))
    assert math.isnan(st.permutation_p([], [1.0]))


def test_permutation_p_over_runs_of_the_robustness_study() -> None:
    # docs/robustness.md, S maze at the default level, 20 episodes a run: evolved under the
    # perturbations with 3 episodes a generation against the nominal grid winners, seeds 0-4
    a = st.per_run_rates([18, 0, 16, 14, 16], 20)
    b = st.per_run_rates([12, 17, 0, 0, 6], 20)
    p = st.permutation_p(a, b)
    # every one of the C(10, 5) = 252 splits, enumerated here
    pooled = np.concatenate([a, b])
    obs = a.mean() - b.mean()
    diffs = []
    for idx in itertools.combinations(range(10), 5):
        mask = np.zeros(10, bool)
        mask[list(idx)] = True
        diffs.append(pooled[mask].mean() - pooled[~mask].mean())
    diffs = np.array(diffs)
    eps = 1e-12
    by_hand = min(1.0, 2 * min(np.mean(diffs >= obs - eps), np.mean(diffs <= obs + eps)))
    assert p == pytest.approx(by_hand, abs=1e-12)
    assert p == pytest.approx(66 / 252, abs=1e-12)  # far from the pooled Fisher p of 7e-5
    assert st.mann_whitney_p(a, b) == pytest.approx(ss.mannwhitneyu(a, b).pvalue)


def test_paired_permutation_p_by_hand() -> None:
    # differences 6, 0, 2, 2, 6 (20 episodes a run): of the 32 sign flips only all + and all -
    # (each twice: the zero's sign) reach |sum| = 16, so p = 4/32
    a, b = [17, 6, 14, 18, 18], [11, 6, 12, 16, 12]
    assert st.paired_permutation_p(a, b) == pytest.approx(4 / 32, abs=1e-12)
    assert math.isnan(st.paired_permutation_p([1, 2], [1, 2]))
    with pytest.raises(ValueError, match="equal lengths"):
        st.paired_permutation_p([1, 2], [1])


def test_permutation_p_samples_above_the_exact_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(st, "EXACT_LIMIT", 100)
    rng = np.random.default_rng(1)
    a, b = rng.random(8), rng.random(8) + 0.3  # C(16, 8) = 12,870 splits: sampled
    p = st.permutation_p(a, b)
    assert p == st.permutation_p(a, b)  # seeded
    ref = ss.permutation_test(
        (a, b), lambda x, y: x.mean() - y.mean(), n_resamples=np.inf, permutation_type="independent"
    ).pvalue
    assert abs(p - ref) < 0.1


def test_mann_whitney_p_is_scipys() -> None:
    a, b = [0.1, 0.4, 0.35, 0.8], [0.6, 0.9, 0.7, 0.95, 0.5]
    assert st.mann_whitney_p(a, b) == ss.mannwhitneyu(a, b, alternative="two-sided").pvalue
    # by hand, no ties: U of a counts the pairs (x in a, y in b) with x > y: 0.8 > 0.6, 0.7, 0.5
    assert ss.mannwhitneyu(a, b).statistic == 3
    # exact: of the C(9, 4) = 126 orderings, 1 + 1 + 2 + 3 = 7 give U <= 3 (the partitions of
    # 0, 1, 2, 3 into at most 4 parts), so two-sided p = 14/126
    assert st.mann_whitney_p(a, b) == pytest.approx(14 / 126)
    assert math.isnan(st.mann_whitney_p([1.0], [1.0, 1.0]))


def test_bootstrap_ci_resamples_runs() -> None:
    x = [0.9, 0.0, 0.8, 0.7, 0.8]
    lo, hi = st.bootstrap_ci(x)
    ref = ss.bootstrap(
        (np.array(x),), np.mean, n_resamples=10_000, method="percentile",
        rng=np.random.default_rng(0),
    ).confidence_interval  # fmt: skip
    assert (lo, hi) == (ref.low, ref.high)
    assert 0.0 <= lo < np.mean(x) < hi <= 0.9
    assert st.bootstrap_ci([0.4]) == (0.4, 0.4)
    assert st.bootstrap_ci([1.0, 1.0, 1.0]) == (1.0, 1.0)
    assert all(math.isnan(v) for v in st.bootstrap_ci([]))


def test_bootstrap_ci_of_two_values_by_hand() -> None:
    # runs [0, 1]: a resample of 2 has mean 0 (1/4), 0.5 (1/2) or 1 (1/4), so the 95%
    # percentile interval is [0, 1] and the 40% one (30th to 70th percentile) is [0.5, 0.5]
    assert st.bootstrap_ci([0.0, 1.0]) == (0.0, 1.0)
    assert st.bootstrap_ci([0.0, 1.0], confidence=0.4) == (0.5, 0.5)


def test_bootstrap_diff_ci() -> None:
    a, b = [0.9, 0.0, 0.8, 0.7, 0.8], [0.6, 0.85, 0.0, 0.0, 0.3]
    lo, hi = st.bootstrap_diff_ci(a, b)
    assert lo < np.mean(a) - np.mean(b) < hi and lo < 0 < hi
    assert st.bootstrap_diff_ci([1, 1], [0.5]) == (0.5, 0.5)
    c = st.compare_runs(a, b)
    assert c["diff_ci"] == (lo, hi) and c["diff"] == pytest.approx(0.29)
    assert c["permutation_p"] == st.permutation_p(a, b)


def test_pooled_interval_is_clopper_pearson() -> None:
    # k = 0: the upper bound solves (1 - p)^n = alpha / 2
    lo, hi = st.pooled_interval(0, 10)
    assert lo == 0 and hi == pytest.approx(1 - 0.025 ** (1 / 10))
    lo, hi = st.pooled_interval(64, 100)
    assert lo == pytest.approx(ss.beta.ppf(0.025, 64, 37)) and hi == pytest.approx(
        ss.beta.ppf(0.975, 65, 36)
    )


@pytest.mark.parametrize(
    "a, b",
    [
        ([0.9, 0.0, 0.8, 0.7, 0.8], [0.6, 0.85, 0.0, 0.0, 0.3]),
        ([0.34, 0.58, 0.41, 0.37, 0.58], [0.0, 0.02, 0.42, 0.02, 0.0]),
        ([0.1, 0.4, 0.35], [0.6, 0.9, 0.7, 0.95]),
        ([1.0, 1.0, 1.0, 0.0], [1.0, 1.0, 1.0, 1.0, 1.0]),
        (list(np.linspace(0, 1, 7)), list(np.linspace(0.2, 0.9, 6))),
    ],
)
def test_permutation_p_equals_scipys_exact_test(a: list[float], b: list[float]) -> None:
    ref = ss.permutation_test(
        (np.array(a), np.array(b)), lambda x, y, axis=-1: x.mean(axis) - y.mean(axis),
        permutation_type="independent", n_resamples=np.inf, vectorized=True,
    ).pvalue  # fmt: skip
    assert st.permutation_p(a, b) == pytest.approx(ref, abs=1e-12)


def test_permutation_p_counts_true_ties_of_rates() -> None:
    # rates k/100 of 5 + 5 runs whose means differ by 0.4 points: enumerated in integers, where
    # ties are exact (scipy's tolerance, relative to the small statistic, misses some of them)
    a, b = [25, 74, 32, 42, 57], [34, 58, 41, 37, 58]
    pooled = a + b
    obs = 5 * sum(a) - 5 * sum(b)  # 25 x the difference of means, in integers
    null = []
    for idx in itertools.combinations(range(10), 5):
        s = sum(pooled[i] for i in idx)
        null.append(5 * s - 5 * (sum(pooled) - s))
    null = np.array(null)
    by_hand = min(1.0, 2 * min(np.mean(null <= obs), np.mean(null >= obs)))
    got = st.permutation_p(np.array(a) / 100, np.array(b) / 100)
    assert got == pytest.approx(by_hand, abs=1e-12)
