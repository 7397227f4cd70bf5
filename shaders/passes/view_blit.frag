// The frame's sRGB 8-bit picture, texel for texel, into the viewer's window.
uniform sampler2D u_image;

out vec4 f_color;

void main() {
    f_color = vec4(texelFetch(u_image, ivec2(gl_FragCoord.xy), 0).rgb, 1.0);
}
