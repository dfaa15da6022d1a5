"""The order in which a parallel pass visits its chunks: each thread gets chunks from all over the mesh.

numba's prange (its OpenMP and workqueue threading layers) hands each thread one contiguous block
of the iteration range, a static schedule. The work of a subcycled substep is not spread over the
mesh: the level-0 cells near the bullet (solver/kernels/subcycle.py) lie in a few neighbouring
chunks, because the block is numbered layer by layer along the shot line, so one thread updated
all of them while the other waited (7N6 preview: the ~6 300 level-0 cells in one thread's half).

A pass visits chunk (i * h) mod n at iteration i, where h is the inverse modulo n of a stride g
coprime to n and near n / golden ratio. Chunk c is then visited at iteration (c * g) mod n, and
which thread takes it depends on where that falls in [0, n): the multiples of the golden ratio
modulo 1 are the most evenly spread of such sequences (Weyl; the three-gap theorem), so every run of
neighbouring chunks is shared evenly among the threads, whatever their number (at 2 to 4 threads
and every chunk count from 16 to 399, and 512, 1 000, 1 831, 3 545, no thread takes more than its
share + 3 of any 8, 16 or 32 neighbouring chunks; tests/unit/test_chunk_schedule.py). Per-chunk
results are stored by chunk and reduced in chunk order afterwards, so the order changes no result
(bitwise equal).

The element pass takes this order in the substeps that update the level-0 cells alone (odd phases):
7N6 preview at 0.2 ms (9 537 cells at level 0, 8 253 of them in the first half of the numbering),
2 threads, fastest of 25 passes in each of three interleaved pairs of runs: 1.96-3.45 against 3.35-4.59
ms per such pass (session 14, a VM with heavy hypervisor steal). A pass over (nearly) all elements keeps
the plain order: there it was 5 % slower (20.9-21.1 against 19.3-20.0 ms), as neighbouring chunks share
nodes that stay in the cache.
"""
import numba

GOLDEN_CONJUGATE = 0.6180339887498949


@numba.njit(cache=True)
def _gcd(a, b):
    while b != 0:
        a, b = b, a % b
    return a


@numba.njit(cache=True)
def _inverse_modulo(a, n):
    """a^-1 mod n for gcd(a, n) = 1 (extended Euclid)."""
    r0, r1 = n, a % n
    t0, t1 = 0, 1
    while r1 != 0:
        q = r0 // r1
        r0, r1 = r1, r0 - q * r1
        t0, t1 = t1, t0 - q * t1
    return t0 % n


@numba.njit(cache=True)
def spread_stride(n_chunks):
    """h of the visiting order i -> (i * h) mod n_chunks (the module text; 1 for n_chunks <= 2)."""
    if n_chunks <= 2:
        return 1
    stride = int(n_chunks * GOLDEN_CONJUGATE)
    while _gcd(stride, n_chunks) != 1:
        stride += 1
    return _inverse_modulo(stride, n_chunks)
