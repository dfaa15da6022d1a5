# Seed paper: an expanding V-MAX type bullet at the same velocity stops in the first half of the
# block and stresses a wider zone (1.25x inside, 1.5x in the mid-section, compared with 7N6).
title: V-MAX 918 m/s
projectile: vmax-5.45
impact_velocity_m_s: 918
yaw_deg: 1.5
spin: true
block: {length_mm: 300, width_mm: 120, height_mm: 120}
preset: standard
