/* mimic: the command-line tool. Dispatches to one function per command. */
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"

static const struct {
    const char *name;
    int (*run)(int, char **);
    const char *summary;
} commands[] = {
    {"info", cmd_info, "describe a mesh, rig, clips or animation"},
    {"bake", cmd_bake, "bake a skeletal clip to a vertex animation"},
    {"convert", cmd_convert, "convert meshes, caches and joints between formats"},
    {"retarget", cmd_retarget, "retarget a motion onto another character's surface"},
    {"eval", cmd_eval, "measure the method: self-retarget (Table 1), contacts and penetration"},
    {"render", cmd_render, "render frames or a contact sheet to PNG (software, no GPU)"},
    {"view", cmd_view, "write an offline WebGL viewer folder of an animation (--serve serves it)"},
    {"joints", cmd_joints, "place a rig's joints inside an unrigged mesh by registration"},
    {"segment", cmd_segment, "split a mesh into body parts (coloured PLY)"},
    {"skin", cmd_skin, "automatic skin weights for a mesh and its joints (rigged GLB)"},
    {"batch", cmd_batch, "retarget a manifest of clips onto targets (cached, resumable, Slurm)"},
};

static void usage(FILE *f)
{
    fprintf(f, "usage: mimic COMMAND [options]\n\n"
               "mimic retargets animation from one character onto another by deforming\n"
               "the target's surface with harmonic maps (Liu et al., MIG 2018).\n\ncommands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\n'mimic COMMAND --help' documents each command's options.\n"
               "Exit codes: 0 success, 1 usage, 2 bad input, 3 internal error.\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    if (cli_is_help(argv[1]) || !strcmp(argv[1], "help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("mimic %s\n", MIMIC_VERSION);
        return 0;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name)) return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "mimic: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return EXIT_USAGE;
}
