// One step of a CSG tree's postfix program over the leaves' inside bits (state), on a stack of
// bits in a 32-bit word (gpuobjects/primitives/csg_tree.py: compile_tree): a code below 32
// pushes that leaf's bit, 32/33/34 fold the top two (union/intersection/difference). Twin:
// csg_tree.evaluate. Shared by the frame's walk (csg/csg.glsl) and the shadow rays'
// (csg/occluder.glsl).
uint csg_postfix_step(uint stack, int code, uint state) {
    if (code < 32) return (stack << 1) | ((state >> uint(code)) & 1u);
    uint a = stack & 1u;
    uint b = (stack >> 1) & 1u;
    uint v = code == 32 ? (a | b) : code == 33 ? (a & b) : (b & (a ^ 1u));
    return ((stack >> 2) << 1) | v;
}
