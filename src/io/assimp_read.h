/* The assimp reader itself, run by mimic_read_assimp (assimp_guard.c) in a
 * child process first. */
#ifndef MIMIC_ASSIMP_READ_H
#define MIMIC_ASSIMP_READ_H
#include "mimic.h"

/* mimic_read_assimp's contract, in this process and without a time limit. */
mimic_result mimic_read_assimp_direct(const char *path, mimic_character *out, mimic_error *err);

#endif
