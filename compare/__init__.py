"""Tessellation sweeps and cost accounting (procedural vs mesh path).

Installed as ``gpuobjects.compare``. Empty until the compare issue lands.
"""
