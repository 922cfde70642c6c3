/* MDD point cache (src/io/mdd.c): mimic_read_mdd on the input as a .mdd file. */
#include "fuzz.h"

int fuzz_mdd(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input(data, size, "mdd", "mdd");
    mimic_anim a = {0};
    mimic_error e = {{0}};
    mimic_result r = mimic_read_mdd(path, &a, &e);
    int ok = fuzz_result_ok(r, &e) && (r || fuzz_anim_ok(&a));
    mimic_anim_free(&a);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_mdd)
