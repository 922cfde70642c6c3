/* What `mimic view` writes besides its templates: the page's data and
 * three.js as one classic script (viewer.c). */
#ifndef MIMIC_RENDER_VIEWER_H
#define MIMIC_RENDER_VIEWER_H
#include "render/raster.h"

/* data.js: "window.MIMIC_DATA = {…};" with the scene's actors (roles[a]
 * "source" or "target", names[a] shown on the page), their triangles,
 * welds, every frame's positions (little-endian float32, base64), both
 * cameras as mimic_camera_fit frames them for sc's panel size, the colours
 * of their modes (parts always), fps, the colour mode (mimic_color_mode)
 * and the scale bar's label. *out: malloc'd, *n bytes. A camera that
 * cannot be fitted: MIMIC_ERR_INPUT with *bad_actor its actor (else -1). */
mimic_result mimic_viewer_data(const mimic_scene *sc, const char *const *roles, const char *const *names,
                               double fps, int mode, const char *scale_label, char **out, size_t *n,
                               int *bad_actor, mimic_error *err);

/* three.js's build/three.core.js (src[0]) and build/three.module.js
 * (src[1], which imports the first) joined into one classic script that
 * sets window.THREE: its only module syntax is whole-line
 *   import { a, b } from './three.core.js';  ->  const { a, b } = THREE;
 *   export { a, b } from './three.core.js';  ->  (dropped)
 *   export { a, b };                         ->  Object.assign(THREE, { a, b });
 * with plain names; any other import/export line is refused
 * (MIMIC_ERR_INPUT, *which the source, *line its line), so a three.js of
 * another layout fails here, not in the browser. *out: malloc'd, *n bytes. */
mimic_result mimic_viewer_join_three(const char *const src[2], const size_t len[2], char **out,
                                    size_t *n, int *which, int *line, mimic_error *err);
#endif
