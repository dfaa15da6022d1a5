"""6-DOF rigid bodies (a projectile that cannot deform at the scene's loads)."""
