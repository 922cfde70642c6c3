/* OFF (src/io/off.c): mimic_read_off on the input as a .off file. */
#include "fuzz.h"

int fuzz_off(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input(data, size, "off", "off");
    mimic_mesh m = {0};
    mimic_error e = {{0}};
    mimic_result r = mimic_read_off(path, &m, &e);
    int ok = fuzz_result_ok(r, &e) && (r || fuzz_surface_ok(&m));
    mimic_mesh_free(&m);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_off)
