"""Reference data: material constants and projectile dimensions, each number with its source.

This package is the one place where physical constants live. Sources and status tags follow
`shared/research/physics_reference.md`:
[V] read in a primary text, [C] from a published model card, [D] derived (formula given),
[A] an assumption of ours, stated and justified where it is made.
"""
