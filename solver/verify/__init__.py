"""Verification (exact answers) and validation (gelatin shots) cases behind `woundsim verify`."""
