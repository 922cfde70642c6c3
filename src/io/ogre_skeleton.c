/* Ogre's keyframe convention on top of assimp's Ogre importer.
 *
 * Ogre (OgreAnimationTrack.cpp, NodeAnimationTrack::applyToNode) resets each
 * bone to its binding pose (position P, orientation Q, scale S) and then
 * applies the interpolated key: translate(t) in the parent's frame, rotate(r)
 * in the bone's own frame, scale(s) multiplied in:
 *     local = T(P + t) · R(Q · r) · S(S ∘ s).
 * assimp 5.2 (OgreStructs.cpp) instead bakes local = D · T(t) · R(r) · S(s)
 * with D = T(P) R(Q) S(S), i.e. the key translation in the bone's own frame,
 * P + L·t with L = R(Q)·S(S) the linear part of D. Rotation and scale agree
 * when S is uniform (Ogre's exporters write none), so only the position keys
 * need rewriting: t = L⁻¹·(p − P), then P + t. The map is affine, so linear
 * interpolation of the rewritten keys is Ogre's interpolation of its own. */
#include "io/ogre_skeleton.h"

#include <ctype.h>
#include <string.h>

static int ends_with_ci(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    if (k > n) return 0;
    for (size_t i = 0; i < k; i++)
        if (tolower((unsigned char)s[n - k + i]) != suffix[i]) return 0;
    return 1;
}

int mimic_ogre_path(const char *path)
{
    return ends_with_ci(path, ".mesh.xml") || ends_with_ci(path, ".mesh");
}

void mimic_ogre_fix_tracks(mimic_character *c)
{
    for (int a = 0; a < c->nclips; a++)
        for (int k = 0; k < c->clips[a].ntracks; k++) {
            mimic_track *t = &c->clips[a].tracks[k];
            const double *D = c->skel.joints[t->joint].rest_local;
            double Dinv[16];
            /* L⁻¹ is the linear part of D⁻¹; a singular D was refused when
             * the skeleton was built (its bind_global would be singular too). */
            if (!mimic_mat4_invert(Dinv, D)) continue;
            for (int i = 0; i < t->npos; i++) {
                float *p = t->pos + 3 * i;
                double d[3] = {p[0] - D[3], p[1] - D[7], p[2] - D[11]};
                for (int r = 0; r < 3; r++)
                    p[r] = (float)(D[4 * r + 3] + Dinv[4 * r] * d[0] + Dinv[4 * r + 1] * d[1] +
                                   Dinv[4 * r + 2] * d[2]);
            }
        }
}
