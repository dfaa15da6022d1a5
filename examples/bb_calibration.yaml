# FBI gelatin calibration shot: a 4.5 mm steel BB (0.375 g) at 179.8 m/s (590 ft/s) into
# 10 % gelatin at 4 °C must stop at 8.5 ± 1.0 cm (physics_reference §1d, Hornady LE / FBI protocol).
title: BB calibration 179.8 m/s
projectile: bb-4.5
impact_velocity_m_s: 179.8
block: {length_mm: 150, width_mm: 80, height_mm: 80}
gelatin: 10pct-4C
preset: standard
