# Example scenes; shipped as `gpuobjects.scenes` so the default scene is
# available from an installed wheel.
