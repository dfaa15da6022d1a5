# Seed paper: an expanding V-MAX type bullet at the same velocity stops in the first half of the
# block and stresses a wider zone (1.25x inside, 1.5x in the mid-section, compared with 7N6).
title: V-MAX 918 m/s
projectile: vmax-5.45
impact_velocity_m_s: 918
# The deformable lead core and polymer tip set a time step ~20x below the gel's, so this scene
# runs nose-on (quarter model) at the preview gel resolution: a few minutes on 2 cores (the
# validation case v-max-918 runs exactly this). Add yaw/spin or a finer preset at your cost:
# `woundsim study accuracy` and POST /estimates show the price first.
yaw_deg: 0
spin: false
block: {length_mm: 300, width_mm: 120, height_mm: 120}
preset: preview
