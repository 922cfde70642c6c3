/* Animation-only IQM clips (src/io/iqm.c): mimic_load_iqm_clips on the input
 * as a .iqm file, bound to a fixed 3-joint chain (parents -1, 0, 1; the seeds
 * in fuzz/corpus/iqm_anim/ are made for it, so inputs reach the clips). */
#include "fuzz.h"

int fuzz_iqm_anim(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input(data, size, "iqm_anim", "iqm");
    mimic_joint joints[3] = {{.parent = -1}, {.parent = 0}, {.parent = 1}};
    mimic_skeleton skel = {3, joints};
    mimic_clip *clips = NULL;
    int nclips = 0;
    mimic_error e = {{0}};
    mimic_result r = mimic_load_iqm_clips(path, &skel, &clips, &nclips, &e);
    int ok = fuzz_result_ok(r, &e) && (r || nclips > 0);
    for (int i = 0; i < nclips; i++) {
        ok = ok && fuzz_clip_ok(&clips[i], skel.njoints);
        mimic_clip_free(&clips[i]);
    }
    free(clips);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_iqm_anim)
