/* PLY, ASCII and binary (src/io/ply.c): mimic_read_ply on the input as a .ply file. */
#include "fuzz.h"

int fuzz_ply(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input(data, size, "ply", "ply");
    mimic_mesh m = {0};
    mimic_error e = {{0}};
    mimic_result r = mimic_read_ply(path, &m, &e);
    int ok = fuzz_result_ok(r, &e) && (r || fuzz_surface_ok(&m));
    mimic_mesh_free(&m);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_ply)
