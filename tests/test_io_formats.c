/* Hand-written formats: OBJ, PLY, OFF, OBJ folders, PC2, MDD, MD2.
 * Round trips are checked bit for bit; fixtures are written by the tests
 * into test_tmpdir(). */
#include <dirent.h>
#include <sys/stat.h>
#include "check.h"

static const char *tmp_path(const char *name) {
    static char buf[4][512];
    static int k;
    k = (k + 1) & 3;
    snprintf(buf[k], sizeof buf[k], "%s/%s", test_tmpdir(), name);
    return buf[k];
}

static void write_text(const char *path, const char *text) {
    FILE *f = fopen(path, "wb");
    if (!f) { perror(path); exit(3); }
    fputs(text, f);
    fclose(f);
}

static void write_bytes(const char *path, const void *p, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f) { perror(path); exit(3); }
    fwrite(p, 1, n, f);
    fclose(f);
}

static int file_exists(const char *path) {
    struct stat st;
    return stat(path, &st) == 0;
}

/* Number of directory entries other than . and .. (-1 if dir is absent). */
static int dir_entries(const char *dir) {
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) n++;
    closedir(d);
    return n;
}

static int find_anim(const mimic_character *c, const char *name) {
    for (int i = 0; i < c->nanims; i++)
        if (strcmp(c->anims[i].name, name) == 0) return i;
    return -1;
}

static int same_polys(const mimic_mesh *a, const mimic_mesh *b) {
    return a->npoly == b->npoly &&
           !memcmp(a->poly_start, b->poly_start, sizeof(int) * (size_t)(a->npoly + 1)) &&
           !memcmp(a->poly_idx, b->poly_idx, sizeof(int) * (size_t)a->poly_start[a->npoly]);
}

/* ------------------------------------------------------------------ MD2 */

static void check_md2(const char *rel, int nv_expected) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_md2(assimp_model(rel), &c, &e_));
    CHECK(c.mesh.nv == nv_expected);
    CHECK(c.up == MIMIC_UP_Z && c.up_from_format == 1);
    int total = 0;
    for (int i = 0; i < c.nanims; i++) {
        total += c.anims[i].frames;
        CHECK(c.anims[i].fps == 10);
        CHECK(c.anims[i].nv == c.mesh.nv);
    }
    CHECK(total == 198);
    CHECK(c.nanims == 16);
    int s = find_anim(&c, "stand");
    CHECK(s == 0);
    if (s == 0) CHECK(c.anims[0].frames == 40);
    int d = find_anim(&c, "death");
    CHECK(d == 15 && c.anims[d].frames == 20);
    /* The mesh is frame 0, exactly. */
    int exact = 1;
    for (int i = 0; i < 3 * c.mesh.nv && c.nanims; i++)
        exact &= c.mesh.v[i] == (double)c.anims[0].pos[i];
    CHECK(exact);
    /* A Quake II player model is about 56 units tall (the 56-unit player box). */
    double h = mimic_height(c.mesh.v, c.mesh.nv, MIMIC_UP_Z);
    CHECK(h > 45 && h < 70);
    CHECK(c.mesh.nwelded > 0 && c.mesh.nwelded <= c.mesh.nv);
    CHECK(c.mesh.ntri == c.mesh.npoly);
    if (getenv("VERBOSE"))
        fprintf(stderr, "%s: %d raw vertices, %d welded, %d triangles, height %.3f, %d groups\n",
                rel, c.mesh.nv, c.mesh.nwelded, c.mesh.ntri, h, c.nanims);
    mimic_character_free(&c);
}

TEST(md2_sydney) { check_md2("MD2/sydney.md2", 342); }
TEST(md2_faerie) { check_md2("MD2/faerie.md2", 366); }

/* Triangles face outwards: the signed volume of the closed-ish body is
 * positive with counter-clockwise (outward) winding. */
TEST(md2_winding) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_md2(assimp_model("MD2/sydney.md2"), &c, &e_));
    double vol = 0;
    for (int t = 0; t < c.mesh.ntri; t++) {
        const double *a = c.mesh.v + 3 * c.mesh.tri[3 * t], *b = c.mesh.v + 3 * c.mesh.tri[3 * t + 1],
                     *d = c.mesh.v + 3 * c.mesh.tri[3 * t + 2];
        vol += (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
                a[2] * (b[0] * d[1] - b[1] * d[0])) / 6;
    }
    CHECK(vol > 0);
    if (getenv("VERBOSE")) fprintf(stderr, "sydney frame 0 signed volume %.1f\n", vol);
    mimic_character_free(&c);
}

/* ------------------------------------------------------------------ OBJ */

/* Distinct positions among n float triples (what welding frame p gives). */
static const float *distinct_p_;
static int cmp_triple(const void *x, const void *y) {
    const float *a = distinct_p_ + 3 * *(const int *)x, *b = distinct_p_ + 3 * *(const int *)y;
    for (int k = 0; k < 3; k++)
        if (a[k] != b[k]) return a[k] < b[k] ? -1 : 1;
    return 0;
}
static int distinct_positions(const float *p, int n) {
    int *id = malloc(sizeof(int) * (size_t)n), d = 0;
    for (int i = 0; i < n; i++) id[i] = i;
    distinct_p_ = p;
    qsort(id, (size_t)n, sizeof *id, cmp_triple);
    for (int i = 0; i < n; i++) d += i == 0 || cmp_triple(&id[i - 1], &id[i]) != 0;
    free(id);
    return d;
}

TEST(obj_roundtrip_md2) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_md2(assimp_model("MD2/sydney.md2"), &c, &e_));
    CHECK(c.nanims > 0);
    if (!c.nanims) return;
    /* float positions (frame 5 of "stand") and the double mesh itself */
    const float *pos = c.anims[0].pos + 5 * 3 * (size_t)c.mesh.nv;
    CHECK_OK(mimic_write_obj(tmp_path("f.obj"), &c.mesh, pos, &e_));
    CHECK_OK(mimic_write_obj(tmp_path("d.obj"), &c.mesh, NULL, &e_));
    mimic_mesh a = {0}, b = {0};
    CHECK_OK(mimic_read_obj(tmp_path("f.obj"), &a, &e_));
    CHECK_OK(mimic_read_obj(tmp_path("d.obj"), &b, &e_));
    CHECK(a.nv == c.mesh.nv && b.nv == c.mesh.nv);
    if (a.nv == c.mesh.nv) {
        float *back = malloc(sizeof(float) * 3 * (size_t)a.nv);
        for (int i = 0; i < 3 * a.nv; i++) back[i] = (float)a.v[i];
        CHECK(memcmp(back, pos, sizeof(float) * 3 * (size_t)a.nv) == 0);
        free(back);
        CHECK(same_polys(&a, &c.mesh));
        /* Frame 5 welds its own coincident positions, not the bind mesh's. */
        CHECK(a.nwelded == distinct_positions(pos, a.nv));
    }
    if (b.nv == c.mesh.nv) {
        CHECK(memcmp(b.v, c.mesh.v, sizeof(double) * 3 * (size_t)b.nv) == 0);
        CHECK(same_polys(&b, &c.mesh));
        CHECK(b.nwelded == c.mesh.nwelded);
        CHECK(b.nsub == 1 && strcmp(b.sub[0].name, c.mesh.sub[0].name) == 0);
    }
    mimic_mesh_free(&a);
    mimic_mesh_free(&b);
    mimic_character_free(&c);
}

TEST(obj_features) {
    /* Two groups, quads, negative indices, every v/vt/vn form, a comment,
     * a line continuation and CRLF line ends. */
    const char *text =
        "# a unit square and a triangle\r\n"
        "mtllib none.mtl\r\n"
        "v 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\n"
        "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\n"
        "vn 0 0 1\r\n"
        "g square\r\n"
        "usemtl m\r\n"
        "f 1/1/1 2/2/1 \\\r\n 3/3/1 4//1\r\n"
        "o tri\r\n"
        "v 2 0 0.5\r\nv 3 0 0.5\r\nv 2.5 1 0.5\r\n"
        "f -3//1 -2/1 -1\r\n";
    write_text(tmp_path("feat.obj"), text);
    mimic_mesh m = {0};
    CHECK_OK(mimic_read_obj(tmp_path("feat.obj"), &m, &e_));
    CHECK(m.nv == 7 && m.npoly == 2 && m.ntri == 3);
    if (m.nv == 7 && m.npoly == 2) {
        CHECK(m.poly_start[1] == 4 && m.poly_start[2] == 7);
        static const int idx[7] = {0, 1, 2, 3, 4, 5, 6};
        CHECK(memcmp(m.poly_idx, idx, sizeof idx) == 0);
        static const int tri[9] = {0, 1, 2, 0, 2, 3, 4, 5, 6};
        CHECK(memcmp(m.tri, tri, sizeof tri) == 0);
        CHECK(m.v[3 * 6 + 0] == 2.5 && m.v[3 * 6 + 1] == 1 && m.v[3 * 6 + 2] == 0.5);
        CHECK(m.nsub == 2);
        if (m.nsub == 2) {
            CHECK(strcmp(m.sub[0].name, "square") == 0 && strcmp(m.sub[1].name, "tri") == 0);
            CHECK(m.sub[0].first_vertex == 0 && m.sub[0].vertex_count == 4);
            CHECK(m.sub[1].first_vertex == 4 && m.sub[1].vertex_count == 3);
            CHECK(m.sub[0].first_poly == 0 && m.sub[0].poly_count == 1);
            CHECK(m.sub[1].first_poly == 1 && m.sub[1].poly_count == 1);
        }
    }
    /* Written back, the groups survive as 'o' lines. */
    CHECK_OK(mimic_write_obj(tmp_path("feat2.obj"), &m, NULL, &e_));
    mimic_mesh b = {0};
    CHECK_OK(mimic_read_obj(tmp_path("feat2.obj"), &b, &e_));
    CHECK(b.nsub == 2 && b.nsub == m.nsub && same_polys(&b, &m));
    if (b.nsub == 2) CHECK(strcmp(b.sub[1].name, "tri") == 0 && b.sub[1].first_vertex == 4);
    mimic_mesh_free(&b);
    mimic_mesh_free(&m);
}

TEST(obj_interleaved_groups) {
    /* Group b references vertices on both sides of group a's: the ranges are
     * not contiguous, so one submesh "default" covers everything. */
    write_text(tmp_path("inter.obj"),
               "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 0\n"
               "g a\nf 2 3 4\ng b\nf 1 4 5\n");
    mimic_mesh m = {0};
    CHECK_OK(mimic_read_obj(tmp_path("inter.obj"), &m, &e_));
    CHECK(m.nsub == 1 && strcmp(m.sub[0].name, "default") == 0);
    CHECK(m.nsub == 1 && m.sub[0].vertex_count == 5 && m.sub[0].poly_count == 2);
    mimic_mesh_free(&m);
}

static void expect_obj_error(const char *text, const char *needle) {
    write_text(tmp_path("bad.obj"), text);
    mimic_mesh m = {0};
    mimic_error e = {{0}};
    mimic_result r = mimic_read_obj(tmp_path("bad.obj"), &m, &e);
    CHECK(r == MIMIC_ERR_INPUT);
    CHECK(e.msg[0] != 0);
    if (needle && !strstr(e.msg, needle)) {
        fprintf(stderr, "  message '%s' lacks '%s'\n", e.msg, needle);
        CHECK(0);
    }
    CHECK(m.nv == 0 && m.v == NULL);
}

TEST(obj_errors) {
    expect_obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 4\n", "line 5");
    expect_obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "line 4");
    expect_obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 0 2\n", "line 4");
    expect_obj_error("v 0 0 0\nv 1 0 0\nf 1 2\n", "at least 3");
    expect_obj_error("v 0 nan 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "finite");
    expect_obj_error("v 0 1e999 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "finite");
    expect_obj_error("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1");
    expect_obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/5 2 3\n", "texture");
    expect_obj_error("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "faces");
    expect_obj_error("", NULL);
}

/* The same model in three of assimp's files: OBJ (shared vertices), PLY
 * (one vertex per corner) and OFF differ in raw vertices but weld to the
 * same 2117 positions and 3732 polygons. */
TEST(wuson_three_formats) {
    mimic_mesh o = {0}, p = {0}, f = {0};
    CHECK_OK(mimic_read_obj(assimp_model("OBJ/WusonOBJ.obj"), &o, &e_));
    CHECK_OK(mimic_read_ply(assimp_model("PLY/Wuson.ply"), &p, &e_));
    CHECK_OK(mimic_read_off(assimp_model("OFF/Wuson.off"), &f, &e_));
    CHECK(o.nv == 2117 && p.nv == 11184 && f.nv == 3205);
    CHECK(o.nwelded == 2117 && p.nwelded == 2117 && f.nwelded == 2117);
    CHECK(o.npoly == 3732 && p.npoly == 3732 && f.npoly == 3732);
    mimic_mesh_free(&o);
    mimic_mesh_free(&p);
    mimic_mesh_free(&f);
    /* spider.obj: 19 'g' groups over disjoint vertex ranges, in order. */
    mimic_mesh s = {0};
    CHECK_OK(mimic_read_obj(assimp_model("OBJ/spider.obj"), &s, &e_));
    CHECK(s.nsub == 19);
    int polys = 0, next_v = 0, ordered = 1;
    for (int i = 0; i < s.nsub; i++) {
        ordered &= s.sub[i].first_poly == polys && s.sub[i].first_vertex >= next_v;
        polys += s.sub[i].poly_count;
        next_v = s.sub[i].first_vertex + s.sub[i].vertex_count;
    }
    CHECK(ordered && polys == s.npoly && next_v <= s.nv);
    mimic_mesh_free(&s);
}

/* ------------------------------------------------------------------ PLY */

/* A cube with irregular coordinates that are exact in float. */
static const float cube_v[8][3] = {
    {-0.5f, -0.25f, 0.125f}, {0.75f, -0.25f, 0.125f}, {0.75f, 1.5f, 0.125f}, {-0.5f, 1.5f, 0.125f},
    {-0.5f, -0.25f, 2.0625f}, {0.75f, -0.25f, 2.0625f}, {0.75f, 1.5f, 2.0625f}, {-0.5f, 1.5f, 3.1f}};
static const int cube_f[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                 {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

/* Positions compare exactly in float: %.9g text and float/double binary
 * all round-trip a float. */
static void check_cube(const mimic_mesh *m) {
    CHECK(m->nv == 8 && m->npoly == 6 && m->ntri == 12);
    if (m->nv != 8 || m->npoly != 6) return;
    for (int i = 0; i < 8; i++)
        for (int c = 0; c < 3; c++) CHECK((float)m->v[3 * i + c] == cube_v[i][c]);
    for (int f = 0; f < 6; f++) {
        CHECK(m->poly_start[f] == 4 * f);
        CHECK(memcmp(m->poly_idx + 4 * f, cube_f[f], sizeof cube_f[f]) == 0);
    }
    CHECK(m->nwelded == 8);
}

static void put(unsigned char **p, const void *x, size_t n, int big) {
    for (size_t i = 0; i < n; i++) (*p)[i] = ((const unsigned char *)x)[big ? n - 1 - i : i];
    *p += n;
}

static void write_ply_binary(const char *path, int big) {
    char hdr[1024];
    /* LE: float coords, an extra uchar property and a skipped element with a
     * list; BE: double coords after a short, int count + uint indices. */
    snprintf(hdr, sizeof hdr,
             "ply\nformat %s 1.0\ncomment made by test_io_formats\n"
             "element vertex 8\n%s"
             "element face 6\n%s"
             "element edge 2\nproperty list uchar int vertex_indices\nproperty float w\n"
             "end_header\n",
             big ? "binary_big_endian" : "binary_little_endian",
             big ? "property short id\nproperty double x\nproperty double y\nproperty double z\n"
                 : "property float x\nproperty float y\nproperty float z\nproperty uchar red\n",
             big ? "property int flags\nproperty list int uint vertex_index\n"
                 : "property list uchar int vertex_indices\n");
    unsigned char data[2048], *p = data;
    int be = big;
    for (int i = 0; i < 8; i++) {
        if (big) {
            int16_t id = (int16_t)(i - 3);
            put(&p, &id, 2, be);
            for (int c = 0; c < 3; c++) { double d = cube_v[i][c]; put(&p, &d, 8, be); }
        } else {
            for (int c = 0; c < 3; c++) put(&p, &cube_v[i][c], 4, be);
            unsigned char red = (unsigned char)(30 * i);
            put(&p, &red, 1, be);
        }
    }
    for (int f = 0; f < 6; f++) {
        if (big) {
            int32_t flags = -f, n = 4;
            put(&p, &flags, 4, be);
            put(&p, &n, 4, be);
            for (int k = 0; k < 4; k++) { uint32_t x = (uint32_t)cube_f[f][k]; put(&p, &x, 4, be); }
        } else {
            unsigned char n = 4;
            put(&p, &n, 1, be);
            for (int k = 0; k < 4; k++) put(&p, &cube_f[f][k], 4, be);
        }
    }
    for (int e = 0; e < 2; e++) {
        unsigned char n = 2;
        int32_t a = e, b = e + 1;
        float w = 0.5f;
        put(&p, &n, 1, be);
        put(&p, &a, 4, be);
        put(&p, &b, 4, be);
        put(&p, &w, 4, be);
    }
    FILE *f = fopen(path, "wb");
    fputs(hdr, f);
    fwrite(data, 1, (size_t)(p - data), f);
    fclose(f);
}

static void write_ply_ascii(const char *path) {
    FILE *f = fopen(path, "wb");
    fprintf(f, "ply\r\nformat ascii 1.0\r\nobj_info test\r\nelement vertex 8\r\n"
               "property float x\r\nproperty float y\r\nproperty float z\r\nproperty float nx\r\n"
               "element face 6\r\nproperty list uchar int vertex_indices\r\nend_header\r\n");
    for (int i = 0; i < 8; i++)
        fprintf(f, "%.9g %.9g %.9g 0\r\n", cube_v[i][0], cube_v[i][1], cube_v[i][2]);
    for (int k = 0; k < 6; k++)
        fprintf(f, "4 %d %d %d %d\r\n", cube_f[k][0], cube_f[k][1], cube_f[k][2], cube_f[k][3]);
    fclose(f);
}

TEST(ply_three_encodings) {
    write_ply_ascii(tmp_path("cube_a.ply"));
    write_ply_binary(tmp_path("cube_le.ply"), 0);
    write_ply_binary(tmp_path("cube_be.ply"), 1);
    const char *names[3] = {"cube_a.ply", "cube_le.ply", "cube_be.ply"};
    for (int i = 0; i < 3; i++) {
        mimic_mesh m = {0};
        CHECK_OK(mimic_read_ply(tmp_path(names[i]), &m, &e_));
        check_cube(&m);
        mimic_mesh_free(&m);
    }
}

TEST(ply_errors) {
    /* Header promises more vertices than the data holds: refused before
     * allocating. */
    write_text(tmp_path("big.ply"),
               "ply\nformat binary_little_endian 1.0\nelement vertex 60000000\n"
               "property float x\nproperty float y\nproperty float z\n"
               "element face 1\nproperty list uchar int vertex_indices\nend_header\n");
    mimic_mesh m = {0};
    mimic_error e = {{0}};
    CHECK(mimic_read_ply(tmp_path("big.ply"), &m, &e) == MIMIC_ERR_INPUT);
    CHECK(strstr(e.msg, "file size") != NULL);
    write_text(tmp_path("idx.ply"),
               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
               "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
    CHECK(mimic_read_ply(tmp_path("idx.ply"), &m, &e) == MIMIC_ERR_INPUT);
    CHECK(strstr(e.msg, "out of range") != NULL);
    write_text(tmp_path("nan.ply"),
               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
               "end_header\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n");
    CHECK(mimic_read_ply(tmp_path("nan.ply"), &m, &e) == MIMIC_ERR_INPUT);
    CHECK(strstr(e.msg, "finite") != NULL);
    CHECK(m.v == NULL);
}

/* ------------------------------------------------------------------ OFF */

TEST(off_variants) {
    FILE *f = fopen(tmp_path("cube.off"), "wb");
    fprintf(f, "OFF\n# cube\n\n8 6 12\n");
    for (int i = 0; i < 8; i++) fprintf(f, "%.9g %.9g %.9g # v%d\n", cube_v[i][0], cube_v[i][1], cube_v[i][2], i);
    for (int k = 0; k < 6; k++)
        fprintf(f, "4 %d %d %d %d\n", cube_f[k][0], cube_f[k][1], cube_f[k][2], cube_f[k][3]);
    fclose(f);
    /* COFF: per-vertex colours and per-face colours, counts on the header line. */
    f = fopen(tmp_path("cube_c.off"), "wb");
    fprintf(f, "COFF 8 6 0\r\n");
    for (int i = 0; i < 8; i++)
        fprintf(f, "%.9g %.9g %.9g 255 0 0 255\r\n", cube_v[i][0], cube_v[i][1], cube_v[i][2]);
    for (int k = 0; k < 6; k++)
        fprintf(f, "4 %d %d %d %d 0.5 0.5 0.5\r\n", cube_f[k][0], cube_f[k][1], cube_f[k][2], cube_f[k][3]);
    fclose(f);
    const char *names[2] = {"cube.off", "cube_c.off"};
    for (int i = 0; i < 2; i++) {
        mimic_mesh m = {0};
        CHECK_OK(mimic_read_off(tmp_path(names[i]), &m, &e_));
        check_cube(&m);
        mimic_mesh_free(&m);
    }
    /* assimp's regression file: a face count of 353535235358. */
    mimic_mesh m = {0};
    mimic_error e = {{0}};
    CHECK(mimic_read_off(assimp_model("invalid/OutOfMemory.off"), &m, &e) == MIMIC_ERR_INPUT);
    CHECK(e.msg[0] != 0);
    /* assimp's real cube reads. */
    CHECK_OK(mimic_read_off(assimp_model("OFF/Cube.off"), &m, &e_));
    CHECK(m.nv == 8 && m.npoly == 6);
    mimic_mesh_free(&m);
}

/* ------------------------------------------------------------------ caches */

TEST(pc2_mdd_roundtrip) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_md2(assimp_model("MD2/sydney.md2"), &c, &e_));
    if (!c.nanims) return;
    const mimic_anim *a = &c.anims[0];
    size_t bytes = sizeof(float) * 3 * (size_t)a->nv * (size_t)a->frames;
    CHECK_OK(mimic_write_pc2(tmp_path("s.pc2"), a, &e_));
    CHECK_OK(mimic_write_mdd(tmp_path("s.mdd"), a, &e_));
    mimic_anim p = {0}, q = {0};
    CHECK_OK(mimic_read_pc2(tmp_path("s.pc2"), &p, &e_));
    CHECK_OK(mimic_read_mdd(tmp_path("s.mdd"), &q, &e_));
    CHECK(p.frames == a->frames && p.nv == a->nv && fabs(p.fps - 10) < 1e-5);
    CHECK(q.frames == a->frames && q.nv == a->nv && q.fps == 10);
    if (p.pos && p.frames == a->frames && p.nv == a->nv) CHECK(memcmp(p.pos, a->pos, bytes) == 0);
    if (q.pos && q.frames == a->frames && q.nv == a->nv) CHECK(memcmp(q.pos, a->pos, bytes) == 0);
    /* 32-byte PC2 header, 8-byte MDD header + one float time per frame. */
    struct stat st;
    CHECK(stat(tmp_path("s.pc2"), &st) == 0 && (size_t)st.st_size == 32 + bytes);
    CHECK(stat(tmp_path("s.mdd"), &st) == 0 && (size_t)st.st_size == 8 + 4 * (size_t)a->frames + bytes);
    mimic_anim_free(&p);
    mimic_anim_free(&q);
    /* PC2: 24 fps survives; no rate (or a rate in frames per sample) reads as 0. */
    mimic_anim b = c.anims[1];
    b.fps = 24;
    CHECK_OK(mimic_write_pc2(tmp_path("b.pc2"), &b, &e_));
    CHECK_OK(mimic_read_pc2(tmp_path("b.pc2"), &p, &e_));
    CHECK(fabs(p.fps - 24) < 1e-5);
    mimic_anim_free(&p);
    b.fps = 0;
    CHECK_OK(mimic_write_pc2(tmp_path("b.pc2"), &b, &e_));
    CHECK_OK(mimic_read_pc2(tmp_path("b.pc2"), &p, &e_));
    CHECK(p.fps == 0);
    mimic_anim_free(&p);
    /* MDD: fps 0 is written as 30; 24 fps survives. */
    CHECK_OK(mimic_write_mdd(tmp_path("b.mdd"), &b, &e_));
    CHECK_OK(mimic_read_mdd(tmp_path("b.mdd"), &q, &e_));
    CHECK(q.fps == 30);
    mimic_anim_free(&q);
    b.fps = 24;
    CHECK_OK(mimic_write_mdd(tmp_path("b.mdd"), &b, &e_));
    CHECK_OK(mimic_read_mdd(tmp_path("b.mdd"), &q, &e_));
    CHECK(q.fps == 24);
    mimic_anim_free(&q);
    mimic_character_free(&c);
}

TEST(cache_errors) {
    /* A PC2 header claiming 2^20 points × 2^20 samples in a 44-byte file. */
    unsigned char h[44] = "POINTCACHE2";
    h[12] = 1;
    h[18] = 0x10;
    h[30] = 0x10;
    write_bytes(tmp_path("huge.pc2"), h, sizeof h);
    mimic_anim a = {0};
    mimic_error e = {{0}};
    CHECK(mimic_read_pc2(tmp_path("huge.pc2"), &a, &e) == MIMIC_ERR_INPUT && e.msg[0]);
    /* An MDD frame holding a NaN. */
    unsigned char m[8 + 4 + 12] = {0, 0, 0, 1, 0, 0, 0, 1};
    m[12] = 0x7f; m[13] = 0xc0;   /* quiet NaN, big-endian */
    write_bytes(tmp_path("nan.mdd"), m, sizeof m);
    e.msg[0] = 0;
    CHECK(mimic_read_mdd(tmp_path("nan.mdd"), &a, &e) == MIMIC_ERR_INPUT && strstr(e.msg, "finite"));
    CHECK(a.pos == NULL);
}

/* ------------------------------------------------------------------ OBJ folders */

TEST(obj_dir_roundtrip) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_md2(assimp_model("MD2/sydney.md2"), &c, &e_));
    int r = find_anim(&c, "run");
    CHECK(r >= 0);
    if (r < 0) { mimic_character_free(&c); return; }
    const mimic_anim *a = &c.anims[r];
    const char *dir = tmp_path("seq/run");   /* parent does not exist yet */
    CHECK_OK(mimic_write_obj_dir(dir, &c.mesh, a, &e_));
    mimic_character b = {0};
    CHECK_OK(mimic_read_obj_dir(dir, &b, &e_));
    CHECK(b.nanims == 1 && b.mesh.nv == c.mesh.nv);
    if (b.nanims == 1 && b.mesh.nv == c.mesh.nv) {
        CHECK(b.anims[0].frames == a->frames && a->frames == 6);
        CHECK(strcmp(b.anims[0].name, "run") == 0 && b.anims[0].fps == 30);
        CHECK(memcmp(b.anims[0].pos, a->pos, sizeof(float) * 3 * (size_t)a->nv * (size_t)a->frames) == 0);
        CHECK(same_polys(&b.mesh, &c.mesh));
    }
    mimic_character_free(&b);
    /* A shorter animation into the same folder replaces the old frames. */
    mimic_anim two = *a;
    two.frames = 2;
    CHECK_OK(mimic_write_obj_dir(dir, &c.mesh, &two, &e_));
    CHECK(dir_entries(dir) == 2);
    /* Natural order: f2 before f10, and a frame with another vertex count is
     * refused by name. */
    const char *nd = tmp_path("natural");
    mkdir(nd, 0777);
    char p[600];
    const char *tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    const char *tri2 = "v 0 0 2\nv 1 0 2\nv 0 1 2\nf 1 2 3\n";
    snprintf(p, sizeof p, "%s/f10.obj", nd); write_text(p, tri2);
    snprintf(p, sizeof p, "%s/f2.obj", nd); write_text(p, tri);
    snprintf(p, sizeof p, "%s/notes.txt", nd); write_text(p, "not a frame");
    CHECK_OK(mimic_read_obj_dir(nd, &b, &e_));
    CHECK(b.nanims == 1 && b.anims[0].frames == 2 && b.anims[0].pos[2] == 0 && b.anims[0].pos[11] == 2);
    mimic_character_free(&b);
    snprintf(p, sizeof p, "%s/f11.obj", nd); write_text(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\n");
    mimic_error e = {{0}};
    CHECK(mimic_read_obj_dir(nd, &b, &e) == MIMIC_ERR_INPUT && strstr(e.msg, "f11.obj"));
    CHECK(b.nanims == 0);
    mimic_character_free(&c);
}

/* ------------------------------------------------------------------ atomic writes */

TEST(atomic_writes) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_md2(assimp_model("MD2/sydney.md2"), &c, &e_));
    if (!c.nanims) return;
    mimic_error e = {{0}};
    const char *nowhere = tmp_path("no/such/dir/x.obj");
    CHECK(mimic_write_obj(nowhere, &c.mesh, NULL, &e) != MIMIC_OK && e.msg[0]);
    CHECK(!file_exists(nowhere) && !file_exists(tmp_path("no")));
    CHECK(mimic_write_pc2(tmp_path("no/x.pc2"), &c.anims[0], &e) != MIMIC_OK);
    CHECK(mimic_write_mdd(tmp_path("no/x.mdd"), &c.anims[0], &e) != MIMIC_OK);
    CHECK(!file_exists(tmp_path("no")));
    /* A failed write over an existing file leaves it untouched, no temporary. */
    const char *dir = tmp_path("atomic");
    mkdir(dir, 0777);
    char path[600];
    snprintf(path, sizeof path, "%s/keep.obj", dir);
    CHECK_OK(mimic_write_obj(path, &c.mesh, NULL, &e_));
    struct stat before, after;
    stat(path, &before);
    float *bad = malloc(sizeof(float) * 3 * (size_t)c.mesh.nv);
    memcpy(bad, c.anims[0].pos, sizeof(float) * 3 * (size_t)c.mesh.nv);
    bad[100] = NAN;
    CHECK(mimic_write_obj(path, &c.mesh, bad, &e) != MIMIC_OK && e.msg[0]);
    CHECK(stat(path, &after) == 0 && after.st_size == before.st_size);
    CHECK(dir_entries(dir) == 1);
    /* A folder write whose 4th frame fails removes the frames before it. */
    mimic_anim a = c.anims[0];
    a.pos = malloc(sizeof(float) * 3 * (size_t)a.nv * 5);
    memcpy(a.pos, c.anims[0].pos, sizeof(float) * 3 * (size_t)a.nv * 5);
    a.frames = 5;
    a.pos[3 * 3 * (size_t)a.nv + 7] = INFINITY;
    const char *fd = tmp_path("failed_frames");
    e.msg[0] = 0;
    CHECK(mimic_write_obj_dir(fd, &c.mesh, &a, &e) != MIMIC_OK && strstr(e.msg, "frame 3"));
    CHECK(dir_entries(fd) == -1);   /* created by the call, removed again */
    free(a.pos);
    free(bad);
    mimic_character_free(&c);
}

int main(void) {
    RUN(md2_sydney);
    RUN(md2_faerie);
    RUN(md2_winding);
    RUN(obj_roundtrip_md2);
    RUN(obj_features);
    RUN(obj_interleaved_groups);
    RUN(obj_errors);
    RUN(wuson_three_formats);
    RUN(ply_three_encodings);
    RUN(ply_errors);
    RUN(off_variants);
    RUN(pc2_mdd_roundtrip);
    RUN(cache_errors);
    RUN(obj_dir_roundtrip);
    RUN(atomic_writes);
    DONE("test_io_formats");
}
