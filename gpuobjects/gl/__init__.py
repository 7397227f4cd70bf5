"""OpenGL side: headless context, shader assembly, the frame, the passes."""
