# Seed paper (Larin et al.): 5.45x39 7N6 at 918 m/s into a 300 mm gelatin block. It exits
# at ~200 m/s and turns after ~100 mm (Korać 2001: narrow "neck" of 8-11 cm).
# A small initial yaw (1.5 deg, typical at the muzzle) seeds the tumble; with exactly 0 deg a
# symmetric model cannot tumble. Spin is off: in gel the overturning moment outgrows the
# gyroscopic one within a few cm, and spin would force a full model (2x a half model's cost);
# set `spin: true` to include it (the validation case 7n6-918 runs this scene).
title: 7N6 918 m/s
projectile: 7n6
impact_velocity_m_s: 918
yaw_deg: 1.5
spin: false
block: {length_mm: 300, width_mm: 120, height_mm: 120}
preset: standard
