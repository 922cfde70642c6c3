#include "render/png_write.h"
#include <png.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

mimic_result mimic_png_write(const char *path, int w, int h, const unsigned char *rgb,
                             mimic_error *err) {
    if (w <= 0 || h <= 0 || w > 32768 || h > 32768 || !rgb)
        return mimic_fail(err, MIMIC_ERR_USAGE, "PNG of %d×%d pixels refused", w, h);
    mimic_atomic out;
    mimic_result r = mimic_atomic_begin(&out, path, err);
    if (r) return r;
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    im.width = (png_uint_32)w;
    im.height = (png_uint_32)h;
    im.format = PNG_FORMAT_RGB;
    if (!png_image_write_to_stdio(&im, out.f, 0, rgb, w * 3, NULL)) {
        mimic_fail(err, MIMIC_ERR_INTERNAL, "cannot write PNG: %s", im.message);
        png_image_free(&im);
        mimic_atomic_cancel(&out);
        return MIMIC_ERR_INTERNAL;
    }
    png_image_free(&im);
    return mimic_atomic_end(&out, 0, err);
}

mimic_result mimic_png_read(const char *path, int *w, int *h, unsigned char **rgb,
                            mimic_error *err) {
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    *rgb = NULL;
    if (!png_image_begin_read_from_file(&im, path))
        return mimic_fail(err, MIMIC_ERR_INPUT, "cannot read PNG: %s", im.message);
    im.format = PNG_FORMAT_RGB;
    if (im.width == 0 || im.height == 0 || im.width > 32768 || im.height > 32768) {
        png_image_free(&im);
        return mimic_fail(err, MIMIC_ERR_INPUT, "PNG of %u×%u pixels refused",
                          (unsigned)im.width, (unsigned)im.height);
    }
    unsigned char *buf = mimic_calloc((size_t)im.width * im.height, 3);
    if (!buf) { png_image_free(&im); return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); }
    if (!png_image_finish_read(&im, NULL, buf, (png_int_32)im.width * 3, NULL)) {
        free(buf);
        mimic_result r = mimic_fail(err, MIMIC_ERR_INPUT, "cannot decode PNG: %s", im.message);
        png_image_free(&im);
        return r;
    }
    *w = (int)im.width;
    *h = (int)im.height;
    *rgb = buf;
    return MIMIC_OK;
}
