// The only place where per-frame camera uniforms are read; everything else
// receives a Camera struct.
#include <common/camera.glsl>

uniform vec2 u_half_extent;
uniform vec2 u_resolution;
uniform float u_near;
uniform float u_far;
uniform float u_depth_scale;                 // DEPTH_OPENGL only
uniform mat4 u_clip_from_view;
uniform mat3 u_world_from_view;              // rotation only
#ifdef USE_SHADOWS
// Declared with the camera's, as every pass that takes the view's uniforms reads them here.
#include <generated/shadow_uniforms.glsl>
#endif

Camera scene_camera() {
    return Camera(u_half_extent, u_resolution, u_near, u_far, u_depth_scale);
}
