/* PC2 point cache (src/io/pc2.c): mimic_read_pc2 on the input as a .pc2 file. */
#include "fuzz.h"

int fuzz_pc2(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input(data, size, "pc2", "pc2");
    mimic_anim a = {0};
    mimic_error e = {{0}};
    mimic_result r = mimic_read_pc2(path, &a, &e);
    int ok = fuzz_result_ok(r, &e) && (r || fuzz_anim_ok(&a));
    mimic_anim_free(&a);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_pc2)
