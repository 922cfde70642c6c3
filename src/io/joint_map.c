/* Joint map: a JSON object {"source joint": "target joint", …} saying which
 * target joint each source joint corresponds to (mimic_retarget_options'
 * joint_map). */
#include <cjson/cJSON.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

/* Joint maps are a few kilobytes; the cap keeps a wrong file from being read. */
#define JOINT_MAP_MAX_BYTES ((size_t)1 << 20)

void mimic_joint_map_free(char **pairs, int npairs)
{
    if (!pairs) return;
    for (int k = 0; k < 2 * npairs; k++) free(pairs[k]);
    free(pairs);
}

mimic_result mimic_parse_joint_map(const char *text, size_t len, char ***pairs, int *npairs,
                                   mimic_error *err)
{
    *pairs = NULL;
    *npairs = 0;
    cJSON *o = cJSON_ParseWithLength(text, len);
    if (!cJSON_IsObject(o)) {
        cJSON_Delete(o);
        return mimic_fail(err, MIMIC_ERR_INPUT, "not a JSON object of source name -> target name");
    }
    int n = cJSON_GetArraySize(o);
    char **map = mimic_calloc(2 * (size_t)n + 1, sizeof *map);
    if (!map) {
        cJSON_Delete(o);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for the joint map");
    }
    int k = 0;
    mimic_result r = MIMIC_OK;
    for (const cJSON *e = o->child; e && !r; e = e->next, k++) {
        if (!cJSON_IsString(e) || !e->string || !e->valuestring)
            r = mimic_fail(err, MIMIC_ERR_INPUT, "every value must be a target joint name");
        else if (!(map[2 * k] = strdup(e->string)) || !(map[2 * k + 1] = strdup(e->valuestring)))
            r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for the joint map");
    }
    cJSON_Delete(o);
    if (r) {
        /* Unfilled slots are NULL (calloc), so freeing k pairs is safe. */
        mimic_joint_map_free(map, k);
        return r;
    }
    *pairs = map;
    *npairs = n;
    return MIMIC_OK;
}

mimic_result mimic_read_joint_map(const char *path, char ***pairs, int *npairs, mimic_error *err)
{
    *pairs = NULL;
    *npairs = 0;
    unsigned char *buf;
    size_t len;
    mimic_result r = mimic_read_file(path, JOINT_MAP_MAX_BYTES, 0, &buf, &len, err);
    if (r) return r;
    r = mimic_parse_joint_map((const char *)buf, len, pairs, npairs, err);
    free(buf);
    return r;
}
