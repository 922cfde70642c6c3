/* The source/target pair of retarget and eval: loading, joints files, joint
 * map, frame range, and the method's options. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "context/segment.h"
#include "util/util.h"

const char *cli_pair_help =
    "  --method skinned|harmonic   skinned (default): the source's joint transforms\n"
    "                         read from its frames drive the target's skin (its own\n"
    "                         weights or automatic ones); harmonic: the paper's\n"
    "                         harmonic maps (the options from --singularities to\n"
    "                         --calibration are the harmonic method's)\n"
    "  --clip NAME            the source clip (default: its first)\n"
    "  --anim FILE            an animation-only .iqm on the source's rig, or a vertex\n"
    "                         cache (.pc2 .mdd .md2, folder of .obj) of the source mesh\n"
    "  --source-joints J      joints file for an unrigged source\n"
    "  --refine N             skinned: iterations refitting an unrigged source's\n"
    "                         automatic weights to its own motion (" CLI_STR(MIMIC_DEFAULT_REFINE_ITERATIONS) "; 0: none)\n"
    "  --target-joints J      joints file for an unrigged target (without one, the\n"
    "                         source's joints are placed in it: mimic joints)\n"
    "  --save-target-joints F  write the joints placed to F (a joints file)\n"
    "  --joint-map FILE       JSON {\"source name\": \"target name\", …} for rigs whose\n"
    "                         names differ (default: joints matched by equal names)\n"
    "  --fps R                sampling rate of a skeletal clip (default: native)\n"
    "  --frames A:B           source frames A (inclusive) to B (exclusive), 0-based\n"
    "  --up UP, --target-up UP    override detected up axes (x, y, z, -x, -y, -z)\n"
    "  --singularities N      singularity points per character (default " CLI_STR(MIMIC_DEFAULT_SINGULARITIES) ")\n"
    "  --offset D             their offset from the surface, fraction of height (" CLI_STR(MIMIC_DEFAULT_OFFSET) ")\n"
    "  --svd-cutoff R         relative singular-value cutoff of the analysis (" CLI_STR(MIMIC_DEFAULT_SVD_CUTOFF) ")\n"
    "  --w-smooth W --w-pos W --w-bone W     synthesis weights (height-1 units; " CLI_STR(MIMIC_DEFAULT_W_SMOOTH) ",\n"
    "                         " CLI_STR(MIMIC_DEFAULT_W_POS) ", " CLI_STR(MIMIC_DEFAULT_W_BONE) "; a negative weight turns smooth or bone off)\n"
    "  --w-spatial W --w-volume W            Context Graph weights (" CLI_STR(MIMIC_DEFAULT_W_SPATIAL) ", " CLI_STR(MIMIC_DEFAULT_W_VOLUME) ")\n"
    "  --w-near W             Context Graph near edges: pairs of source points on\n"
    "                         parts that may not touch, closer than --near-edge in a\n"
    "                         frame, keep their offset on the target (" CLI_STR(MIMIC_DEFAULT_W_NEAR) ")\n"
    "  --near-edge L          their longest length, fraction of height (" CLI_STR(MIMIC_DEFAULT_NEAR_EDGE) ")\n"
    "  --w-contact W          contact response: target points found inside a part\n"
    "                         they may not touch are pushed out (" CLI_STR(MIMIC_DEFAULT_W_CONTACT) ")\n"
    "  --context-smooth S     harmonic, whole clips: the near edges' and contacts'\n"
    "                         correction grows and fades over about S seconds,\n"
    "                         keeping what each frame needs (" CLI_STR(MIMIC_DEFAULT_CONTEXT_SMOOTH) "; 0: frame by frame)\n"
    "  --contact              skinned: add the contact response (a harmonic field\n"
    "                         that pushes limbs out of the body; --w-contact W its\n"
    "                         weight, " CLI_STR(MIMIC_DEFAULT_W_CONTACT_SKINNED) ")\n"
    "  --no-context           without the Context Graph (spatial, volume, near\n"
    "                         edges, contacts)\n"
    "  --graph-max-edge L     longest Context Graph edge, fraction of height (" CLI_STR(MIMIC_DEFAULT_GRAPH_MAX_EDGE) ")\n"
    "  --bone-points N        Jacobian points inside each bone besides its joints (" CLI_STR(MIMIC_DEFAULT_BONE_POINTS) ")\n"
    "  --calibration bind|apose|auto   calibration pose (default auto: rigged\n"
    "                         characters are re-posed into an A-pose through the rig)\n"
    "  --threads N            threads, OpenBLAS's too (default " CLI_STR(MIMIC_DEFAULT_THREADS) ")\n"
    "  --json                 print a JSON summary of what was done and measured\n"
    "  --quiet                no progress on stderr\n";

int cli_pair_opt(int argc, char **argv, int *i, cli_pair *p)
{
    const char *v;
    mimic_retarget_options *o = &p->ro;
    if (cli_motion_opt(argc, argv, i, &p->motion)) return 1;
    if ((v = cli_opt(argc, argv, i, "--method"))) {
        if (!strcmp(v, "skinned")) o->method = MIMIC_METHOD_SKINNED;
        else if (!strcmp(v, "harmonic")) o->method = MIMIC_METHOD_HARMONIC;
        else exit(cli_usage(argv[0], "--method takes skinned or harmonic"));
    } else if ((v = cli_opt(argc, argv, i, "--refine"))) {
        int n = cli_int("--refine", v);
        if (n < 0 || n > 20) exit(cli_usage(argv[0], "--refine must be in [0, 20]"));
        o->refine_iterations = n ? n : -1;
    } else if ((v = cli_opt(argc, argv, i, "--source-joints"))) p->source_joints = v;
    else if ((v = cli_opt(argc, argv, i, "--target-joints"))) p->target_joints = v;
    else if ((v = cli_opt(argc, argv, i, "--save-target-joints"))) p->save_target_joints = v;
    else if ((v = cli_opt(argc, argv, i, "--joint-map"))) p->joint_map_file = v;
    else if ((v = cli_opt(argc, argv, i, "--target-up"))) {
        if (cli_parse_up(v, &p->target_up)) exit(cli_usage(argv[0], "--target-up takes x, y, z, -x, -y or -z"));
    } else if ((v = cli_opt(argc, argv, i, "--frames"))) {
        char *colon = strchr(v, ':');
        char *end;
        p->frame_a = (int)strtol(v, &end, 10);
        if (!colon || end != colon || p->frame_a < 0)
            exit(cli_usage(argv[0], "--frames takes A:B (0-based, half-open), not '%s'", v));
        p->frame_b = colon[1] ? (int)strtol(colon + 1, &end, 10) : -1;
        if (colon[1] && (*end || p->frame_b <= p->frame_a))
            exit(cli_usage(argv[0], "--frames A:B needs B > A, got '%s'", v));
    } else if ((v = cli_opt(argc, argv, i, "--singularities"))) {
        o->singularities = cli_int("--singularities", v);
        if (o->singularities < 8 || o->singularities > 4000)
            exit(cli_usage(argv[0], "--singularities must be in [8, 4000]"));
    } else if ((v = cli_opt(argc, argv, i, "--offset"))) {
        o->offset = cli_num("--offset", v);
        if (!(o->offset > 0 && o->offset < 1)) exit(cli_usage(argv[0], "--offset must be in (0, 1)"));
    } else if ((v = cli_opt(argc, argv, i, "--svd-cutoff"))) {
        o->svd_cutoff = cli_num("--svd-cutoff", v);
        if (!(o->svd_cutoff > 0 && o->svd_cutoff < 1)) exit(cli_usage(argv[0], "--svd-cutoff must be in (0, 1)"));
    } else if ((v = cli_opt(argc, argv, i, "--w-smooth"))) o->w_smooth = cli_num("--w-smooth", v);
    else if ((v = cli_opt(argc, argv, i, "--w-pos"))) o->w_pos = cli_num("--w-pos", v);
    else if ((v = cli_opt(argc, argv, i, "--w-bone"))) o->w_bone = cli_num("--w-bone", v);
    else if ((v = cli_opt(argc, argv, i, "--w-spatial"))) o->w_spatial = cli_num("--w-spatial", v);
    else if ((v = cli_opt(argc, argv, i, "--w-volume"))) o->w_volume = cli_num("--w-volume", v);
    else if ((v = cli_opt(argc, argv, i, "--w-contact"))) o->w_contact = cli_num("--w-contact", v);
    else if ((v = cli_opt(argc, argv, i, "--w-near"))) o->w_near = cli_num("--w-near", v);
    else if ((v = cli_opt(argc, argv, i, "--near-edge"))) {
        o->near_edge = cli_num("--near-edge", v);
        if (!(o->near_edge > 0 && o->near_edge <= 1)) exit(cli_usage(argv[0], "--near-edge must be in (0, 1]"));
    }
    else if ((v = cli_opt(argc, argv, i, "--context-smooth"))) {
        o->context_smooth = cli_num("--context-smooth", v);
        if (!(o->context_smooth <= 2)) exit(cli_usage(argv[0], "--context-smooth must be at most 2 (seconds; 0: frame by frame)"));
        if (o->context_smooth == 0) o->context_smooth = -1;   /* explicit none */
    }
    else if (!strcmp(argv[*i], "--no-context")) o->no_context = 1;
    else if (!strcmp(argv[*i], "--contact")) o->contact = 1;
    else if ((v = cli_opt(argc, argv, i, "--graph-max-edge"))) {
        o->graph_max_edge = cli_num("--graph-max-edge", v);
        if (!(o->graph_max_edge > 0 && o->graph_max_edge <= 2))
            exit(cli_usage(argv[0], "--graph-max-edge must be in (0, 2]"));
    }
    else if ((v = cli_opt(argc, argv, i, "--bone-points"))) {
        o->bone_points = cli_int("--bone-points", v);
        if (o->bone_points < 0 || o->bone_points > 16) exit(cli_usage(argv[0], "--bone-points must be in [0, 16]"));
        if (o->bone_points == 0) o->bone_points = -1; /* explicit none */
    } else if ((v = cli_opt(argc, argv, i, "--calibration"))) {
        if (!strcmp(v, "auto")) o->calibration = MIMIC_CALIB_AUTO;
        else if (!strcmp(v, "bind")) o->calibration = MIMIC_CALIB_BIND;
        else if (!strcmp(v, "apose")) o->calibration = MIMIC_CALIB_APOSE;
        else exit(cli_usage(argv[0], "--calibration takes bind, apose or auto"));
    } else if ((v = cli_opt(argc, argv, i, "--threads"))) {
        o->threads = cli_int("--threads", v);
        if (o->threads < 1 || o->threads > 256) exit(cli_usage(argv[0], "--threads must be in [1, 256]"));
    } else if (!strcmp(argv[*i], "--json")) p->json = 1;
    else if (!strcmp(argv[*i], "--quiet")) cli_quiet = 1;
    else return 0;
    return 1;
}

static int load_joint_map(cli_pair *p)
{
    mimic_error err = {{0}};
    mimic_result r = mimic_read_joint_map(p->joint_map_file, &p->map, &p->map_pairs, &err);
    if (r) return cli_report(p->joint_map_file, r, &err);
    p->ro.joint_map = (const char *const *)p->map;
    p->ro.joint_map_pairs = p->map_pairs;
    return 0;
}

const char *cli_pair_culprit(const cli_pair *p, const char *source, const char *target,
                             const mimic_error *err)
{
    if (err->side == 1) return p->target_joints ? p->target_joints : target;
    if (err->side == 0 && p->source_joints) return p->source_joints;
    return source;
}

void cli_pair_free(cli_pair *p)
{
    mimic_joint_map_free(p->map, p->map_pairs);
    p->map = NULL;
    p->map_pairs = 0;
    mimic_clip_free(&p->clip);
    memset(&p->clip, 0, sizeof p->clip);
}

static int apply_joints(const char *file, mimic_character *c)
{
    mimic_skeleton s = {0};
    mimic_up up = MIMIC_UP_UNKNOWN;
    mimic_error err = {{0}};
    mimic_result r = mimic_read_joints(file, &s, &up, &err);
    if (r) return cli_report(file, r, &err);
    mimic_skeleton_free(&c->skel);
    mimic_skin_free(&c->skin); /* the rig no longer matches these joints */
    c->skel = s;
    if (up) c->up = up;
    return 0;
}

/* An unrigged calibration mesh cannot be re-posed: a harmonic map is smooth
 * across any gap with no singularity in it, so parts closer than the offset
 * distance move together. Says which parts, on stderr. */
static void warn_touching(const char *path, const mimic_character *c, double offset)
{
    if (cli_quiet || !c->skel.njoints || c->skin.nv == c->mesh.nv) return;
    mimic_parts parts = {0};
    mimic_error err = {{0}};
    unsigned char near[MIMIC_PART_COUNT * MIMIC_PART_COUNT], linked[MIMIC_PART_COUNT * MIMIC_PART_COUNT];
    if (mimic_segment(&c->mesh, &c->skel, NULL, c->up, &parts, &err) ||
        mimic_parts_adjacency(&parts, &c->mesh, &c->skel, offset, near, &err) ||
        mimic_parts_adjacency(&parts, &c->mesh, &c->skel, 1e-9, linked, &err)) {
        mimic_parts_free(&parts);
        return;
    }
    char list[512] = "";
    size_t n = 0;
    for (int a = 0; a < MIMIC_PART_COUNT; a++)
        for (int b = a + 1; b < MIMIC_PART_COUNT; b++)
            if (near[a * MIMIC_PART_COUNT + b] && !linked[a * MIMIC_PART_COUNT + b] && n + 64 < sizeof list) {
                int w = snprintf(list + n, sizeof list - n, "%s%s-%s", n ? ", " : "", mimic_part_name(a),
                                 mimic_part_name(b));
                if (w > 0) n += (size_t)w;
            }
    if (n)
        fprintf(stderr, "mimic: warning: %s: parts closer than the singularity offset (%.0f%% of "
                "height) in its calibration pose will move together: %s; a separated pose (A-pose) "
                "fits better\n", path, 100 * offset, list);
    mimic_parts_free(&parts);
}

int cli_pair_load(cli_pair *p, const char *source, const char *target, mimic_character *src,
                  mimic_anim *anim, mimic_character *tgt)
{
    int rc;
    memset(tgt, 0, sizeof *tgt);
    if (p->joint_map_file && (rc = load_joint_map(p))) return rc;
    if ((rc = cli_load_motion_clip(source, &p->motion, src, anim, &p->clip))) return rc;
    if (anim->frames < 2) {
        /* One frame (a static mesh, a one-key clip) is no motion to carry. */
        mimic_error e1;
        snprintf(e1.msg, sizeof e1.msg, "its motion '%s' has %d frame; retargeting needs at least "
                 "2 — give a clip (--clip) or an animation (--anim)", anim->name, anim->frames);
        rc = cli_report(p->motion.anim ? p->motion.anim : source, MIMIC_ERR_INPUT, &e1);
        goto fail;
    }
    if (p->source_joints && (rc = apply_joints(p->source_joints, src))) goto fail;
    mimic_load_options to = {.up = p->target_up};
    mimic_error err = {{0}};
    mimic_result r = mimic_load(target, &to, tgt, &err);
    if (r) {
        rc = cli_report(target, r, &err);
        goto fail;
    }
    if (p->target_joints && (rc = apply_joints(p->target_joints, tgt))) goto fail;
    if (!tgt->skel.njoints && src->skel.njoints && (rc = cli_place_joints(p, target, src, tgt))) goto fail;
    double offset = p->ro.offset > 0 ? p->ro.offset : MIMIC_DEFAULT_OFFSET;
    if (p->ro.method == MIMIC_METHOD_HARMONIC) {   /* the skinned method has no map to glue parts */
        warn_touching(source, src, offset);
        warn_touching(target, tgt, offset);
    }
    int a = p->frame_a, b = p->frame_b < 0 || p->frame_b > anim->frames ? anim->frames : p->frame_b;
    if (a >= b) {
        char msg[128];
        snprintf(msg, sizeof msg, "--frames %d:%d is outside the clip's %d frames", p->frame_a,
                 p->frame_b, anim->frames);
        mimic_error e2;
        snprintf(e2.msg, sizeof e2.msg, "%s", msg);
        rc = cli_report(source, MIMIC_ERR_INPUT, &e2);
        goto fail;
    }
    mimic_anim_slice(anim, a, b);
    return 0;
fail:
    mimic_anim_free(anim);
    mimic_character_free(src);
    mimic_character_free(tgt);
    return rc;
}
