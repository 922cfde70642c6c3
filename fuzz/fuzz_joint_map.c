/* Joint maps (src/io/joint_map.c): mimic_parse_joint_map on the input in
 * memory (no file). */
#include <string.h>
#include "fuzz.h"

int fuzz_joint_map(const uint8_t *data, size_t size)
{
    char **pairs = NULL;
    int n = 0;
    mimic_error e = {{0}};
    mimic_result r = mimic_parse_joint_map((const char *)data, size, &pairs, &n, &e);
    int ok = fuzz_result_ok(r, &e);
    if (r) ok = ok && !pairs && n == 0;
    for (int k = 0; ok && !r && k < 2 * n; k++) ok = pairs[k] && strlen(pairs[k]) < size;
    ok = ok && (r || !pairs[2 * n]);
    mimic_joint_map_free(pairs, n);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_joint_map)
