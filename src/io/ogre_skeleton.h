/* Ogre skeletons read through assimp, put into Ogre's own convention. */
#ifndef MIMIC_OGRE_SKELETON_H
#define MIMIC_OGRE_SKELETON_H
#include "mimic.h"

/* 1 if assimp reads `path` with its Ogre importer (.mesh.xml or .mesh,
 * any case). */
int mimic_ogre_path(const char *path);

/* Rewrites the position keys of c's clips, as assimp 5.2 built them from an
 * Ogre skeleton, into Ogre's convention. Precondition: c->skel and c->clips
 * come from mimic_read_assimp of an Ogre file (rest_local = the bone's
 * binding pose, position keys = its translation part times the key's). */
void mimic_ogre_fix_tracks(mimic_character *c);
#endif
