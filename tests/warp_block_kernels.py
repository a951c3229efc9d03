"""A Warp kernel for tests/test_warmup.py, in a module of its own (Warp compiles per module)."""

import warp as wp


@wp.kernel
def fill_one(a: wp.array(dtype=float)):
    """a[i] = 1 for every thread index i < len(a)."""
    i = wp.tid()
    if i < a.shape[0]:
        a[i] = 1.0
