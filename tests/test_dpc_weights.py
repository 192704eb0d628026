"""DPC's weight increments (eq. 23): where they grow, by how much, and what they keep."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dpcopt.dpc.weights import INCREMENT_RULES, SCOPES, increment_weights


def _symmetric(a):
    return np.triu(a.transpose(2, 0, 1), 1).transpose(1, 2, 0) + np.triu(
        a.transpose(2, 0, 1), 1
    ).transpose(2, 1, 0)


violations = arrays(
    float, (3, 3, 4), elements=st.sampled_from([0.0, 0.0, 0.0, 0.25, 1.0, 2.5])
).map(_symmetric)
weights = arrays(float, (3, 3, 4), elements=st.floats(0, 5)).map(_symmetric)


@settings(max_examples=60, deadline=None)
@given(
    weights,
    violations,
    st.sampled_from(INCREMENT_RULES),
    st.sampled_from(SCOPES),
    st.floats(0.01, 2),
)
def test_weights_never_shrink_stay_symmetric_and_grow_only_for_violating_pairs(
    w, v, rule, scope, step
):
    out = increment_weights(w, v, rule=rule, step=step, scope=scope)
    assert (out >= w).all()
    assert np.allclose(out, out.transpose(1, 0, 2))
    clean_pairs = ~v.any(axis=2)
    assert np.array_equal(out[clean_pairs], w[clean_pairs])
    if scope == "step":
        assert np.array_equal(out[v == 0], w[v == 0])
    grew = out > w
    assert grew[v > 0].all(), "every violated (pair, step) grows"


def test_increment_sizes_closed_form():
    v = np.zeros((2, 2, 3))
    v[0, 1, 2] = v[1, 0, 2] = 2.0
    w = np.zeros_like(v)
    w[0, 1] = w[1, 0] = [1.0, 1.0, 1.0]
    got = {
        rule: increment_weights(w, v, rule=rule, step=0.5, scope="step")[0, 1].tolist()
        for rule in INCREMENT_RULES
    }
    assert got == {
        "constant": [1.0, 1.0, 1.5],
        "proportional": [1.0, 1.0, 2.0],
        "multiplicative": [1.0, 1.0, 2.0],  # (1 + 0.5) * 1 + 0.5
    }
    pair = increment_weights(w, v, rule="proportional", step=0.5, scope="pair")[0, 1]
    assert pair.tolist() == [2.0, 2.0, 2.0]  # the pair's largest violation, everywhere
    both = increment_weights(w, v, rule="constant", step=0.5, scope="both")[0, 1]
    assert both.tolist() == [1.5, 1.5, 2.0]


def test_unknown_rule_or_scope_is_rejected():
    v = np.zeros((2, 2, 1))
    with pytest.raises(ValueError, match="rule"):
        increment_weights(v, v, rule="linear", step=1.0, scope="both")
    with pytest.raises(ValueError, match="scope"):
        increment_weights(v, v, rule="constant", step=1.0, scope="cells")
