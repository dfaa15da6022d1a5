# A tiny case that runs in seconds: useful to check an installation end to end.
title: BB quick check
projectile: bb-4.5
impact_velocity_m_s: 179.8
block: {length_mm: 40, width_mm: 20, height_mm: 20}
preset: preview
end_time_ms: 0.05
