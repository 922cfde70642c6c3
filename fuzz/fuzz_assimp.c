/* The assimp entry point (src/io/assimp_read.c through mimic_load). The
 * first byte of the input picks the extension of the file the rest is
 * written to (assimp chooses its importer by extension, then by content),
 * so one corpus covers the text and binary formats mimic reads through
 * assimp. Extensions mimic reads itself (obj, ply, off, iqm, md2) are not
 * in the list. Odd-sized inputs are loaded at 30 fps (`--fps 30`), even-sized
 * ones at their own rate. assimp reads in a child process
 * (src/io/assimp_guard.c) given 1 s of CPU time unless MIMIC_IMPORT_SECONDS
 * says otherwise: a file it loops on is an error, not a hang. A child that
 * crashed or was stopped by a sanitizer breaks the contract, so that a fault
 * in mimic's conversion, which the child runs first, is not taken for a
 * refusal (assimp's own crashes are found too, and sorted out by hand). The
 * guard's messages are matched at the start: assimp's own ("assimp: ...")
 * quote the input. */
#include "fuzz.h"

static const char *const exts[] = {"x", "dae", "gltf", "glb", "fbx", "smd", "b3d",
                                   "ms3d", "3ds", "md5mesh", "stl", "ase", "mesh.xml", "bvh",
                                   "lwo", "ac", "nff", "raw"};
#define NEXTS (sizeof exts / sizeof exts[0])

int fuzz_assimp(const uint8_t *data, size_t size)
{
    setenv("MIMIC_IMPORT_SECONDS", "1", 0);
    if (size < 1) return MIMIC_ERR_INPUT; /* no format byte */
    const char *path = fuzz_write(data + 1, size - 1, "assimp", exts[data[0] % NEXTS]);
    mimic_character c = {0};
    mimic_error e = {{0}};
    mimic_load_options o = {.fps = size & 1 ? 30 : 0};
    mimic_result r = mimic_load(path, &o, &c, &e);
    int ok = fuzz_result_ok(r, &e) && (r || fuzz_character_ok(&c)) &&
             strncmp(e.msg, "assimp crashed", 14) != 0 && strncmp(e.msg, "assimp stopped", 14) != 0;
    mimic_character_free(&c);
    return ok ? (int)r : -1;
}
FUZZ_MAIN(fuzz_assimp)
