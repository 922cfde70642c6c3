/*
 * mimic — surface-based motion retargeting (Liu, Mucherino, Hoyet, Multon,
 * MIG 2018). One public header.
 *
 * Conventions used by every function below:
 *  - Positions are row-major n×3 arrays (x0 y0 z0 x1 y1 z1 …).
 *  - 4×4 matrices are row-major and act on column vectors: p' = M p, with the
 *    translation in elements 3, 7, 11.
 *  - Quaternions are (x, y, z, w).
 *  - Functions that can fail return a mimic_result and, when `err` is not
 *    NULL, write one human-readable line (no file name, no trailing newline)
 *    into err->msg. The CLI prints it as "mimic: FILE: msg".
 *  - Every struct filled by the library is released by its mimic_*_free
 *    function; a zero-initialised struct is a valid empty value and may be
 *    freed.
 */
#ifndef MIMIC_H
#define MIMIC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MIMIC_VERSION "0.1.0"
#define MIMIC_NAME_MAX 64

/* What libmimic exports: it is built with -fvisibility=hidden, so
 * libmimic.so exports the functions declared here and nothing else. */
#if defined(__GNUC__)
#define MIMIC_API __attribute__((visibility("default")))
#else
#define MIMIC_API
#endif

typedef enum mimic_result {
    MIMIC_OK = 0,
    MIMIC_ERR_USAGE = 1,    /* caller passed something invalid */
    MIMIC_ERR_INPUT = 2,    /* a file or its data is malformed or unsupported */
    MIMIC_ERR_INTERNAL = 3  /* out of memory, I/O failure, numerical failure */
} mimic_result;

typedef struct mimic_error {
    char msg[512];
    int side;   /* which input the error is about, set by every failure:
                   -1 none (or not known), 0 the source, 1 the target
                   (mimic_retarget_create), so a caller names the right file */
} mimic_error;

/* Writes a formatted message into err (if not NULL), sets err->side to -1
 * and returns code. */
MIMIC_API mimic_result mimic_fail(mimic_error *err, mimic_result code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* ------------------------------------------------------------------ defaults */

/* What a zero field of an options struct means where its comment names one
 * of these; `mimic CMD --help` prints the same values. The measurements that
 * chose them sit beside the code that applies them (harmonic/singularities.c,
 * synthesis/synthesis.c, synthesis/retarget.c, synthesis/correction.c). */
#define MIMIC_DEFAULT_FPS 30               /* a clip or vertex animation whose file
                                              states no rate */
#define MIMIC_DEFAULT_THREADS 2            /* every `threads` option left 0 */
#define MIMIC_DEFAULT_SINGULARITIES 384    /* singularity points per character */
#define MIMIC_DEFAULT_OFFSET 0.04          /* their offset outside the surface,
                                              fraction of the height */
#define MIMIC_DEFAULT_SVD_CUTOFF 1e-6      /* relative singular-value cutoff */
#define MIMIC_DEFAULT_W_SMOOTH 5e-8        /* synthesis weights (height-1 units) */
#define MIMIC_DEFAULT_W_POS 100
#define MIMIC_DEFAULT_W_BONE 0.1
#define MIMIC_DEFAULT_W_SPATIAL 30         /* Context Graph weights */
#define MIMIC_DEFAULT_W_VOLUME 1
#define MIMIC_DEFAULT_W_NEAR 100
#define MIMIC_DEFAULT_NEAR_EDGE 0.05       /* fraction of the source height */
#define MIMIC_DEFAULT_W_CONTACT 3000       /* the harmonic method's contact response */
#define MIMIC_DEFAULT_CONTEXT_SMOOTH 0.1   /* seconds over which a whole clip's per-frame
                                              Context Graph corrections grow and fade */
#define MIMIC_DEFAULT_W_CONTACT_SKINNED 30 /* the skinned method's (contact = 1) */
#define MIMIC_DEFAULT_GRAPH_MAX_EDGE 1     /* fraction of the height */
#define MIMIC_DEFAULT_BONE_POINTS 8        /* Jacobian points per bone besides its joints */
#define MIMIC_DEFAULT_REFINE_ITERATIONS 1  /* a sequence onto the rig, 22 clips both ways: 0.272/0.133%; 2: 0.273/0.137% */
#define MIMIC_DEFAULT_HEAT 2               /* bone heat c in H = c / d² (automatic weights;
                                              1.5..3 within 2% on the cube2 rigs) */
#define MIMIC_DEFAULT_MAX_INFLUENCES 4     /* automatic weights kept per vertex */
#define MIMIC_DEFAULT_PLACE_RESIDUAL 0.01  /* joint placement fails above this registration
                                              RMS (fraction of the target's height) */
#define MIMIC_DEFAULT_PLACE_FIT 0.06       /* …or this rigid-fit surface distance */
#define MIMIC_DEFAULT_GLB_MAX_ERROR 1e-3   /* GLB morph compression (fraction of height) */

/* ------------------------------------------------------------------ mesh */

/* One mesh of a file (an OBJ group, an assimp aiMesh): a contiguous range of
 * raw vertices and of polygons. */
typedef struct mimic_submesh {
    char name[MIMIC_NAME_MAX];
    int first_vertex, vertex_count;   /* raw vertices */
    int first_poly, poly_count;       /* polygons */
    int welded_count;                 /* distinct positions inside this submesh */
} mimic_submesh;

/* A polygon mesh in the file's own ("raw") vertex order.
 *  v          nv×3 raw positions (row-major)
 *  poly_start npoly+1 offsets into poly_idx; polygon p uses
 *             poly_idx[poly_start[p] .. poly_start[p+1]-1] (raw indices)
 *  tri        ntri×3 raw vertex indices: polygons fan-triangulated, in order,
 *             each shell wound outward whatever the polygons' winding
 *  weld       nv entries: raw vertex -> welded vertex (exactly equal positions
 *             share one welded vertex; welded ids in order of first use)
 *  nwelded    number of welded vertices */
typedef struct mimic_mesh {
    int nv;
    double *v;
    int npoly;
    int *poly_start;
    int *poly_idx;
    int ntri;
    int *tri;
    int nsub;
    mimic_submesh *sub;
    int nwelded;
    int *weld;
} mimic_mesh;

MIMIC_API void mimic_mesh_free(mimic_mesh *m);

/* Builds tri from the polygons and weld/nwelded (and sub[].welded_count) from
 * the positions. Readers call it once the polygons and submeshes are set.
 * tri is then wound outward per shell (sets of triangles connected through
 * manifold welded edges): consistently within the shell, then so that its
 * signed volume is positive (a flat shell: a canonical winding), so a mesh
 * and any copy with faces reversed get the same tri up to the order of a
 * polygon's triangles. The polygons are left as they are. */
MIMIC_API mimic_result mimic_mesh_finish(mimic_mesh *m, mimic_error *err);

/* Deep copy. */
MIMIC_API mimic_result mimic_mesh_copy(mimic_mesh *dst, const mimic_mesh *src, mimic_error *err);

/* Topology and size, on welded vertices.
 * boundary edges: used by exactly one triangle; non-manifold: by three or
 * more; components: connected sets of welded vertices through triangles
 * (isolated vertices count as components). */
typedef struct mimic_mesh_stats {
    int components;
    int boundary_edges;
    int nonmanifold_edges;
    double bbox_min[3], bbox_max[3];
} mimic_mesh_stats;

MIMIC_API mimic_result mimic_mesh_stats_compute(const mimic_mesh *m, mimic_mesh_stats *s, mimic_error *err);

/* ------------------------------------------------------------------ skeleton */

/* A joint. `rest_local` is the transform relative to the parent joint in the
 * bind/rest pose (for a root: relative to the model); a joint may carry no
 * skin (an animated armature object or root node above the bones). `pre` is the fixed
 * transform of any non-joint scene nodes between the parent joint (or the
 * model root) and this joint, applied before rest_local:
 *   global(j) = global(parent) · pre(j) · local(j).
 * `bind_global` is global(j) in the bind pose; `inv_bind` maps model space to
 * joint space at bind time (assimp's offset matrix), so the skinning matrix of
 * a pose is global_pose(j) · inv_bind(j). */
typedef struct mimic_joint {
    char name[MIMIC_NAME_MAX];
    int parent;                 /* -1 for a root; parents precede children */
    double pre[16];
    double rest_local[16];
    double bind_global[16];
    double inv_bind[16];
    double pos[3];              /* bind position = translation of bind_global */
    int no_deform;              /* 1: known to move no vertex (a helper: IK goal,
                                   socket; a rig's joint without weights, or a
                                   joints file's "deform": false); 0: may deform */
} mimic_joint;

typedef struct mimic_skeleton {
    int njoints;
    mimic_joint *joints;
} mimic_skeleton;

MIMIC_API void mimic_skeleton_free(mimic_skeleton *s);
MIMIC_API int mimic_skeleton_find(const mimic_skeleton *s, const char *name); /* -1 if absent */

/* Skin weights in CSR form over raw vertices: vertex i is influenced by
 * joint[start[i] .. start[i+1]-1] with weight[...] (summing to 1). */
typedef struct mimic_skin {
    int nv;
    int *start;     /* nv+1 */
    int *joint;
    float *weight;
} mimic_skin;

MIMIC_API void mimic_skin_free(mimic_skin *s);

/* ------------------------------------------------------------------ animation */

/* A keyframe track of one joint's local transform. Times in seconds. Missing
 * channels (count 0) keep the joint's rest value. */
typedef struct mimic_track {
    int joint;
    int npos, nrot, nscale;
    double *pos_t;   float *pos;    /* npos, npos×3 */
    double *rot_t;   float *rot;    /* nrot, nrot×4 (x y z w) */
    double *scale_t; float *scale;  /* nscale, nscale×3 */
} mimic_track;

/* A skeletal clip: tracks sampled at `fps` for `frames` frames (frame k is at
 * time k/fps; frames = round(duration·fps)+1). */
typedef struct mimic_clip {
    char name[MIMIC_NAME_MAX];
    double duration;        /* seconds */
    double fps;             /* native or chosen sampling rate */
    int frames;
    int ntracks;
    mimic_track *tracks;
    int nlerp;              /* 1: rotation keys blended component-wise and
                               normalised, as Blender plays glTF; 0: slerp */
} mimic_clip;

MIMIC_API void mimic_clip_free(mimic_clip *c);

/* A vertex animation: `frames` frames of nv positions, float, row-major
 * frames×nv×3, in the raw vertex order of the mesh it animates. Baked from
 * a skeletal clip (mimic_bake_clip), it also keeps each frame's global
 * joint transforms: globals, frames×njoints×16 (NULL and 0 otherwise), which
 * the skinned method reads instead of fitting them to a rigged source's
 * vertices (a joint the rig animates without weights, a toe, still moves). */
typedef struct mimic_anim {
    char name[MIMIC_NAME_MAX];
    int frames;
    int nv;
    double fps;
    float *pos;
    int njoints;
    double *globals;
} mimic_anim;

MIMIC_API void mimic_anim_free(mimic_anim *a);
MIMIC_API mimic_result mimic_anim_alloc(mimic_anim *a, int frames, int nv, mimic_error *err);
/* Keeps frames [first, end) of a (0 <= first < end <= a->frames), positions
 * and joint transforms alike, moved to the front of their arrays. */
MIMIC_API void mimic_anim_slice(mimic_anim *a, int first, int end);

/* ------------------------------------------------------------------ character */

/* The direction from a character's feet to its head: an axis with its sign.
 * Y and Z keep their values (+y, +z); the others were added later. */
typedef enum mimic_up {
    MIMIC_UP_UNKNOWN = 0,
    MIMIC_UP_Y = 1, MIMIC_UP_Z = 2, MIMIC_UP_X = 3,
    MIMIC_UP_NEG_X = 4, MIMIC_UP_NEG_Y = 5, MIMIC_UP_NEG_Z = 6
} mimic_up;

/* Axis (0 x, 1 y, 2 z) and sign (+1 or −1) of an up direction; UNKNOWN (or
 * any value outside the enum) reads as +y. */
MIMIC_API int mimic_up_axis(mimic_up up);
MIMIC_API int mimic_up_sign(mimic_up up);
/* The up direction of an axis (0..2) and a sign (< 0: negative). */
MIMIC_API mimic_up mimic_up_make(int axis, int sign);
/* "x" "y" "z" "-x" "-y" "-z" (UNKNOWN: "y"); parsing accepts those (and
 * "+x" …) and returns UNKNOWN for anything else. */
MIMIC_API const char *mimic_up_name(mimic_up up);
MIMIC_API mimic_up mimic_up_parse(const char *s);

/* Everything a file can hold. Any part may be empty (njoints 0, nclips 0…). */
typedef struct mimic_character {
    mimic_mesh mesh;
    mimic_skeleton skel;
    mimic_skin skin;        /* skin.nv == mesh.nv when present, else 0 */
    int nclips;
    mimic_clip *clips;
    int nanims;
    mimic_anim *anims;      /* vertex animations (MD2 groups, OBJ folders…) */
    mimic_up up;            /* resolved up axis */
    int up_from_format;     /* 1 when the format states the up axis */
} mimic_character;

MIMIC_API void mimic_character_free(mimic_character *c);

/* Sets no_deform on the joints of a rigged character that move no vertex
 * (nothing without a skin). */
MIMIC_API void mimic_mark_helper_joints(mimic_character *c);

/* Leaves what a user without a rig has: the bind mesh and the joints' bind
 * positions as a joints file from `mimic convert` gives them (identity
 * rotations, helper joints marked), no skin and no skeletal clips (vertex
 * animations stay). */
MIMIC_API void mimic_character_strip_rig(mimic_character *c);

/* A copy of c's mesh and joints, stripped as above (no animations). */
MIMIC_API mimic_result mimic_character_unrigged_copy(const mimic_character *c, mimic_character *out,
                                           mimic_error *err);

/* ------------------------------------------------------------------ reading */

typedef struct mimic_load_options {
    mimic_up up;            /* UNKNOWN (0): from the format or detected */
    double fps;             /* 0: clips keep their native rate (MIMIC_DEFAULT_FPS
                               if none) */
} mimic_load_options;

/* Reads a character from `path`, chosen by extension: .obj .ply .off (by
 * hand), .iqm (by hand), .md2 (by hand), a directory of .obj files (a vertex
 * animation, natural sort; the first file gives the mesh), .json (a joints
 * file: skeleton only), anything else through assimp. opt may be NULL. */
MIMIC_API mimic_result mimic_load(const char *path, const mimic_load_options *opt,
                        mimic_character *out, mimic_error *err);

/* Sets a loaded clip's sampling rate: fps (<= 0: its own, 30 when it has
 * none) and frames = round(duration·fps)+1, as mimic_load does for every
 * clip. A count over 2^26 (a duration read at another rate can be any size)
 * is refused with MIMIC_ERR_INPUT, the clip unchanged. */
MIMIC_API mimic_result mimic_clip_set_fps(mimic_clip *c, double fps, mimic_error *err);

/* Reads a vertex animation (.pc2, .mdd, .md2, or an OBJ directory) for a mesh
 * of nv raw vertices (nv <= 0: accept any count). */
MIMIC_API mimic_result mimic_load_anim(const char *path, int nv, double fps,
                             mimic_anim *out, mimic_error *err);

/* Reads the clips of an animation-only IQM file (or an IQM model's own clips)
 * and binds them to `skel` by joint index and parent array; refuses a
 * mismatch. Appends to *clips / *nclips. */
MIMIC_API mimic_result mimic_load_iqm_clips(const char *path, const mimic_skeleton *skel,
                                  mimic_clip **clips, int *nclips, mimic_error *err);

/* Individual readers (the dispatcher above calls these). */
MIMIC_API mimic_result mimic_read_obj(const char *path, mimic_mesh *out, mimic_error *err);
MIMIC_API mimic_result mimic_read_ply(const char *path, mimic_mesh *out, mimic_error *err);
MIMIC_API mimic_result mimic_read_off(const char *path, mimic_mesh *out, mimic_error *err);
MIMIC_API mimic_result mimic_read_obj_dir(const char *dir, mimic_character *out, mimic_error *err);
MIMIC_API mimic_result mimic_read_iqm(const char *path, mimic_character *out, mimic_error *err);
MIMIC_API mimic_result mimic_read_md2(const char *path, mimic_character *out, mimic_error *err);
/* mimic_read_assimp reads in a child process first (fork), so that a file on
 * which assimp loops or crashes is an error (MIMIC_ERR_INPUT: "assimp did not
 * finish reading it…", "assimp crashed…"), not a hang or a crash of the
 * caller. The child's limit is MIMIC_IMPORT_SECONDS of CPU time (environment,
 * at least 0.01), by default 30 s plus 1 s per MB of the file, and ten
 * times that plus 60 s of wall time. */
MIMIC_API mimic_result mimic_read_assimp(const char *path, mimic_character *out, mimic_error *err);
MIMIC_API mimic_result mimic_read_pc2(const char *path, mimic_anim *out, mimic_error *err);
MIMIC_API mimic_result mimic_read_mdd(const char *path, mimic_anim *out, mimic_error *err);

/* Joints file: {"up":"y"|"z"|"-y"|…,"joints":[{"name":…,"position":[x,y,z],
 * "parent":null|"name"[,"deform":false]}…]} ("deform": false marks a helper
 * joint, mimic_joint.no_deform; written for the joints of a rig that move no
 * vertex). Joints get identity rotations; pos and the
 * translations of bind_global/rest_local are set, inv_bind is its inverse. */
MIMIC_API mimic_result mimic_read_joints(const char *path, mimic_skeleton *out, mimic_up *up,
                               mimic_error *err);
MIMIC_API mimic_result mimic_write_joints(const char *path, const mimic_skeleton *s, mimic_up up,
                                mimic_error *err);

/* Joint map: a JSON object {"source joint name": "target joint name", …} (at
 * most 1 MiB). On MIMIC_OK *pairs holds 2·*npairs strings, source and target
 * names alternating (then a NULL), the layout of
 * mimic_retarget_options.joint_map; free it with mimic_joint_map_free. On an
 * error *pairs is NULL and *npairs 0. The parse variant reads `len` bytes of
 * `text` (no terminator needed). */
MIMIC_API mimic_result mimic_read_joint_map(const char *path, char ***pairs, int *npairs,
                                  mimic_error *err);
MIMIC_API mimic_result mimic_parse_joint_map(const char *text, size_t len, char ***pairs, int *npairs,
                                   mimic_error *err);
MIMIC_API void mimic_joint_map_free(char **pairs, int npairs);

/* ------------------------------------------------------------------ writing */

/* All writers write to a temporary file beside `path` and rename it, so a
 * failure leaves no partial output. */
MIMIC_API mimic_result mimic_write_obj(const char *path, const mimic_mesh *m, const float *pos,
                             mimic_error *err);             /* pos NULL: m->v */
MIMIC_API mimic_result mimic_write_obj_dir(const char *dir, const mimic_mesh *m, const mimic_anim *a,
                                 mimic_error *err);         /* frame_00000.obj … */
MIMIC_API mimic_result mimic_write_pc2(const char *path, const mimic_anim *a, mimic_error *err);
MIMIC_API mimic_result mimic_write_mdd(const char *path, const mimic_anim *a, mimic_error *err);

typedef struct mimic_glb_options {
    int components;         /* PCA morph targets; 0: chosen automatically */
    double max_error;       /* relative to height, used when components == 0
                               (0: MIMIC_DEFAULT_GLB_MAX_ERROR) */
    int one_per_frame;      /* 1: one morph target per frame instead of PCA */
    mimic_up up;            /* the data's up axis, turned to glTF's +y by
                               mimic_reorient_f (Z: (x, y, z) -> (x, z, -y));
                               UNKNOWN or Y: as is */
} mimic_glb_options;

/* Mesh + animation as a GLB (glTF 2.0 binary). With an animation, morph
 * targets + a weights animation that three.js and Blender play. opt may be
 * NULL. If rms_error is not NULL it receives the RMS reconstruction error of
 * the encoding in model units. */
MIMIC_API mimic_result mimic_write_glb(const char *path, const mimic_mesh *m, const mimic_anim *a,
                             const mimic_glb_options *opt, double *rms_error,
                             mimic_error *err);

/* A rigged GLB: m in its bind pose (positions verts, nv×3, or m->v when
 * NULL), a skin with JOINTS_0/WEIGHTS_0 (the 4 largest influences of each
 * vertex of `skin`, renormalised) and inverse bind matrices (s's inv_bind),
 * and s's joints as a node hierarchy in their bind pose. Blender imports it
 * as an armature with one vertex group per joint. up: the data's up axis
 * (turned to glTF's +y as mimic_reorient_d does). Refuses a vertex without
 * weight. */
MIMIC_API mimic_result mimic_write_glb_skinned(const char *path, const mimic_mesh *m, const double *verts,
                                     const mimic_skeleton *s, const mimic_skin *skin, mimic_up up,
                                     mimic_error *err);

/* Writes by extension: .pc2 .mdd .glb, a path ending in '/' or without an
 * extension: an OBJ folder. up: the data's up axis (only GLB, whose format
 * fixes +y up, turns any other up to it; the caches keep the frame). */
MIMIC_API mimic_result mimic_write_anim_auto(const char *path, const mimic_mesh *m, const mimic_anim *a,
                                   mimic_up up, mimic_error *err);

/* ------------------------------------------------------------------ geometry */

/* 4×4 helpers (row-major, column vectors). */
MIMIC_API void mimic_mat4_identity(double m[16]);
MIMIC_API void mimic_mat4_mul(double out[16], const double a[16], const double b[16]);
MIMIC_API int  mimic_mat4_invert(double out[16], const double m[16]);   /* 0 if singular */
MIMIC_API void mimic_mat4_from_trs(double out[16], const double t[3], const double q[4],
                         const double s[3]);
MIMIC_API void mimic_mat4_apply(const double m[16], const double p[3], double out[3]);

/* Height: extent along the up axis (its sign does not matter) of the nv
 * positions v (nv×3); 0 when nv <= 0. */
MIMIC_API double mimic_height(const double *v, int nv, mimic_up up);

/* Detects the up direction, with its sign: from the skeleton (root to the
 * first joint named "head", its largest component) when there is one, else
 * mimic_detect_up_mesh of the mesh (or of the joint positions for a joints
 * file alone). Never UNKNOWN. */
MIMIC_API mimic_up mimic_detect_up(const mimic_character *c);

/* The up direction of a mesh without joints, standing along one of the
 * axes in a T-, A- or arms-down pose. Axis: the largest extent × (1 − IoU
 * of the vertices' occupancy (24 cells along the longest extent) with its
 * mirror image across that axis's middle): a body mirrors itself left to
 * right, not head to feet, so a T-pose's arm span loses to its height.
 * Sign: the vertices' mean lies on the head's side of the middle (by 0.018
 * to 0.16 of the extent on the test characters' rest and A-poses).
 * v: nv×3 positions. nv <= 0 or a flat set: +y. */
MIMIC_API mimic_up mimic_detect_up_mesh(const double *v, int nv);

/* Global joint transforms for one frame of a clip (time t seconds), njoints×16.
 * clip NULL: the rest pose. */
MIMIC_API void mimic_pose_globals(const mimic_skeleton *s, const mimic_clip *clip, double t,
                        double *globals);

/* Linear blend skinning of the bind mesh by globals (njoints×16):
 * out[i] = Σ w · globals(j) · inv_bind(j) · v[i]. out is nv×3 float. */
MIMIC_API void mimic_skin_positions(const mimic_character *c, const double *globals, float *out);

/* Rotates n points (row-major n×3) from one up direction to another, by a
 * rotation (never a mirror): R_to · R_from⁻¹, where R_u takes +y to u: the
 * identity for +y, about x by +90° (+z), 180° (−y) and −90° (−z), about z by
 * −90° (+x) and +90° (−x). So z-up → y-up maps (x, y, z) to (x, z, −y), the
 * inverse the other way, and a character facing +z when y-up faces R_u(+z)
 * (−y when z-up). from == to (or either UNKNOWN) leaves them unchanged. */
MIMIC_API void mimic_reorient_d(double *p, size_t n, mimic_up from, mimic_up to);
MIMIC_API void mimic_reorient_f(float *p, size_t n, mimic_up from, mimic_up to);

/* The calibration pose: re-poses a rigged character through its rig into a
 * separated A-pose, the same for every character: upper arms 45° below
 * horizontal in the body's frontal plane, thighs 8° apart from vertical
 * (their forward tilt kept). Limbs are found by joint names (upperarm /
 * arm, thigh / upleg / hip with a side) and sides by their position relative
 * to the root. A joint outside a limb that sits on one of the limb's joints
 * in the bind pose (an IK goal, e.g. a HandGoal on the hand) moves with the
 * limb, with its subtree. Outputs (any may be NULL):
 *   globals  njoints×16 global joint transforms of the pose
 *   verts    nv×3 skinned positions (double, raw vertex order)
 * Returns the number of limbs re-posed (0: none recognised; outputs then hold
 * the bind pose). */
MIMIC_API int mimic_apose(const mimic_character *c, double *globals, double *verts);

/* The same re-posing with other angles: upper arms arm_deg below horizontal
 * (0: T-pose, 45: the A-pose, 90: hanging), thighs thigh_deg outward from
 * vertical (< 0: the legs stay as bound). mimic_apose is (45, 8). */
MIMIC_API int mimic_pose_limbs(const mimic_character *c, double arm_deg, double thigh_deg, double *globals,
                     double *verts);

/* Bakes a clip to a vertex animation at clip->fps (or fps if > 0). */
MIMIC_API mimic_result mimic_bake_clip(const mimic_character *c, const mimic_clip *clip, double fps,
                             mimic_anim *out, mimic_error *err);

/* ------------------------------------------------------------------ rigging */

typedef struct mimic_auto_skin_options {
    double heat;          /* c in H = c / d^2 (bone heat); 0: MIMIC_DEFAULT_HEAT */
    int max_influences;   /* kept per vertex, renormalised; 0: MIMIC_DEFAULT_MAX_INFLUENCES */
    int threads;          /* 0: MIMIC_DEFAULT_THREADS */
} mimic_auto_skin_options;

/* Automatic skin weights for a mesh from its joints (bone heat,
 * Baran & Popović 2007, or better).
 *   m          the mesh (raw vertices; weights are computed on welded
 *              vertices and copied to raw ones)
 *   verts      nv×3 positions to use instead of m->v (NULL: m->v)
 *   s          skeleton; joint positions from `joints` (m×3) or, when
 *              joints is NULL, from s->joints[j].pos
 *   deforming  njoints flags: 1 = the joint may receive weight
 *              (NULL: all). A bone runs from a joint to each child; it
 *              is driven by (its weight goes to) the parent joint.
 *   out        CSR skin over m->nv raw vertices (see mimic_skin),
 *              weights summing to 1, at most max_influences each. */
MIMIC_API mimic_result mimic_auto_skin(const mimic_mesh *m, const double *verts,
                             const mimic_skeleton *s, const double *joints,
                             const unsigned char *deforming,
                             const mimic_auto_skin_options *opt,
                             mimic_skin *out, mimic_error *err);

/* Joint placement for a mesh without joints (mimic_place_joints). */
typedef struct mimic_place_options {
    mimic_up up;            /* the target's up axis when known; UNKNOWN: searched
                               among the six signed axes */
    double max_residual;    /* the registration RMS, fraction of the target's
                               height, above which placement fails (0:
                               MIMIC_DEFAULT_PLACE_RESIDUAL) */
    double max_fit;         /* the same for the rigid fit's symmetric mean surface
                               distance (mimic_place_report.rigid_fit; 0:
                               MIMIC_DEFAULT_PLACE_FIT):
                               a mesh unlike the source's */
    int supports;           /* 1: each joint carried by its surrounding surface
                               alone, instead of the source's skeleton aligned
                               bone by bone (src/rig/place_joints.c) */
} mimic_place_options;

typedef struct mimic_place_report {
    int joints;             /* joints placed */
    int up_axis;            /* the target's up: 0 +x, 1 -x, 2 +y, 3 -y, 4 +z, 5 -z */
    mimic_up up;            /* the same as a mimic_up */
    double arm_deg;         /* the source's pose fitted: upper arms below horizontal */
    double thigh_deg;       /* ... thighs apart (< 0: as bound) */
    double rigid_fit;       /* symmetric mean surface distance after the rigid fit,
                               fraction of the target's height */
    double residual;        /* RMS distance of the registered source surface to
                               the target's, fraction of the target's height */
    double height;          /* the target's height along its up axis (its units) */
} mimic_place_report;

/* "+x" … "-z" for a mimic_place_report.up_axis. */
MIMIC_API const char *mimic_axis_name(int axis);

/* Places src's joints inside tgt's mesh (tgt's joints, rig and clips are
 * ignored). src needs a mesh and joints, with its rig's weights or without
 * (then automatic weights, mimic_auto_skin). The target's up axis is the
 * best fit of the source among the six signed axes (or opt->up), its pose
 * the best of the source re-posed through its weights (mimic_pose_limbs:
 * T-, A-pose, arms down, legs as bound or apart); then non-rigid ICP from
 * that pose, and the source's skeleton aligned bone by bone to the
 * registered surface, deforming joints kept inside the target (or, with
 * opt->supports, each joint carried by its surrounding surface). out: src's names, parents and helper
 * flags, positions in tgt's frame, identity rotations (as mimic_read_joints
 * builds them). Fails with MIMIC_ERR_INPUT when the rigid fit or the
 * registration residual is above its threshold in opt (*rep still filled). opt and rep may be NULL. */
MIMIC_API mimic_result mimic_place_joints(const mimic_character *src, const mimic_character *tgt,
                                const mimic_place_options *opt, mimic_skeleton *out,
                                mimic_place_report *rep, mimic_error *err);

/* ------------------------------------------------------------------ retargeting */

/* Retargeting methods. */
typedef enum mimic_method {
    MIMIC_METHOD_SKINNED = 0,   /* default: the target skinned (its own weights, or
                                   automatic ones from its joints) and driven by
                                   per-joint transforms read from the source's
                                   frames (through its weights, or automatic ones) */
    MIMIC_METHOD_HARMONIC = 1   /* the paper's: harmonic maps by MFS, Jacobians at
                                   the joints, the Context Graph */
} mimic_method;

typedef enum mimic_calibration {
    MIMIC_CALIB_AUTO = 0,   /* rigged: A-pose through the rig; else the mesh as is */
    MIMIC_CALIB_BIND = 1,   /* the mesh as loaded (bind pose) */
    MIMIC_CALIB_APOSE = 2   /* A-pose through the rig (an error without one) */
} mimic_calibration;

/* Options of mimic_retarget_create; zero means "default" for every field
 * (MIMIC_DEFAULT_<FIELD> above). */
typedef struct mimic_retarget_options {
    int singularities;      /* Na per character */
    double offset;          /* singularity offset, fraction of the height */
    double svd_cutoff;      /* relative singular-value cutoff */
    double w_smooth, w_pos, w_bone;      /* < 0 turns a term off, but w_pos:
                                            the root is always anchored (< 0:
                                            the default) */
    double w_spatial, w_volume;          /* Context Graph; < 0 turns a term off */
    int no_context;         /* 1: no Context Graph (spatial, volume, near edges,
                               contact response) */
    double graph_max_edge;  /* longest Context Graph edge, fraction of height */
    int bone_points;        /* Jacobian points per bone besides the joints */
    mimic_calibration calibration;
    int threads;            /* 0: MIMIC_DEFAULT_THREADS: worker threads of the
                               calibration (winding numbers, automatic weights);
                               the harmonic method also sets OpenBLAS's thread
                               count to it (openblas_set_num_threads), for the
                               whole process, not for this handle alone */
    int analysis_only;      /* 1: only the source's analysis (no joints needed;
                               tgt may be NULL; frames give fit_out only) */
    /* Joint correspondence: pairs[2k] a source joint name, pairs[2k+1] the
     * target's. NULL: by equal names. */
    const char *const *joint_map;
    int joint_map_pairs;
    double w_contact;       /* contact response (part of the Context Graph: target
                               samples found inside a part they may not touch are
                               pushed out); < 0 turns it off; no_context too;
                               the skinned method's (contact = 1) defaults to
                               MIMIC_DEFAULT_W_CONTACT_SKINNED */
    double w_near;          /* near edges: source node pairs on parts that may not
                               touch, closer than near_edge in a frame, keep their
                               offset; < 0 off; no_context too */
    double near_edge;       /* their longest length, fraction of the source height */
    double context_smooth;  /* whole clips (mimic_retarget_anim): the per-frame
                               correction of the harmonic method's near edges and
                               contacts, and of the skinned method's contact
                               response, is solved frame by frame on its own, then
                               smoothed in time (a Gaussian of this many seconds)
                               keeping each frame's push; 0: the default; < 0: off,
                               each frame's correction carried to the next as for
                               frames given one by one */
    mimic_method method;    /* MIMIC_METHOD_SKINNED (0) or MIMIC_METHOD_HARMONIC; the
                               options above from `singularities` to `near_edge`
                               and `calibration` are the harmonic method's */
    const mimic_anim *source_motion;   /* the frames to come, when known in advance
                               (may be NULL): the skinned method refits an
                               unrigged source's automatic weights to them
                               (rig/skin_refine.h); frames of other counts are
                               ignored */
    int refine_iterations;  /* that refit's iterations; < 0: none */
    int contact;            /* skinned method: 1 adds the contact response (a harmonic
                               correction field pushing limbs out of the body,
                               rig/correction.h; frames in order); off by
                               default: it costs accuracy where the source itself
                               touches or penetrates (snoutx10k taunt onto mrfixit,
                               rigged, whole clip: 0.00% -> 0.09% of the height
                               from the exact answer, penetration 0.83 -> 0.01
                               points) and time (BCN_Epileptic's 100 frames onto
                               the MakeHuman body: 0.72 s -> 1.40 s); over a whole clip it is
                               smoothed in time (context_smooth), frame by frame
                               the limbs it stops jolt */
    /* The skinned method's automatic weights of an unrigged side, computed
     * earlier by mimic_retarget_auto_weights (e.g. read from a cache); NULL:
     * computed here. Ignored for a side with its own skin; refused when its
     * vertex or joint count differs from the side's. */
    const mimic_skin *source_weights, *target_weights;
} mimic_retarget_options;

typedef struct mimic_retarget mimic_retarget;

/* What calibration decided and measured, for reports. */
typedef struct mimic_retarget_info {
    int matched;                    /* joints matched by name (or map) */
    int source_unmatched, target_unmatched;
    char unmatched[1024];           /* "side:name, …" of the unmatched joints */
    int source_limbs_reposed, target_limbs_reposed;   /* A-pose limbs, 0: none */
    int source_na, target_na;       /* singularity points placed */
    int source_nc, target_nc;       /* collocation points */
    int analysis_rank;              /* singular values kept */
    double source_height, target_height;   /* model units */
    double calib_s;                 /* seconds of one-time work */
    int frames;                     /* frames retargeted so far */
    double analysis_s, synthesis_s; /* their total time: source frame → joint
                                       Jacobians; Jacobians → target vertices */
    long near_rows, contact_rows;   /* Context Graph near edges and contact rows,
                                       summed over the frames */
    double context_smooth_s;        /* the last whole clip's smoothing of the contact
                                       correction, seconds (0: none) */
    mimic_method method;
    int source_auto_skin, target_auto_skin;  /* 1: weights computed from the joints */
    int source_refined;             /* 1: the source's weights refitted to its motion */
    double pose_disagreement_deg;   /* skinned: largest angle between matched rest
                                       bones of the two sides, before alignment */
    double pose_aligned_deg;        /* ... and in the calibration poses used */
} mimic_retarget_info;

/* Prepares retargeting from src's motion onto tgt: calibration meshes (the
 * A-pose for rigged characters, see mimic_calibration), joint matching (each
 * needs a skeleton: from its rig or a joints file put in c->skel), both
 * harmonic bases, the analysis pseudo-inverse and the factored synthesis.
 * Fails with MIMIC_ERR_INPUT, err->side naming the side at fault, when a
 * side has no mesh or no joints, when fewer than 4 joint names match (the
 * target's side: map them), or when fewer than 4 matched joints lie inside
 * both meshes or most of them lie outside one mesh (that side: joints in
 * another unit or frame than the mesh). Both characters must outlive *rt.
 *
 * The roots need not match. The harmonic method anchors the target's
 * position (w_pos) at the first source joint, in skeleton order, that is
 * matched and lies inside both meshes (the root when it is). The skinned
 * method moves a matched target root with its source joint; an unmatched
 * target root turns and moves (by the roots' height ratio) with the source
 * joint of the first matched target root, or with source joint 0 when no
 * target root is matched; other unmatched target joints follow their parents
 * rigidly, and so does the position of a matched joint without a matched
 * ancestor (its rotation follows its source joint).
 *
 * Threads: a handle is used by one thread at a time (each frame writes its
 * scratch buffers and info counters); handles share nothing but their
 * characters (read only) and OpenBLAS's process-wide thread count, which
 * the harmonic method's creation sets from opt->threads.
 * State between frames: each frame's result depends on that frame alone, in
 * any order, except with a contact response (the harmonic method's Context
 * Graph, unless w_contact < 0; the skinned method's with contact = 1), which
 * carries and smooths its correction from frame to frame: give the frames
 * in order, and call mimic_retarget_reset before another clip
 * (mimic_retarget_anim does, and over a whole clip it smooths the
 * correction both ways in time instead: context_smooth). */
MIMIC_API mimic_result mimic_retarget_create(mimic_retarget **rt, const mimic_character *src,
                                   const mimic_character *tgt, const mimic_retarget_options *opt,
                                   mimic_error *err);

MIMIC_API void mimic_retarget_get_info(const mimic_retarget *rt, mimic_retarget_info *info);

/* The calibration mesh of a side (0 source, 1 target): nv×3 positions. */
MIMIC_API const double *mimic_retarget_calibration(const mimic_retarget *rt, int side);

/* One frame: src_frame (source nv×3 float, raw order, a frame of src's
 * motion) → tgt_out (target nv×3 float, raw order). fit_out, when not NULL,
 * receives the analysis map evaluated at the source calibration vertices
 * (source nv×3) — the fit error of column (a) of `mimic eval self`.
 * tgt_out may be NULL (and must be, with analysis_only). */
MIMIC_API mimic_result mimic_retarget_frame(mimic_retarget *rt, const float *src_frame, float *tgt_out,
                                  float *fit_out, mimic_error *err);

/* n frames at once: src_frames (n × source nv×3) → tgt_out (n × target
 * nv×3). The same result as n calls of mimic_retarget_frame, with the target
 * vertices of all n evaluated in one matrix product (faster per frame from a
 * few frames on). */
MIMIC_API mimic_result mimic_retarget_frames(mimic_retarget *rt, int n, const float *src_frames,
                                   float *tgt_out, mimic_error *err);

/* n frames of a source on its own rig, given as poses: globals, n ×
 * src->skel.njoints × 16 global joint transforms (what mimic_pose_globals
 * writes, or a mimic_anim's globals) → tgt_out (n × target nv×3), in order.
 * With the skinned method and a source skinned by its own weights, the
 * rig's transforms drive the target directly, as mimic_retarget_anim does
 * with a baked clip: exact between characters on one rig, where fitting
 * transforms to the vertices cannot see a joint that moves none of them.
 * Otherwise the source mesh is skinned by each pose (mimic_skin_positions)
 * and retargeted as mimic_retarget_frames does. MIMIC_ERR_USAGE when the
 * source has no skeleton or no skin of its mesh; MIMIC_ERR_INPUT when a
 * pose gives non-finite positions. */
MIMIC_API mimic_result mimic_retarget_poses(mimic_retarget *rt, int n, const double *globals,
                                  float *tgt_out, mimic_error *err);

/* Forgets what a contact response carries from frame to frame, so that the
 * next frame starts as a clip's first does. */
MIMIC_API void mimic_retarget_reset(mimic_retarget *rt);

MIMIC_API void mimic_retarget_destroy(mimic_retarget *rt);

/* ------------------------------------------------------------------ pipeline */

/* Progress of a long call: `done` of `total` steps of the work named by
 * `label` (a method, a clip); called after each step, the last time with
 * done == total. */
typedef void (*mimic_progress_fn)(const char *label, int done, int total, void *user);

/* Which motion of a character a program works on (mimic_motion_load). */
typedef struct mimic_motion_options {
    const char *clip;       /* a skeletal clip or vertex animation by name; NULL: the first */
    const char *anim;       /* NULL: the character's own motions; a path ending in .iqm:
                               the clips of an animation file on its rig
                               (mimic_load_iqm_clips); any other: a vertex cache
                               of its mesh (mimic_load_anim) */
    double fps;             /* sampling rate of a skeletal clip (and of a cache);
                               0: the clip's own (30 when it has none) */
} mimic_motion_options;

/* The selected motion of c (loaded with mimic_load, with opt->fps as its
 * load option), baked to c->mesh.nv raw vertices a frame by linear blend
 * skinning (mimic_bake_clip) or copied from a vertex animation. A character
 * without any motion and no opt->anim gives one frame, its mesh ("rest", at
 * opt->fps or 30). clip (may be NULL) receives a copy of the skeletal clip
 * baked, with its rate and frame count (free with mimic_clip_free), or a
 * zeroed clip (frames 0) when the motion is a vertex animation or the rest
 * frame. On failure (MIMIC_ERR_INPUT: no mesh, no skeleton for an .iqm,
 * no clip of that name, a bad file) out and clip are empty and err->side
 * says which file is at fault: 0 the character's, 1 opt->anim. */
MIMIC_API mimic_result mimic_motion_load(const mimic_character *c, const mimic_motion_options *opt,
                               mimic_anim *out, mimic_clip *clip, mimic_error *err);

/* Appends the clips of an .iqm animation file on c's rig (bound by joint
 * index and parent array, mimic_load_iqm_clips) to c->clips, each at fps as
 * mimic_clip_set_fps sets it. On failure c is unchanged. */
MIMIC_API mimic_result mimic_character_add_clips(mimic_character *c, const char *iqm_path, double fps,
                                       mimic_error *err);

/* The whole motion at once: src (frames of the source mesh given to
 * mimic_retarget_create) into out (allocated: the same frames, fps and name,
 * the target's nv). batch: frames per mimic_retarget_frames call (<= 0: 16,
 * the size `mimic retarget` uses); 1: frame by frame (mimic_retarget_frame;
 * the harmonic method's batched product differs from it by float rounding,
 * 3.6e-7 of the height at most on snoutx10k's punch onto mrfixit). With a
 * contact response (or the harmonic method's near edges) and at least 4
 * frames, the clip's correction is smoothed in time unless
 * opt->context_smooth < 0, so a frame's result depends on its neighbours
 * (within 4 sigma) and batch does not matter. progress (may be NULL) is
 * called after each batch (or frame) with label "retarget". On failure out
 * is empty. */
MIMIC_API mimic_result mimic_retarget_anim(mimic_retarget *rt, const mimic_anim *src, int batch,
                                 mimic_progress_fn progress, void *user, mimic_anim *out,
                                 mimic_error *err);

/* 1 when tgt is on src's rig: the same joint count, names and parents, and
 * tgt skinned (so a clip of src poses tgt as it poses src). */
MIMIC_API int mimic_same_rig(const mimic_character *src, const mimic_character *tgt);

/* The exact answer of retargeting between characters on one rig: tgt
 * skinned by src's clip (mimic_same_rig must hold), frames `first` ..
 * first+frames-1 at fps (frame k at time k/fps), as mimic_bake_clip would
 * give them. out: frames of tgt->mesh.nv. MIMIC_ERR_INPUT when the rigs
 * differ or a pose is not finite. */
MIMIC_API mimic_result mimic_reference_anim(const mimic_character *src, const mimic_character *tgt,
                                  const mimic_clip *clip, double fps, int first, int frames,
                                  mimic_anim *out, mimic_error *err);

/* ------------------------------------------------------------------ evaluation */

/* Mean, standard deviation and maximum of pooled errors. */
typedef struct mimic_error_stats {
    double mean, std, max;
} mimic_error_stats;

typedef struct mimic_self_eval_clip {
    char name[MIMIC_NAME_MAX];
    int frames;
    int vertices;                   /* welded */
    mimic_error_stats analysis;     /* the source's harmonic map alone (Eq. 19) */
    mimic_error_stats retarget;     /* the full retarget; has_retarget 0: no joints */
    int has_retarget;
} mimic_self_eval_clip;

typedef struct mimic_self_eval {
    double height;                  /* along c->up, model units */
    double calib_s;                 /* mimic_retarget_info.calib_s */
    int singularities;              /* source_na */
    int joints_used;                /* matched */
    int nclips;
    mimic_self_eval_clip *clips;
} mimic_self_eval;

/* The paper's Table 1 experiment: c retargeted onto itself (one
 * mimic_retarget_create, options opt, may be NULL; analysis_only when c has
 * no joints). For each of c's clips (baked at their rates) and vertex
 * animations of 2 frames or more, only the one named `clip` when not NULL,
 * the distances between each source frame and (a) the analysis map at the
 * calibration mesh, (b) the retargeted frame, pooled over (frame, welded
 * vertex: its first raw copy), over the height. progress (may be NULL):
 * per frame, labelled with the clip's name. Free *out with
 * mimic_self_eval_free. */
MIMIC_API mimic_result mimic_eval_self(const mimic_character *c, const char *clip,
                             const mimic_retarget_options *opt, mimic_progress_fn progress,
                             void *user, mimic_self_eval *out, mimic_error *err);
MIMIC_API void mimic_self_eval_free(mimic_self_eval *e);

/* The methods mimic_eval_retarget compares. */
enum {
    MIMIC_EVAL_MIMIC = 0,       /* the method the options choose */
    MIMIC_EVAL_HARMONIC = 1,    /* the harmonic method with the Context Graph (not
                                   run when MIMIC_EVAL_MIMIC is it already) */
    MIMIC_EVAL_NO_CONTEXT = 2,  /* the harmonic method without it */
    MIMIC_EVAL_LBS = 3,         /* the target skinned with weights transferred from the
                                   source, driven by its bones (rigged sources only) */
    MIMIC_EVAL_METHODS = 4
};

/* One method's measures (definitions: src/eval/metrics.h): fractions of the
 * height or of the welded vertices. */
typedef struct mimic_eval_measures {
    double penetration_mean, penetration_max;
    double contact_precision, contact_recall, contact_f1, contact_error;
    double bone_length_dev, volume_change, jerk_ratio;
    double reference_error, reference_error_max;
    int has_bone_length, has_volume, has_jerk, has_reference;
    double jerk_ratio_reference;    /* jerk over the reference's own (has_reference):
                                       popping beyond what the exact answer has */
} mimic_eval_measures;

typedef struct mimic_eval_retarget_options {
    mimic_retarget_options retarget;    /* MIMIC_EVAL_MIMIC's; the harmonic ones
                                           change method and no_context only */
    unsigned methods;                   /* bits 1 << MIMIC_EVAL_…; 0: all */
    int eval_frames;                    /* frames (evenly spaced) of the penetration
                                           measure; 0: 32 */
    double inflate;                     /* != 0: every target vertex first moved along
                                           its welded area-weighted normal by inflate
                                           × height (rig kept; no reference) */
    int proportions;                    /* 1: the rigged target first re-proportioned:
                                           bones below the thighs × legs, below the
                                           upper arms × arms (src/eval/variants.h) */
    double legs, arms;
    int source_as_sequence;             /* 1: from the source's bind mesh, joints and
                                           motion alone (mimic_character_unrigged_copy) */
    int target_as_unrigged;             /* 1: onto the target's bind mesh and joints */
    int first_frame;                    /* the motion's first frame in clip (its times) */
    mimic_progress_fn progress;         /* per frame, labelled with the method */
    void *user;
} mimic_eval_retarget_options;

typedef struct mimic_eval_retarget_report {
    char clip[MIMIC_NAME_MAX];
    int frames;
    int penetration_frame_step;
    double source_penetration_mean, source_penetration_max;
    int source_contact_pairs;           /* in the first frame */
    int source_vertices, target_vertices;   /* welded */
    double target_rest_penetration;
    int reference;                      /* 1: reference_error against tgt on src's rig */
    double reference_jerk_ratio;        /* the reference's jerk over the source's (0: none) */
    int nscaled;                        /* proportions: the joints scaled */
    char (*scaled)[MIMIC_NAME_MAX];
    int ran[MIMIC_EVAL_METHODS];        /* 1: methods[m] holds its measures */
    mimic_eval_measures methods[MIMIC_EVAL_METHODS];
    int create_failed;                  /* on failure, 1: mimic_retarget_create refused
                                           the pair (err->side as it sets it) */
} mimic_eval_retarget_report;

/* `mimic eval retarget`: motion (frames of src's mesh: src's clip from
 * first_frame on, clip->frames 0 or clip NULL for a vertex animation)
 * retargeted onto tgt by each method of opt, and measured. tgt (rigged or
 * with joints) is changed first as opt asks (proportions, inflate). On
 * failure err->side says which character is at fault (0 src, 1 tgt). Free
 * *out with mimic_eval_retarget_report_free. */
MIMIC_API mimic_result mimic_eval_retarget(const mimic_character *src, mimic_character *tgt,
                                 const mimic_anim *motion, const mimic_clip *clip,
                                 const mimic_eval_retarget_options *opt,
                                 mimic_eval_retarget_report *out, mimic_error *err);
MIMIC_API void mimic_eval_retarget_report_free(mimic_eval_retarget_report *r);

/* `mimic eval skin`: automatic skin weights against a rigged character's
 * own (src/eval/skin_eval.h), per clip and pooled, fractions of the height. */
typedef struct mimic_skin_eval_clip {
    char name[MIMIC_NAME_MAX];
    int frames;
    double mean, max;       /* over the clip's frames × welded vertices */
} mimic_skin_eval_clip;

typedef struct mimic_skin_eval {
    int vertices;           /* welded */
    int deforming;          /* joints that may take weight */
    double height;          /* model units */
    double skin_s;          /* seconds of mimic_auto_skin */
    double mean, max;       /* pooled over every clip's frames and vertices */
    int nclips;
    mimic_skin_eval_clip *clips;
} mimic_skin_eval;

/* Computes automatic weights for c (rigged, skinned; opt may be NULL) and
 * measures them on each of c's clips (of 1 frame or more). Fills *out (free
 * with mimic_skin_eval_free); fails on a character without skin or clips. */
MIMIC_API mimic_result mimic_eval_skin(const mimic_character *c, const mimic_auto_skin_options *opt,
                             mimic_skin_eval *out, mimic_error *err);
MIMIC_API void mimic_skin_eval_free(mimic_skin_eval *e);

/* ------------------------------------------------------------------ motion libraries */

/* The automatic weights the skinned method gives a character without a skin
 * (its mesh and skeleton, e.g. from a joints file): the deterministic, costly
 * part of its calibration, to be stored and passed back as
 * mimic_retarget_options.source_weights / target_weights. threads <= 0:
 * MIMIC_DEFAULT_THREADS.
 * out: CSR over c->mesh.nv raw vertices. MIMIC_ERR_USAGE when c has a skin
 * or no joints. */
MIMIC_API mimic_result mimic_retarget_auto_weights(const mimic_character *c, int threads, mimic_skin *out,
                                         mimic_error *err);

/* A skin as a little-endian binary file ("MIMICSK1", nv, njoints, entries,
 * start[nv+1], joint[], weight[] float), written atomically. Reading checks
 * the magic, the counts against nv and njoints, and every index. */
MIMIC_API mimic_result mimic_skin_write(const char *path, const mimic_skin *s, int njoints,
                              mimic_error *err);
MIMIC_API mimic_result mimic_skin_read(const char *path, int nv, int njoints, mimic_skin *out,
                             mimic_error *err);

/* One line of a batch manifest: retarget `source`'s motion (its clip `clip`,
 * or the animation `anim`) onto `target`, written to `output`. Paths are
 * resolved against the manifest's folder; empty strings: absent. */
typedef struct mimic_batch_job {
    int line;                       /* CSV: the manifest line; JSON: the job's index + 1 */
    char source[1024], anim[1024], target[1024], output[1024];
    char source_joints[1024], target_joints[1024];
    char joint_map[1024];           /* JSON {"source name": "target name", …} */
    char clip[MIMIC_NAME_MAX];
    char options[512];              /* the options, normalised ("key=value …", sorted) */
    mimic_retarget_options ro;      /* from options: method, refine, threads, … */
    double fps;                     /* options fps: sampling rate of a skeletal clip (0: native) */
    mimic_up up, target_up;         /* options up / target_up (0: detected) */
    int frame_a, frame_b;           /* options frames=A:B, half-open; frame_b -1: to the end */
} mimic_batch_job;

typedef struct mimic_batch {
    char manifest[1024];
    int njobs;
    mimic_batch_job *jobs;
} mimic_batch;

/* Reads a manifest, by extension: .json, else CSV.
 *  CSV: a header line naming the columns (any order; source, target and
 *    output required; clip, anim, source_joints, target_joints, joint_map,
 *    options optional), then one job a line; fields may be "quoted" ("" for a quote);
 *    blank lines and lines starting with # are skipped.
 *  JSON: {"defaults": {…}, "jobs": [{…}, …]} or just the array; each job an
 *    object with the same keys; "defaults" fills keys a job leaves out.
 *  options: "key=value" words separated by spaces (in JSON also an object):
 *    method=skinned|harmonic refine=N fps=R frames=A:B up=UP target_up=UP
 *    (x y z -x -y -z) contact=1 no_context=1 singularities=N offset=D svd_cutoff=R bone_points=N
 *    calibration=bind|apose|auto threads=N.
 * Two jobs writing one output are refused. err: "line N: what is wrong"
 * (JSON: "job N: …"); the caller names the manifest. */
MIMIC_API mimic_result mimic_batch_read(const char *manifest, mimic_batch *out, mimic_error *err);
MIMIC_API void mimic_batch_free(mimic_batch *b);

typedef enum mimic_batch_status {
    MIMIC_BATCH_PENDING = 0,   /* not run (another shard's, or the run stopped) */
    MIMIC_BATCH_DONE = 1,      /* retargeted and written */
    MIMIC_BATCH_SKIPPED = 2,   /* its output already existed (a finished job) */
    MIMIC_BATCH_FAILED = 3     /* error says why */
} mimic_batch_status;

/* What became of one job. cache: what its calibration found in the cache,
 * over the automatic weights of its unrigged sides: hits and misses
 * (computed and stored); both 0 when both sides are rigged. */
typedef struct mimic_batch_result {
    mimic_batch_status status;
    int frames;
    int cache_hits, cache_misses;
    int calibrated;                 /* 1: this job built the calibration (0: reused the
                                       previous job's of the same pair, same worker) */
    double calib_s, seconds;        /* calibration (the weights computed or read, and
                                       mimic_retarget_create); the whole job */
    char error[2048];               /* FAILED: "FILE: what is wrong" */
} mimic_batch_result;

typedef struct mimic_batch_progress {
    int total;                      /* jobs of this run (this shard's) */
    int done, skipped, failed;      /* finished so far */
    long frames;                    /* frames retargeted so far */
    double elapsed_s, eta_s;        /* eta_s < 0: not known yet */
} mimic_batch_progress;

typedef struct mimic_batch_options {
    const char *cache_dir;          /* NULL: .mimic-cache beside the manifest */
    int jobs;                       /* worker processes; 0: 1 */
    int threads;                    /* threads of each worker (and OpenBLAS's);
                                       0: online CPUs / jobs, at least 1 */
    int shard, nshards;             /* nshards > 0: run only shard `shard` (0-based)
                                       of nshards, contiguous runs of the jobs
                                       ordered by pair */
    int force;                      /* 1: redo jobs whose output exists */
    /* Called from the calling process about 5 times a second and at the end. */
    void (*progress)(const mimic_batch_progress *p, void *user);
    void *user;
} mimic_batch_options;

/* Runs the jobs of b (or of one shard) in `jobs` worker processes
 * (processes: OpenBLAS's threads are process-wide). Jobs are ordered by
 * (source, joints, target, options); a worker keeps its calibration for the
 * next job of the same pair, and rebuilds it per clip only where the clip
 * changes it (an unrigged source's weights refitted to its motion). The
 * automatic weights of unrigged sides are cached in the cache folder under
 * the SHA-256 of the side's file and joints file bytes and its options (a
 * lock file makes concurrent workers and shards compute one once). A job
 * whose output exists is skipped; outputs are written atomically; a failed
 * job is recorded and the others go on. Each finished job appends a line to
 * CACHE/batch.log. results: b->njobs entries, PENDING for jobs of other
 * shards. Returns an error only when the run cannot start (cache folder,
 * shard, fork); failed jobs are in results. */
MIMIC_API mimic_result mimic_batch_run(const mimic_batch *b, const mimic_batch_options *opt,
                             mimic_batch_result *results, mimic_error *err);

/* A Slurm job array over the shards: writes DIR/batch.sbatch whose task K
 * runs `mimic_exe batch MANIFEST --shard K/N --jobs 1 --cache DIR --quiet`
 * (N = array tasks, threads from SLURM_CPUS_PER_TASK; DIR: cache_dir, or NULL for the
 * default of mimic_batch_run, created), with extra "#SBATCH" lines from
 * sbatch_options (space separated, e.g. "--time=10 --mem=2G"; may be NULL),
 * logs in DIR/slurm-%A_%a.out. path receives the script's path. */
MIMIC_API mimic_result mimic_batch_slurm_script(const mimic_batch *b, const char *mimic_exe,
                                      const char *cache_dir, int ntasks,
                                      const char *sbatch_options, char *path, size_t pathsize,
                                      mimic_error *err);

/* Submits the script with `sbatch --parsable`; job_id receives the array's
 * id. MIMIC_ERR_INTERNAL when sbatch is missing or refuses it. */
MIMIC_API mimic_result mimic_batch_slurm_submit(const char *script, char *job_id, size_t n, mimic_error *err);

#ifdef __cplusplus
}
#endif
#endif
