"""Constitutive models as numba functions over a flat parameter row per material.

`params.py` packs a `solver.reference.materials.Material` into that row; `strength.py` holds the
deviatoric models (elastic, J2 linear hardening, Johnson-Cook) and `eos.py` the pressure laws
(linear, Mie-Grueneisen, linear polynomial). The element pass calls them inline.
"""
