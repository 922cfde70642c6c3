/* MD2 (src/io/md2.c): mimic_load on the input as a .md2 file (the
 * reader, then the up axis and clip sampling mimic_load adds). Odd-sized
 * inputs are loaded at 30 fps (`--fps 30`), even-sized ones at their own
 * rate. */
#include "fuzz.h"

int fuzz_md2(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input(data, size, "md2", "md2");
    mimic_character c = {0};
    mimic_error e = {{0}};
    mimic_load_options o = {.fps = size & 1 ? 30 : 0};
    mimic_result r = mimic_load(path, &o, &c, &e);
    int ok = fuzz_result_ok(r, &e) && (r || fuzz_character_ok(&c));
    mimic_character_free(&c);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_md2)
