/* Disjoint sets (see union_find.h). */
#include "geometry/union_find.h"

void mimic_uf_init(int *parent, int n)
{
    for (int i = 0; i < n; i++) parent[i] = i;
}

int mimic_uf_find(int *parent, int x)
{
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
}
