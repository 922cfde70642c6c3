/* The mimic command line: one file per command (cmd_NAME.c) exposing
 * int cmd_NAME(int argc, char **argv) where argv[0] is the command name.
 * Commands return an exit code: 0 success, 1 usage, 2 bad input, 3 internal. */
#ifndef MIMIC_CLI_H
#define MIMIC_CLI_H
#include "mimic.h"

enum { EXIT_USAGE = 1, EXIT_INPUT = 2, EXIT_INTERNAL = 3 };

/* A macro's value as a string literal, for --help texts that state the
 * library's defaults (MIMIC_DEFAULT_* in mimic.h). */
#define CLI_STR(x) CLI_STR_(x)
#define CLI_STR_(x) #x

/* Prints "mimic: WHAT: MSG" on stderr and returns the exit code for r. */
int cli_report(const char *what, mimic_result r, const mimic_error *err);
/* Prints "mimic: MSG" and a pointer to `mimic CMD --help`; returns 1. */
int cli_usage(const char *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Option parsing: cli_opt(argc, argv, &i, "--name") returns the value of
 * "--name VALUE" or "--name=VALUE" at argv[i] (advancing i), NULL if argv[i]
 * is not that option. A missing value prints a usage error and exits 1. */
const char *cli_opt(int argc, char **argv, int *i, const char *name);
/* Parses a number; on failure prints a usage error naming opt and exits 1. */
double cli_num(const char *opt, const char *s);
int cli_int(const char *opt, const char *s);
int cli_is_help(const char *a);   /* -h or --help */
/* "x" "y" "z" "-x" "-y" "-z" into *up; returns 1 for anything else. */
int cli_parse_up(const char *v, mimic_up *up);

/* Global flags: --quiet silences progress; progress shows only on a tty. */
extern int cli_quiet;
/* Progress on stderr (frames done, rate, time left), rate-limited; only when
 * stderr is a terminal and not quiet. Call with done == total to finish. */
void cli_progress(const char *label, int done, int total);
/* cli_progress as a mimic_progress_fn (user unused). */
void cli_progress_fn(const char *label, int done, int total, void *user);

/* Which motion of a character a command works on. */
typedef struct cli_motion {
    const char *clip;   /* --clip NAME: a skeletal clip or vertex animation */
    const char *anim;   /* --anim FILE: .iqm clips on the same rig, or a cache */
    double fps;         /* --fps R: sampling rate (0: native) */
    mimic_up up;        /* --up: override */
} cli_motion;

/* Parses the options above at argv[*i] into m; returns 1 when consumed. */
int cli_motion_opt(int argc, char **argv, int *i, cli_motion *m);
/* Loads `path` into c and bakes the selected motion into a (the first clip
 * when none is named). Returns 0 or an exit code after printing the error. */
int cli_load_motion(const char *path, const cli_motion *m, mimic_character *c, mimic_anim *a);
/* The same, with a copy of the skeletal clip baked into *clip (frames 0: none). */
int cli_load_motion_clip(const char *path, const cli_motion *m, mimic_character *c, mimic_anim *a,
                         mimic_clip *clip);
/* Writes a by OUT's extension (.pc2 .mdd .glb, else a folder of OBJ); up is
 * the data's up axis (a GLB is written y-up). */
int cli_write_anim(const char *out, const mimic_mesh *mesh, const mimic_anim *a, mimic_up up);

/* Options shared by retarget and eval: what `mimic retarget --help` lists. */
typedef struct cli_pair {
    cli_motion motion;
    const char *source_joints, *target_joints, *joint_map_file;
    mimic_up target_up;
    int frame_a, frame_b;           /* --frames A:B, half-open; b < 0: to the end */
    int json;
    mimic_retarget_options ro;
    char **map;                     /* joint map storage: 2·pairs names */
    int map_pairs;
    const char *save_target_joints; /* --save-target-joints FILE */
    int placed;                     /* 1: the target's joints were placed (cli_place_joints) */
    mimic_place_report place;       /* ... and how */
    mimic_clip clip;                /* the source's skeletal clip baked (frames 0: none) */
} cli_pair;

/* The help text of the options above. */
extern const char *cli_pair_help;
/* Consumes one of the shared options at argv[*i] into p; returns 1 if so. */
int cli_pair_opt(int argc, char **argv, int *i, cli_pair *p);
/* Loads the source (with its motion, cut to --frames, and p->clip) and the
 * target, applies joints files and the joint map. Returns 0 or an exit code (error printed). */
int cli_pair_load(cli_pair *p, const char *source, const char *target, mimic_character *src,
                  mimic_anim *anim, mimic_character *tgt);
void cli_pair_free(cli_pair *p);
/* The file an error of mimic_retarget_create is about (err->side): that
 * side's joints file when one was given, else its character file; the source
 * when the error names no side. */
const char *cli_pair_culprit(const cli_pair *p, const char *source, const char *target,
                             const mimic_error *err);
/* Joints for a target without any (place.c): src's placed in tgt's mesh
 * (mimic_place_joints), tgt->up set from the search, saved to
 * p->save_target_joints if given. Returns 0 or an exit code (error printed,
 * naming the target). */
int cli_place_joints(cli_pair *p, const char *target, const mimic_character *src, mimic_character *tgt);

int cmd_info(int argc, char **argv);
int cmd_bake(int argc, char **argv);
int cmd_convert(int argc, char **argv);
int cmd_retarget(int argc, char **argv);
int cmd_eval(int argc, char **argv);
/* mimic eval retarget (eval_retarget.c); argv[0] is "retarget". */
int eval_retarget(int argc, char **argv);
/* mimic eval skin (eval_skin.c); argv[0] is "eval skin". */
int eval_skin(int argc, char **argv);
int cmd_segment(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_view(int argc, char **argv);
int cmd_joints(int argc, char **argv);
int cmd_skin(int argc, char **argv);
int cmd_batch(int argc, char **argv);
#endif
