"""Settings every test shares."""
from __future__ import annotations

import os
from pathlib import Path

# The cost model a machine calibrated (`woundsim bench calibrate`, ~/.cache/woundsim/cost_model.json)
# must not change what the tests see: every estimate in the tests uses the documented defaults, unless a
# test points WOUNDSIM_COST_MODEL at a file of its own. Set in the environment, so that the service
# processes the tests start inherit it.
os.environ["WOUNDSIM_COST_MODEL"] = str(Path(__file__).resolve().parent / "no-calibrated-cost-model.json")
