/* Body-part segmentation of a calibration surface around its skeleton
 * (paper §6.1: "clusters of the surface around the joints"), used to prune
 * Context Graph edges within a part and to choose which parts may touch.
 *
 * Method (chosen over the paper's k-means seeded at the joints because
 * Euclidean clusters leak across touching limbs — a thigh vertex is nearer
 * the other thigh's joints than its own when the legs touch):
 *  1. Bones: a parent→child segment is owned by the parent joint (the joint
 *     it rotates about); it is used when the parent deforms the skin and the
 *     child deforms it too or is a leaf (rigs carry IK targets and helpers,
 *     e.g. a spine→hand-IK segment that cuts through the arm). A deforming
 *     joint with no used outgoing segment owns a short extension (half its
 *     parent bone, along it) so that a hand or head still gets its region.
 *  2. Seeds: a welded vertex is seeded with the nearest of its 4 nearest
 *     bones that it "sees": the segment from the vertex to the closest point
 *     of the bone crosses no other surface (Embree), and the bone is at most
 *     twice as far as the nearest one.
 *  3. Region growing: multi-source Dijkstra over the welded edge graph
 *     (edge length costs) from the seeds gives every other vertex the owner
 *     of the geodesically nearest seed; vertices of components without any
 *     seed take their nearest bone.
 *  4. Parts: each joint is mapped to one of 14 parts by its name tokens
 *     (side: "L", "Left", "_l", ".L", a leading l/r; kind: hand, finger…,
 *     forearm, elbow, arm, thigh, upleg, leg, knee, shin, calf, foot, toe,
 *     spine, hips, pelvis, neck, head…); unrecognised names inherit their
 *     parent's part (tails, ears, props). When the names recognise fewer
 *     than four limbs, a geometric fallback from the skeleton's topology is
 *     used instead: the spine is the path from the root to the highest leaf,
 *     limbs are subtrees hanging off it (legs: the two reaching lowest; arms:
 *     the two reaching farthest sideways), sides by the sign of the limb's
 *     lateral offset from the root, and elbows/knees/wrists/ankles found
 *     along each limb's longest chain. */
#ifndef MIMIC_CONTEXT_SEGMENT_H
#define MIMIC_CONTEXT_SEGMENT_H
#include "mimic.h"

enum {
    MIMIC_PART_HEAD = 0,        /* head and neck */
    MIMIC_PART_TORSO,           /* spine, chest, hips/pelvis, clavicles, tail */
    MIMIC_PART_UPPER_ARM_L, MIMIC_PART_UPPER_ARM_R,
    MIMIC_PART_FOREARM_L, MIMIC_PART_FOREARM_R,
    MIMIC_PART_HAND_L, MIMIC_PART_HAND_R,   /* with the fingers */
    MIMIC_PART_THIGH_L, MIMIC_PART_THIGH_R,
    MIMIC_PART_SHIN_L, MIMIC_PART_SHIN_R,
    MIMIC_PART_FOOT_L, MIMIC_PART_FOOT_R,   /* with the toes */
    MIMIC_PART_COUNT
};

/* Name of a part id ("head", "torso", "upper_arm_l", …); "?" out of range. */
const char *mimic_part_name(int part);

typedef struct mimic_parts {
    int nv;             /* raw vertices of the mesh */
    int *vertex_part;   /* nv: part id of every raw vertex */
    int *vertex_joint;  /* nv: joint owning the bone the vertex was given to */
    int njoints;
    int *joint_part;    /* njoints: part of the bones a joint owns (its bone→part map) */
    int counts[MIMIC_PART_COUNT];   /* raw vertices per part */
    int from_names;     /* 1: parts from joint names, 0: geometric fallback */
    int lateral_axis;   /* 0, 1 or 2: the axis along which left/right differ */
    double height;      /* extent of the mesh along the up axis */
} mimic_parts;

void mimic_parts_free(mimic_parts *p);

/* Maps each joint of s to a part (joint_part, njoints entries) from its name,
 * or by the geometric fallback when names are not recognised (see above).
 * up: the up axis (UNKNOWN: the larger extent of y and z of the joints).
 * Returns 1 when the names were used, 0 for the fallback. `force_geometric`
 * skips the names. */
int mimic_joint_parts(const mimic_skeleton *s, mimic_up up, int force_geometric, int *joint_part);

/* Which joints deform the skin: deforming[j] = 1 when some vertex of c has a
 * non-zero weight on joint j; all 1 when c has no skin. deforming holds
 * c->skel.njoints entries. */
void mimic_deforming_joints(const mimic_character *c, unsigned char *deforming);

/* Segments mesh m (any polygon soup; welded adjacency) around skeleton s
 * (joint positions s->joints[].pos in the mesh's space). deforming: per
 * joint 1/0 (see above), NULL: every joint deforms. up as above. Fills *out
 * (free with mimic_parts_free). Fails on an empty mesh or skeleton. */
mimic_result mimic_segment(const mimic_mesh *m, const mimic_skeleton *s,
                           const unsigned char *deforming, mimic_up up,
                           mimic_parts *out, mimic_error *err);

/* Parts closer than this fraction of the height in the rest (calibration)
 * pose may touch: the Context Graph and the contact responses leave such
 * pairs alone. Measured: pairs beyond parent/child links in the A-pose, at
 * 0.005 / 0.01 / 0.02 / 0.03 / 0.04 of the height: mrfixit 0 0 4 4 5,
 * snoutx10k 2 4 5 5 5, BCN_Epileptic 1 1 1 1 1. 0.02–0.03 is the plateau
 * where every character keeps the same pairs (forearms and hands against the
 * torso; the thighs of snoutx10k and BCN_Epileptic); 0.04 adds mrfixit's
 * thighs, 0.01 loses its arms resting on the torso. */
#define MIMIC_PARTS_TOUCH 0.02

/* Adjacent parts: a part holding a joint and the part holding its child, or
 * two parts with vertices closer than `frac`·height (0: MIMIC_PARTS_TOUCH)
 * in the rest pose m. Fills adj (MIMIC_PART_COUNT×MIMIC_PART_COUNT, row-major, symmetric,
 * 1 = adjacent, diagonal 1). p must come from mimic_segment(m, s, …). */
mimic_result mimic_parts_adjacency(const mimic_parts *p, const mimic_mesh *m,
                                   const mimic_skeleton *s, double frac,
                                   unsigned char *adj, mimic_error *err);

/* Per-part colours (RGB), distinct for neighbouring parts. */
extern const unsigned char mimic_part_colors[MIMIC_PART_COUNT][3];

/* Writes m with its parts as a binary little-endian PLY, atomically: per
 * vertex float x y z, uchar red green blue (mimic_part_colors) and int part;
 * m's polygons as "list uchar int vertex_indices" (fan triangles instead
 * when a polygon has more than 255 corners). The header comment lists the
 * part names by id. */
mimic_result mimic_parts_write_ply(const char *path, const mimic_mesh *m, const mimic_parts *p,
                                   mimic_error *err);
#endif
