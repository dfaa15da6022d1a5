"""How long a subcycled major cycle's steps are: the stable step, or the fraction of it that costs least.

Plain numpy (no numba) so that the cost estimate (solver/estimate.py), which the API imports, uses the
same rule as the compiled time loop, which jits this function (solver/kernels/subcycle.py assign_levels).

With time subcycling (solver/kernels/subcycle.py) a cell whose own stable step dt_e is at least
LEVEL_MARGIN x 2^k x the cycle's reference step is updated every 2^k fine steps. The stable step is set
by the few crushed or stretched cells near the bullet; most of the block's cells have one of a few
undeformed steps. When those stand just under a level's threshold, a step a few per cent shorter than the
stable one lifts them all one level up and halves their updates. The cost of a unit of simulated time at
the fraction s of the stable step is

    (element updates per fine step at s + STEP_OVERHEAD_SHARE x elements) / s,

and the cycle takes the candidate s = 2^(-j / STEP_CHOICES_PER_OCTAVE), j = 0 .. STEP_CHOICES_PER_OCTAVE
(the stable step down to half of it), that minimises it. Stability is not at stake: every candidate is at
or below the stable step, and the levels are assigned for the step chosen.

Measured (session 28, 7N6 preview, half model, 39 570 elements, levels counted every 0.1 ms): past 1 ms the
stable step (0.40-0.50 us, set by stretched cells of the cavity wall) and the undeformed 1.87 mm cells' own
steps (1.23 us) stood 2.4-3.0x apart, often just under the 2 x 1.25 that level 1 needs, so 13 500-31 200 of
the ~36 000 live cells were updated at every step; with the choice 4 500-6 400 are, at 0.40-0.42 us.
"""

import numpy as np

# candidates per halving of the step (the stable step down to half of it: 33 candidates)
STEP_CHOICES_PER_OCTAVE = 32
# What a fine step costs beside its element updates (contact, node pass, levels), in element updates per
# element of the model: 2.1 of the 6.4 ms of a 2-thread 7N6 preview step, whose 25 000 element updates
# took 170 ns each, i.e. 12 400 updates or 0.31 of its 39 570 elements (session 26, a timed copy of the
# time loop)
STEP_OVERHEAD_SHARE = 0.3
# the shortest step a cycle may choose, as a fraction of the stable one (the candidates stop here)
MIN_STEP_FRACTION = 0.5


def cheapest_step_fraction(y, weight, n_updated, n_elements, max_level, min_fraction=MIN_STEP_FRACTION):
    """The fraction of the stable step (1.0 or one of the candidates below it) that costs least per unit of
    simulated time; the largest among equal costs.

    y[g], weight[g]: groups of cells that may take a coarse level, with dt_e / (LEVEL_MARGIN x the stable
    reference step) = y[g] (a cell takes level k <= max_level at the fraction s when y >= 2^k s); n_updated:
    the cells updated at every fine step when none is coarse (every live element); n_elements: the model's
    elements (the per-step overhead); min_fraction: no candidate below it (1.0: the stable step)."""
    per = STEP_CHOICES_PER_OCTAVE
    s = 2.0 ** (-np.arange(per + 1) / per)                       # the candidates, largest first
    level_steps = 2.0 ** np.arange(1, max_level + 1)             # 2^k, k = 1 .. max_level
    # (a cell exactly at a candidate's threshold takes the level)
    bounds = np.outer(s, level_steps) * (1.0 - 1e-9)             # (candidate, k): y >= 2^k s puts a cell at k
    reached = (y.reshape((1, 1, -1)) >= bounds.reshape((bounds.shape[0], bounds.shape[1], 1))).astype(np.float64)
    # each level reached from k - 1 to k saves a cell another 2^-k updates per fine step
    saved = ((reached * weight.reshape((1, 1, -1))).sum(axis=2) / level_steps.reshape((1, -1))).sum(axis=1)
    cost = (n_updated - saved + STEP_OVERHEAD_SHARE * n_elements) / s
    cost[s < min_fraction * (1.0 - 1e-12)] = np.inf
    return s[np.argmin(cost)]
