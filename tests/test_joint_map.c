/* mimic_read_joint_map / mimic_parse_joint_map: the pairs in file order,
 * clean refusals of what is not an object of names. */
#include "check.h"

TEST(pairs_in_order)
{
    const char *text = "{\"Hips\": \"pelvis\", \"Spine\": \"spine_01\"}";
    char **p = NULL;
    int n = -1;
    CHECK_OK(mimic_parse_joint_map(text, strlen(text), &p, &n, &e_));
    CHECK(n == 2 && p);
    if (n == 2 && p) {
        CHECK(!strcmp(p[0], "Hips") && !strcmp(p[1], "pelvis"));
        CHECK(!strcmp(p[2], "Spine") && !strcmp(p[3], "spine_01"));
        CHECK(p[4] == NULL);
    }
    mimic_joint_map_free(p, n);
}

TEST(from_a_file)
{
    char path[512];
    snprintf(path, sizeof path, "%s/map.json", test_tmpdir());
    FILE *f = fopen(path, "w");
    fputs("{\"a\": \"b\"}\n", f);
    fclose(f);
    char **p = NULL;
    int n = 0;
    CHECK_OK(mimic_read_joint_map(path, &p, &n, &e_));
    CHECK(n == 1 && p && !strcmp(p[0], "a") && !strcmp(p[1], "b"));
    mimic_joint_map_free(p, n);
    unlink(path);
    mimic_error e = {{0}};
    CHECK(mimic_read_joint_map(path, &p, &n, &e) == MIMIC_ERR_INPUT && e.msg[0]);
    CHECK(!p && n == 0);
}

TEST(refusals)
{
    const char *bad[] = {"[\"a\", \"b\"]", "{\"a\": 1}", "{\"a\": \"b\", \"c\": null}", "{\"a\":",
                         "", "\"a\""};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char **p = (char **)&bad; /* must be reset */
        int n = 7;
        mimic_error e = {{0}};
        CHECK(mimic_parse_joint_map(bad[i], strlen(bad[i]), &p, &n, &e) == MIMIC_ERR_INPUT);
        CHECK(e.msg[0] && !p && n == 0);
    }
}

int main(void)
{
    RUN(pairs_in_order);
    RUN(from_a_file);
    RUN(refusals);
    DONE("test_joint_map");
}
