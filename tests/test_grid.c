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

int main(void)
{
    RUN(column_is_three_cells);
    DONE("test_grid");
}
