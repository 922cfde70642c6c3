/* OBJ (src/io/obj.c): mimic_read_obj on the input as a .obj file. */
#include "fuzz.h"

int fuzz_obj(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input(data, size, "obj", "obj");
    mimic_mesh m = {0};
    mimic_error e = {{0}};
    mimic_result r = mimic_read_obj(path, &m, &e);
    int ok = fuzz_result_ok(r, &e) && (r || fuzz_surface_ok(&m));
    mimic_mesh_free(&m);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_obj)
