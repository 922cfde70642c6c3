/* The uniform grid's lookups (geometry/grid.h). */
#include <stdlib.h>
#include "check.h"
#include "geometry/grid.h"

/* 2000 points in a box 10 cells wide: every cell's column (the cell and the
 * ones below and above it) holds exactly the entries of the three single
 * cells, in their order, also at the grid's edges and one cell outside. */
TEST(column_is_three_cells)
{
    enum { N = 2000 };
    double *p = malloc(3 * N * sizeof(double));
    unsigned s = 12345;
    for (int i = 0; i < 3 * N; i++) {
        s = s * 1103515245u + 12345u;
        p[i] = (double)(s >> 8) / (1u << 24);
    }
    mimic_grid g = {0};
    mimic_error e = {{0}};
    CHECK_OK(mimic_grid_build(&g, p, NULL, NULL, N, 0.1, &e));
    int cells = 0, entries = 0;
    for (int x = -1; x <= 10; x++)
        for (int y = -1; y <= 10; y++)
            for (int z = 0; z <= 9; z++) {
                int64_t c[3] = {x, y, z};
                int first, end, k = 0;
                mimic_grid_find_column(&g, c, &first, &end);
                int ok = 1;
                for (int dz = -1; dz <= 1; dz++) {
                    int64_t q[3] = {x, y, z + dz}, f, t;
                    int f1, e1;
                    mimic_grid_find(&g, q, &f1, &e1);
                    for (f = f1, t = e1; f < t; f++, k++)
                        ok &= first + k < end && g.item[first + k] == g.item[f];
                }
                ok &= first + k == end;
                CHECK(ok);
                cells++;
                entries += end - first;
            }
    /* Every point counted once per column it lies in: 3 for an inner z. */
    CHECK(cells == 12 * 12 * 10);
    CHECK(entries > 2 * N && entries <= 3 * N);
    mimic_grid_free(&g);
    free(p);
}

/* Moved points re-sorted from the last order (mimic_grid_move) give what a
 * fresh build gives: the same corner, keys and items, ties by number; also
 * when every point moves and the corner with them. */
TEST(move_equals_build)
{
    enum { N = 500 };
    double *p = malloc(3 * N * sizeof *p);
    int *idx = malloc(N * sizeof *idx);
    unsigned s = 777;
    for (int i = 0; i < 3 * N; i++) {
        s = s * 1103515245u + 12345u;
        p[i] = (double)(s >> 8) / (1u << 24);
    }
    for (int i = 0; i < N; i++) idx[i] = (i * 7) % N;   /* a permutation: 7 and 500 are coprime */
    mimic_grid g = {0}, h = {0};
    mimic_error e = {{0}};
    CHECK_OK(mimic_grid_build(&g, p, NULL, idx, N, 0.1, &e));
    for (int round = 0; round < 3; round++) {
        for (int i = 0; i < 3 * N; i++) {
            s = s * 1103515245u + 12345u;
            p[i] += (round == 2 ? 0.5 : 0.05) * ((double)(s >> 8) / (1u << 24) - 0.3);
        }
        if (round == 1) p[0] = p[3];   /* two points in one cell at least */
        mimic_grid_move(&g, p, NULL, idx);
        CHECK_OK(mimic_grid_build(&h, p, NULL, idx, N, 0.1, &e));
        int same = g.n == h.n;
        for (int k = 0; k < 3; k++) same &= g.lo[k] == h.lo[k];
        for (int i = 0; i < N && same; i++) same = g.key[i] == h.key[i] && g.item[i] == h.item[i];
        CHECK(same);
    }
    mimic_grid_free(&g);
    mimic_grid_free(&h);
    free(p);
    free(idx);
}

int main(void)
{
    RUN(column_is_three_cells);
    RUN(move_equals_build);
    DONE("test_grid");
}
