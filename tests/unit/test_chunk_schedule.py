"""The chunk order of the parallel passes (solver/kernels/schedule.py): a permutation that shares every
run of neighbouring chunks evenly among the threads of a static schedule."""
import numpy as np
import pytest

from solver.kernels.schedule import spread_stride


def _static_owner(n: int, threads: int) -> np.ndarray:
    """Thread of each iteration under numba's static schedule (equal contiguous blocks)."""
    base, extra = divmod(n, threads)
    sizes = [base + (1 if t < extra else 0) for t in range(threads)]
    return np.repeat(np.arange(threads), sizes)


@pytest.mark.parametrize("n", [1, 2, 3, 7, 64, 183, 512, 1000, 3545])
def test_visiting_order_is_a_permutation(n):
    h = spread_stride(n)
    order = (np.arange(n, dtype=np.int64) * h) % n
    assert np.array_equal(np.sort(order), np.arange(n))


def test_neighbouring_chunks_are_shared_among_threads():
    worst = 0.0
    for n in [*range(16, 400), 512, 1000, 1831, 3545]:
        h = spread_stride(n)
        chunk_of_visit = (np.arange(n, dtype=np.int64) * h) % n
        for threads in (2, 3, 4):
            owner = np.empty(n, np.int64)
            owner[chunk_of_visit] = _static_owner(n, threads)
            for width in (8, 16, 32):
                if 2 * width > n:
                    continue
                # each thread's count in every window of `width` neighbouring chunks
                counts = np.stack([np.convolve(owner == t, np.ones(width, int), "valid") for t in range(threads)])
                worst = max(worst, counts.max() - width / threads)
    # the plain order (contiguous blocks) gives one thread all `width` chunks of a window
    assert worst <= 3.0
