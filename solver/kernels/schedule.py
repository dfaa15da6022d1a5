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

The element pass takes this order in a substep that updates fewer than half of the live elements
counted at the cycle's start (substep_stride): 7N6 preview at 0.2 ms (9 537 cells at
level 0, 8 253 of them in the first half of the numbering), 2 threads, fastest of 25 passes in each of three
interleaved pairs of runs: 1.96-3.45 against 3.35-4.59 ms per such pass (session 14, a VM with heavy
hypervisor steal). A pass over (nearly) all elements keeps the plain order: there it was 5 % slower
(20.9-21.1 against 19.3-20.0 ms), as neighbouring chunks share nodes that stay in the cache.
Until session 34 the element pass took the spread order at the odd phases only, the substeps that update
level 0 alone: right for the `preview`, whose cells are mostly at level 1, so that phase 2 (levels 0 and 1)
updates nearly all of them. The 7N6 `standard`'s cells are mostly at level 2, and at 0.15 ms all of the
42 870 cells that phase 2 updates lay in the first thread's half. In its time loop (a Python copy of
run_cycles timing each kernel call, 80 major cycles from 0.15 ms, 2 threads, medians over the cycles of each
pass's time over the same cycle's phase-1 pass): phase 2 took 2.43 and 2.54x the phase-1 pass in the plain
order, 1.53 and 1.66x spread (it updates 1.53x as many cells). With the old and the new loop alternating the
cycles of one simulation (160 cycles), the pass went from 15.5 to 12.9 ms (medians), 2-4 % of a major cycle. The node pass moves such substeps' nodes (level 0) in one thread's half too (43 099 of 44 326),
but there the spread order gained nothing (0.32-0.36x the phase-1 element pass either way) and is not used.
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


@numba.njit(cache=True)
def substep_stride(n_chunks, level_counts, phase):
    """h of the visiting order for a subcycled element pass: spread_stride where the levels this pass updates
    hold fewer than half of the live elements, else 1 (the plain order). level_counts[k]: the live elements at
    level k when the cycle's levels were assigned (solver/kernels/subcycle.py SUB_ELEMENT_COUNTS); level k is
    updated where 2^k divides the substep's phase."""
    updated = 0.0
    total = 0.0
    for k in range(level_counts.shape[0]):
        total += level_counts[k]
        if phase & ((1 << k) - 1) == 0:
            updated += level_counts[k]
    return spread_stride(n_chunks) if 2.0 * updated < total else 1
