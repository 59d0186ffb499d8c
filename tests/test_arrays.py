"""pmc_kit._arrays.unique against np.unique."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pmc_kit._arrays import unique


@settings(max_examples=300, deadline=None)
@given(st.lists(st.integers(-50, 50), max_size=60),
       st.booleans(), st.booleans(), st.booleans(), st.sampled_from([np.int32, np.int64]))
def test_unique_matches_numpy(values, ri, rv, rc, dtype):
    x = np.asarray(values, dtype=dtype)
    a = np.unique(x, return_index=ri, return_inverse=rv, return_counts=rc)
    b = unique(x, return_index=ri, return_inverse=rv, return_counts=rc)
    a = a if isinstance(a, tuple) else (a,)
    b = b if isinstance(b, tuple) else (b,)
    assert len(a) == len(b)
    for p, q in zip(a, b):
        assert np.array_equal(p, q)
