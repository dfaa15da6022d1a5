# The held-yaw study of session 30 (README "What accuracy costs"): the 7N6 at 918 m/s and 3 deg yaw
# in a short block, for `woundsim study moment examples/7n6_held_yaw.yaml --window-mm 20,50
# [--preset fine] [--projectile-normal]` (the bullet is driven at this yaw and speed; 15-90 s at
# 1 thread for standard and fine). As a case (`woundsim run`) it is a short free shot.
title: 7N6 918 m/s held at 3 deg yaw, short block
projectile: 7n6
impact_velocity_m_s: 918
yaw_deg: 3
spin: false
block: {length_mm: 60, width_mm: 40, height_mm: 40}
preset: standard
