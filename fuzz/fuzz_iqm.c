/* IQM v2 model (src/io/iqm.c): mimic_load on the input as a .iqm file (the
 * reader, then the up axis and clip sampling mimic_load adds). Odd-sized
 * inputs are loaded at 30 fps (`--fps 30`), even-sized ones at their own
 * rate. */
#include "fuzz.h"

int fuzz_iqm(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input(data, size, "iqm", "iqm");
    mimic_character c = {0};
    mimic_error e = {{0}};
    mimic_load_options o = {.fps = size & 1 ? 30 : 0};
    mimic_result r = mimic_load(path, &o, &c, &e);
    int ok = fuzz_result_ok(r, &e) && (r || fuzz_character_ok(&c));
    mimic_character_free(&c);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_iqm)
