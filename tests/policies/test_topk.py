"""UpperBoundIndex must return exactly what a full rescoring would."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hcsp.policies.topk import UpperBoundIndex


def brute_top(mu, sigma, enabled, coef, k):
    s = np.where(enabled, mu + coef * sigma, -np.inf)
    order = sorted(range(len(s)), key=lambda i: (-s[i], i))
    return [(float(s[i]), i) for i in order[:k] if np.isfinite(s[i])]


ops = st.lists(
    st.tuples(
        st.integers(0, 60),  # item (clipped to size)
        st.sampled_from([0.0, 0.1, 0.25, 0.5, 1.0]),  # mu (repeats make ties)
        st.sampled_from([0.0, 0.05, 0.2, 0.3]),  # sigma
        st.booleans(),  # enabled
        st.booleans(),  # query after this op
    ),
    min_size=1,
    max_size=120,
)


@settings(max_examples=200, deadline=None)
@given(ops=ops, k=st.integers(1, 5), block=st.integers(1, 9))
def test_top_matches_brute_force_under_growing_coefficient(ops, k, block):
    index = UpperBoundIndex(block=block, capacity=4)
    mu, sigma, enabled = [], [], []
    t = 1
    for item, m, s, on, query in ops:
        i = min(item, len(mu))
        if i == len(mu):
            mu.append(m), sigma.append(s), enabled.append(on)
        else:
            mu[i], sigma[i], enabled[i] = m, s, on
        index.set(i, m, s, on)
        if query:
            t += 3
            coef = float(np.sqrt(2 * np.log(t)))
            got = index.top(coef, k)
            want = brute_top(np.array(mu), np.array(sigma), np.array(enabled), coef, k)
            assert [g[1] for g in got] == [w[1] for w in want]
            assert np.allclose([g[0] for g in got], [w[0] for w in want])


def test_disable_removes_item_and_empty_index_answers_nothing():
    index = UpperBoundIndex(block=2)
    assert index.top(1.0) == []
    index.set(0, 0.9, 0.1, True)
    index.set(1, 0.2, 0.1, True)
    assert index.top(1.0)[0][1] == 0
    index.disable(0)
    assert [i for _, i in index.top(1.0, 3)] == [1]
    index.disable(1)
    assert index.top(2.0) == []
