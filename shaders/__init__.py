# GLSL lives in this folder; this file only makes it a package so that the
# shaders ship inside the wheel as `gpuobjects.shaders`.
