/* png.c — PNG files through libpng, written atomically (core_atomic_*). */
#include "plot.h"

#include <png.h>
#include <setjmp.h>
#include <stdlib.h>

/* libpng reports through the caller's core_error, not on stderr. */
static void quiet_error(png_structp png, png_const_charp msg)
{
    (void)msg;
    png_longjmp(png, 1);
}

static void quiet_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

/* The longjmp target must not share a frame with locals that change after
 * setjmp, so each libpng call sequence lives in its own small function. */
static int write_rows(FILE *fp, const unsigned char *rgb, int w, int h)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, quiet_error, quiet_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        return -1;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return -1;
    }
    png_init_io(png, fp);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, 6);
    png_write_info(png, info);
    for (int r = 0; r < h; r++)
        png_write_row(png, (png_const_bytep)(rgb + (size_t)r * w * 3));
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return 0;
}

int plot_png_write_rgb(const char *path, const unsigned char *rgb, int width_px, int height_px,
                       core_error *err)
{
    if (!rgb || width_px <= 0 || height_px <= 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: no image to write", path);
    core_atomic_file f;
    if (core_atomic_open(&f, path, "wb", err))
        return -1;
    if (write_rows(f.fp, rgb, width_px, height_px)) {
        core_atomic_abort(&f);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: libpng failed to write the image",
                              path);
    }
    return core_atomic_commit(&f, err);
}

/* Buffers live in `b` (memory the longjmp does not roll back) so that a
 * libpng error in the middle of reading frees them. */
typedef struct read_buffers {
    unsigned char *rgb;
    png_bytep *rows;
} read_buffers;

static int read_rows(FILE *fp, read_buffers *b, int *w, int *h)
{
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, quiet_error, quiet_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!info) {
        png_destroy_read_struct(&png, NULL, NULL);
        return -1;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, NULL);
        return -1;
    }
    png_init_io(png, fp);
    png_read_info(png, info);
    png_set_expand(png);
    png_set_strip_16(png);
    png_set_strip_alpha(png);
    png_set_gray_to_rgb(png);
    png_read_update_info(png, info);
    png_uint_32 width = png_get_image_width(png, info), height = png_get_image_height(png, info);
    if (png_get_rowbytes(png, info) != (size_t)width * 3 || width > 65536 || height > 65536)
        png_error(png, "unexpected layout");
    b->rgb = malloc((size_t)width * height * 3);
    b->rows = malloc(height * sizeof *b->rows);
    if (!b->rgb || !b->rows)
        png_error(png, "out of memory");
    for (png_uint_32 r = 0; r < height; r++)
        b->rows[r] = b->rgb + (size_t)r * width * 3;
    png_read_image(png, b->rows);
    png_read_end(png, NULL);
    png_destroy_read_struct(&png, &info, NULL);
    *w = (int)width;
    *h = (int)height;
    return 0;
}

int plot_png_read_rgb_stream(FILE *fp, const char *path, unsigned char **rgb, int *width_px,
                             int *height_px, core_error *err)
{
    read_buffers b = {NULL, NULL};
    int rc = read_rows(fp, &b, width_px, height_px);
    free(b.rows);
    if (rc)
        free(b.rgb);
    else
        *rgb = b.rgb;
    if (rc)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: not a readable PNG", path);
    return 0;
}

int plot_png_read_rgb(const char *path, unsigned char **rgb, int *width_px, int *height_px,
                      core_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot open PNG", path);
    int rc = plot_png_read_rgb_stream(fp, path, rgb, width_px, height_px, err);
    fclose(fp);
    return rc;
}
