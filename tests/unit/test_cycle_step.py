"""The subcycled cycle's step (solver/cycle_step.py): the stable step, or the fraction of it that costs
least per unit of simulated time. The compiled time loop (solver/kernels/subcycle.py assign_levels)
jits the same function the cost estimate calls."""
import numpy as np
import pytest

from solver.cycle_step import STEP_CHOICES_PER_OCTAVE, STEP_OVERHEAD_SHARE, cheapest_step_fraction


def _cost(fraction, y, weight, n, max_level=2):
    """Updates per unit of simulated time (in stable steps) at `fraction`, counted cell by cell."""
    updates = n - weight.sum()
    for yi, wi in zip(y, weight):
        level = 0
        while level < max_level and yi >= 2.0 ** (level + 1) * fraction * (1 - 1e-9):
            level += 1
        updates += wi / 2.0 ** level
    return (updates + STEP_OVERHEAD_SHARE * n) / fraction


def test_a_population_just_under_a_level_takes_a_step_short_enough_to_lift_it():
    # 9 000 of 10 000 cells at 1.9x what level 1 needs at the stable step: 5 % shorter steps halve their updates
    y, weight = np.array([1.9]), np.array([9000.0])
    fraction = cheapest_step_fraction(y, weight, 10_000, 10_000, 2)
    assert fraction < 1.0 and 2.0 * fraction <= 1.9
    # the largest candidate that does it (candidates 2^(-j/32))
    assert fraction == pytest.approx(2.0 ** (-3 / STEP_CHOICES_PER_OCTAVE))
    assert _cost(fraction, y, weight, 10_000) < 0.7 * _cost(1.0, y, weight, 10_000)


def test_the_stable_step_is_kept_where_a_shorter_one_gains_nothing():
    n = 10_000
    cases = [
        (np.array([0.55]), np.array([9000.0])),          # would need a step 0.55x the stable one
        (np.array([2.5, 4.5]), np.array([4000.0, 5000.0])),   # already at levels 1 and 2
        (np.array([1.9]), np.array([500.0])),            # too few cells to pay for 5 % more steps
        (np.zeros(0), np.zeros(0)),                      # nothing may take a coarse level
    ]
    for y, weight in cases:
        assert cheapest_step_fraction(y, weight, n, n, 2) == 1.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_choice_is_the_cheapest_candidate_and_the_compiled_one_is_the_same(seed):
    from solver.kernels.subcycle import _cheapest_step_fraction     # the time loop's (compiled, cached)
    rng = np.random.default_rng(seed)
    y = rng.uniform(0.8, 5.0, 40)
    weight = rng.integers(1, 2000, 40).astype(np.float64)
    n = int(weight.sum()) + 3000
    fraction = cheapest_step_fraction(y, weight, n, n, 2)
    candidates = 2.0 ** (-np.arange(STEP_CHOICES_PER_OCTAVE + 1) / STEP_CHOICES_PER_OCTAVE)
    costs = [_cost(s, y, weight, n) for s in candidates]
    assert _cost(fraction, y, weight, n) == pytest.approx(min(costs), rel=1e-12)
    assert _cheapest_step_fraction(y, weight, n, n, 2) == fraction
