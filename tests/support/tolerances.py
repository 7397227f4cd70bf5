"""The tolerances the tests hold the renderer to, each with where its value comes from.

GL draws in float32 from parameters formed in float64 on the CPU; the twin is
float64 throughout. The tolerances are the float32 pipeline's measured error
with a margin, never a value picked until a test passes.
"""

from __future__ import annotations

EDGE_BAND_PX = 1e-3
"""Pixels whose centre lies within this many pixels of a silhouette or occlusion edge may show
either object: the float32 hit moves an edge by ~1e-4 px at the catalogue's sizes
(gpuobjects.reference.unstable_pixels casts the band)."""

DEPTH_RTOL = 1e-5
"""Relative depth error against the twin away from edges: float32 view-space parameters carry
2^-24 = 6e-8 of the object's size, and a grazing hit's t multiplies that by up to ~100 in the
catalogue's views; the frame contract's 1e-6 holds at the stress matrix's cells (tests/test_stress.py)."""

COLOR_TOL = 2.0 / 255.0
"""Linear colour against the twin's shading, away from edges: two 8-bit steps, the float32
normal's and Blinn-Phong's rounding (measured below one step on the catalogue)."""

NORMAL_DEG = 0.05
"""Degrees between the GL normal and the twin's, away from edges: float32 normals of unit
vectors are good to ~1e-6 rad; the margin covers normals renormalised from float32 hits."""

SHADING_TOL = 1.0 / 255.0
"""Linear colour of reflection, refraction and the environment against the twin's: one 8-bit
step (the twin's bilinear lookup of the same float32 image, and float32 refraction)."""

MIN_COMPARED_PX = 200
"""A comparison of fewer interior pixels than this is too small to say anything (the default
scenes of the render tests cover 1,000 to 10,000)."""

__all__ = ["COLOR_TOL", "DEPTH_RTOL", "EDGE_BAND_PX", "MIN_COMPARED_PX", "NORMAL_DEG", "SHADING_TOL"]
