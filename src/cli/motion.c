/* Loading a character together with the motion a command should use. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "util/util.h"

int cli_motion_opt(int argc, char **argv, int *i, cli_motion *m)
{
    const char *v;
    if ((v = cli_opt(argc, argv, i, "--clip"))) m->clip = v;
    else if ((v = cli_opt(argc, argv, i, "--anim"))) m->anim = v;
    else if ((v = cli_opt(argc, argv, i, "--fps"))) {
        m->fps = cli_num("--fps", v);
        if (!(m->fps > 0 && m->fps <= 1000)) {
            fprintf(stderr, "mimic: --fps must be in (0, 1000]\n");
            exit(EXIT_USAGE);
        }
    } else if ((v = cli_opt(argc, argv, i, "--up"))) {
        if (cli_parse_up(v, &m->up)) {
            fprintf(stderr, "mimic: --up takes %s, not '%s'\n", "x, y, z, -x, -y or -z", v);
            exit(EXIT_USAGE);
        }
    } else return 0;
    return 1;
}

static void list_clips(const mimic_character *c, char *buf, size_t n)
{
    buf[0] = 0;
    size_t k = 0;
    for (int i = 0; i < c->nclips + c->nanims && k + 2 < n; i++) {
        const char *name = i < c->nclips ? c->clips[i].name : c->anims[i - c->nclips].name;
        int w = snprintf(buf + k, n - k, "%s%s", i ? ", " : "", name);
        if (w < 0) break;
        k += (size_t)w;
    }
}

int cli_load_motion(const char *path, const cli_motion *m, mimic_character *c, mimic_anim *a)
{
    mimic_load_options opt = {.up = m->up, .fps = m->fps};
    mimic_error err = {{0}};
    memset(a, 0, sizeof *a);
    mimic_result r = mimic_load(path, &opt, c, &err);
    if (r) return cli_report(path, r, &err);
    if (!c->mesh.nv) {
        mimic_character_free(c);
        return cli_report(path, MIMIC_ERR_INPUT, &(mimic_error){"has no mesh"});
    }
    if (m->anim) {
        char ext[16];
        mimic_path_ext(m->anim, ext, sizeof ext);
        if (!strcmp(ext, "iqm")) {
            if (!c->skel.njoints) {
                mimic_character_free(c);
                return cli_report(path, MIMIC_ERR_INPUT,
                                  &(mimic_error){"has no skeleton to play an .iqm animation"});
            }
            mimic_clip *clips = NULL;
            int n = 0;
            r = mimic_load_iqm_clips(m->anim, &c->skel, &clips, &n, &err);
            if (!r && n == 0) r = mimic_fail(&err, MIMIC_ERR_INPUT, "holds no animation");
            int pick = 0;
            if (!r && m->clip) {
                pick = -1;
                for (int i = 0; i < n; i++)
                    if (!strcmp(clips[i].name, m->clip)) pick = i;
                if (pick < 0) r = mimic_fail(&err, MIMIC_ERR_INPUT, "no clip named '%s'", m->clip);
            }
            if (!r) {
                if (m->fps > 0) clips[pick].fps = m->fps;
                if (!(clips[pick].fps > 0)) clips[pick].fps = MIMIC_DEFAULT_FPS;
                r = mimic_bake_clip(c, &clips[pick], 0, a, &err);
            }
            for (int i = 0; i < n; i++) mimic_clip_free(&clips[i]);
            free(clips);
        } else {
            r = mimic_load_anim(m->anim, c->mesh.nv, m->fps, a, &err);
        }
        if (r) {
            mimic_character_free(c);
            return cli_report(m->anim, r, &err);
        }
        return 0;
    }
    if (c->nclips + c->nanims == 0) {
        /* A static mesh: one frame, the mesh itself. */
        r = mimic_anim_alloc(a, 1, c->mesh.nv, &err);
        if (r) {
            mimic_character_free(c);
            return cli_report(path, r, &err);
        }
        for (size_t i = 0; i < 3 * (size_t)c->mesh.nv; i++) a->pos[i] = (float)c->mesh.v[i];
        a->fps = m->fps > 0 ? m->fps : MIMIC_DEFAULT_FPS;
        strcpy(a->name, "rest");
        return 0;
    }
    int pick = 0;
    if (m->clip) {
        pick = -1;
        for (int i = 0; i < c->nclips + c->nanims && pick < 0; i++)
            if (!strcmp(i < c->nclips ? c->clips[i].name : c->anims[i - c->nclips].name, m->clip))
                pick = i;
        if (pick < 0) {
            char names[400];
            list_clips(c, names, sizeof names);
            r = mimic_fail(&err, MIMIC_ERR_INPUT, "no clip named '%s' (it has: %s)", m->clip, names);
            mimic_character_free(c);
            return cli_report(path, r, &err);
        }
    }
    if (pick < c->nclips) {
        r = mimic_bake_clip(c, &c->clips[pick], 0, a, &err);
    } else {
        const mimic_anim *src = &c->anims[pick - c->nclips];
        r = mimic_anim_alloc(a, src->frames, src->nv, &err);
        if (!r) {
            memcpy(a->pos, src->pos, (size_t)src->frames * 3 * src->nv * sizeof(float));
            a->fps = src->fps;
            memcpy(a->name, src->name, sizeof a->name);
        }
    }
    if (r) {
        mimic_character_free(c);
        return cli_report(path, r, &err);
    }
    return 0;
}

int cli_write_anim(const char *out, const mimic_mesh *mesh, const mimic_anim *a, mimic_up up)
{
    mimic_error err = {{0}};
    mimic_result r = mimic_write_anim_auto(out, mesh, a, up, &err);
    return r ? cli_report(out, r, &err) : 0;
}
