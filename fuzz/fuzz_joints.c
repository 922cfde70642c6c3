/* Joints files (src/io/joints_json.c): mimic_read_joints on the input as a
 * .json file. */
#include "fuzz.h"

int fuzz_joints(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input(data, size, "joints", "json");
    mimic_skeleton s = {0};
    mimic_up up = MIMIC_UP_UNKNOWN;
    mimic_error e = {{0}};
    mimic_result r = mimic_read_joints(path, &s, &up, &e);
    int ok = fuzz_result_ok(r, &e) &&
             (r || (fuzz_skeleton_ok(&s) && up >= MIMIC_UP_UNKNOWN && up <= MIMIC_UP_NEG_Z));
    mimic_skeleton_free(&s);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_joints)
