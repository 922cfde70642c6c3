/* Joints for a retarget target that has none: placed from the source's. */
#include <stdio.h>

#include "cli/cli.h"

int cli_place_joints(cli_pair *p, const char *target, const mimic_character *src, mimic_character *tgt)
{
    mimic_place_options po = {.up = p->target_up ? p->target_up : tgt->up_from_format ? tgt->up : MIMIC_UP_UNKNOWN};
    mimic_skeleton s = {0};
    mimic_error err = {{0}};
    mimic_result r = mimic_place_joints(src, tgt, &po, &s, &p->place, &err);
    if (r) return cli_report(target, r, &err);
    mimic_skeleton_free(&tgt->skel);
    mimic_skin_free(&tgt->skin);
    tgt->skel = s;
    tgt->up = p->place.up;
    p->placed = 1;
    if (p->save_target_joints && (r = mimic_write_joints(p->save_target_joints, &s, tgt->up, &err)))
        return cli_report(p->save_target_joints, r, &err);
    if (!cli_quiet && !p->json)
        fprintf(stderr, "mimic: %s: %d joints placed (up %s, registration RMS %.2g%% of height)\n",
                target, s.njoints, mimic_axis_name(p->place.up_axis), 100 * p->place.residual);
    return 0;
}
