"""Element erosion ("element death", seed paper section 2): criteria and the soft ramp-down.

An element fails when its equivalent plastic strain reaches the material's critical value
(0.9 for gelatin) or when its volume inverts. A failing element's stress is not removed at once:
it is scaled by a factor that starts at 0.8 and is multiplied by 0.8 every cycle until it drops
below 0.1 (about 10 cycles), as OpenRadioss does for failed solids (fail_johnson.F, Ifail_so=1),
which avoids the force shock of instant deletion. Its nodes keep their mass; the internal energy
it holds when it dies is booked as eroded energy by the audit.
"""
import numba

from solver.kernels.hex8 import FASTMATH

ALIVE = 1.0
FIRST_RAMP = 0.8
RAMP = 0.8
DEAD_BELOW = 0.1


@numba.njit(inline="always", fastmath=FASTMATH, cache=True)
def next_alive_factor(alive, plastic_strain, critical_strain):
    """The element's stress factor for this cycle (1 alive, 0 dead, in between while failing)."""
    if alive >= ALIVE:
        if plastic_strain >= critical_strain:
            return FIRST_RAMP
        return ALIVE
    alive *= RAMP
    if alive < DEAD_BELOW:
        return 0.0
    return alive
