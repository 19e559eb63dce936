// The main() of every shade pass: each lane shades SHADE_RUN consecutive
// pixels of a row, and reads a triangle's values (weights, vertex colours,
// positions, normals: whatever the mode needs) once for each run of pixels
// that show the same triangle, not once a pixel. On lavapipe every read
// whose address differs between lanes is a loop of scalar loads, so large
// triangles pay for their data once every SHADE_RUN pixels; a pixel-sized
// triangle costs what it did with one pixel a lane.
// The mode provides, before including this file:
//   struct TriangleData
//   TriangleData load_triangle(uint tri, uint fan)
//   real3 shade_pixel(TriangleData d, ivec2 pixel)
// and may define SHADE_PREPARE(): what a lane sets up once before its run
// (frame constants such as the lights' rows, read once instead of a pixel).
// Requires common.glsl.
#ifndef SHADE_RUN_GLSL
#define SHADE_RUN_GLSL

void main() {
    int y = int(gl_GlobalInvocationID.y);
    if (y >= pc.band_rows) return;
    int x0 = int(gl_GlobalInvocationID.x) * SHADE_RUN;
#ifdef SHADE_PREPARE
    SHADE_PREPARE();
#endif
    uint loaded = 0xFFFFFFFFu;  // no key: the first visible pixel loads
    TriangleData d;
    for (int i = 0; i < SHADE_RUN; ++i) {
        ivec2 pb = ivec2(x0 + i, y);
        if (pb.x >= frame.size.x) break;
        uint tri, fan;
        if (!visible_triangle(pb, tri, fan)) continue;
        uint key = (tri << 2) | fan;
        if (key != loaded) {
            d = load_triangle(tri, fan);
            loaded = key;
        }
        write_pixel(pb, shade_pixel(d, ivec2(pb.x, pb.y + pc.band_y0)));
    }
}

#endif
