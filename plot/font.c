/* font.c — text through FreeType, DejaVu Sans found by fontconfig. */
#include "plot_internal.h"

#include <fontconfig/fontconfig.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Asks fontconfig for DejaVu Sans; any sans-serif it substitutes will do,
 * but a system without any font file is an error. */
static int find_font_file(char *path, size_t size, core_error *err)
{
    FcConfig *config = FcInitLoadConfigAndFonts();
    if (!config)
        return core_error_set(err, CORE_EXIT_FAILURE, "plot: fontconfig did not initialise");
    FcPattern *pattern = FcNameParse((const FcChar8 *)"DejaVu Sans:style=Book");
    int rc = -1;
    if (pattern) {
        FcConfigSubstitute(config, pattern, FcMatchPattern);
        FcDefaultSubstitute(pattern);
        FcResult result;
        FcPattern *match = FcFontMatch(config, pattern, &result);
        FcChar8 *file = NULL;
        if (match && FcPatternGetString(match, FC_FILE, 0, &file) == FcResultMatch) {
            snprintf(path, size, "%s", (const char *)file);
            rc = 0;
        }
        if (match)
            FcPatternDestroy(match);
        FcPatternDestroy(pattern);
    }
    FcConfigDestroy(config);
    if (rc)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "plot: fontconfig found no font for 'DejaVu Sans' "
                              "(install fonts-dejavu-core)");
    return 0;
}

int font_open(font *f, core_error *err)
{
    memset(f, 0, sizeof *f);
    char path[4096];
    if (find_font_file(path, sizeof path, err))
        return -1;
    if (FT_Init_FreeType(&f->lib))
        return core_error_set(err, CORE_EXIT_FAILURE, "plot: FreeType did not initialise");
    if (FT_New_Face(f->lib, path, 0, &f->face)) {
        FT_Done_FreeType(f->lib);
        f->lib = NULL;
        return core_error_set(err, CORE_EXIT_FAILURE, "plot: FreeType cannot open font %s", path);
    }
    font_size(f, 10);
    return 0;
}

void font_close(font *f)
{
    if (f->face)
        FT_Done_Face(f->face);
    if (f->lib)
        FT_Done_FreeType(f->lib);
    memset(f, 0, sizeof *f);
}

void font_size(font *f, double size_pt)
{
    f->size_pt = size_pt;
    FT_Set_Char_Size(f->face, 0, (FT_F26Dot6)lround(size_pt * 64), (FT_UInt)PLOT_DPI,
                     (FT_UInt)PLOT_DPI);
}

double font_ascent(const font *f)
{
    return f->face->size->metrics.ascender / 64.0;
}

double font_descent(const font *f)
{
    return -f->face->size->metrics.descender / 64.0;
}

/* Next code point of UTF-8 `*s` (U+FFFD on a bad byte); advances *s. */
static unsigned long next_code_point(const char **s)
{
    const unsigned char *p = (const unsigned char *)*s;
    unsigned long c = p[0];
    int extra = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    if (extra < 0) {
        *s += 1;
        return 0xFFFD;
    }
    c &= extra == 0 ? 0x7F : extra == 1 ? 0x1F : extra == 2 ? 0x0F : 0x07;
    for (int i = 1; i <= extra; i++) {
        if ((p[i] & 0xC0) != 0x80) {
            *s += i;
            return 0xFFFD;
        }
        c = (c << 6) | (p[i] & 0x3F);
    }
    *s += extra + 1;
    return c;
}

/* Walks `text`, calling `glyph` (may be NULL) for each rendered glyph with
 * its pen position; returns the advance width, px. */
typedef void (*glyph_fn)(void *user, const FT_GlyphSlot slot, double pen_x);

static double layout(font *f, const char *text, glyph_fn glyph, void *user)
{
    FT_Face face = f->face;
    double pen = 0;
    FT_UInt prev = 0;
    int kerning = FT_HAS_KERNING(face);
    for (const char *s = text; *s;) {
        FT_UInt index = FT_Get_Char_Index(face, next_code_point(&s));
        if (kerning && prev && index) {
            FT_Vector k;
            if (!FT_Get_Kerning(face, prev, index, FT_KERNING_DEFAULT, &k))
                pen += k.x / 64.0;
        }
        if (FT_Load_Glyph(face, index, glyph ? FT_LOAD_RENDER | FT_LOAD_TARGET_LIGHT
                                             : FT_LOAD_TARGET_LIGHT))
            continue;
        if (glyph)
            glyph(user, face->glyph, pen);
        pen += face->glyph->advance.x / 64.0;
        prev = index;
    }
    return pen;
}

double font_width(font *f, const char *text)
{
    return layout(f, text, NULL, NULL);
}

/* An 8-bit coverage image that glyphs are accumulated into. */
typedef struct coverage {
    int w, h;
    int origin_x, baseline; /* pen origin inside the image */
    unsigned char *a;
} coverage;

static void add_glyph(void *user, const FT_GlyphSlot slot, double pen_x)
{
    coverage *cv = user;
    const FT_Bitmap *bm = &slot->bitmap;
    int x0 = cv->origin_x + (int)lround(pen_x) + slot->bitmap_left;
    int y0 = cv->baseline - slot->bitmap_top;
    for (unsigned r = 0; r < bm->rows; r++) {
        int y = y0 + (int)r;
        if (y < 0 || y >= cv->h)
            continue;
        for (unsigned col = 0; col < bm->width; col++) {
            int x = x0 + (int)col;
            if (x < 0 || x >= cv->w)
                continue;
            unsigned v = cv->a[(size_t)y * cv->w + x] + bm->buffer[r * bm->pitch + col];
            cv->a[(size_t)y * cv->w + x] = (unsigned char)(v > 255 ? 255 : v);
        }
    }
}

static void blend(unsigned char *rgb, int width, int height, int x, int y, plot_rgb c,
                  unsigned a)
{
    if (x < 0 || y < 0 || x >= width || y >= height || a == 0)
        return;
    unsigned char *p = rgb + ((size_t)y * width + x) * 3;
    p[0] = (unsigned char)((p[0] * (255 - a) + c.r * a + 127) / 255);
    p[1] = (unsigned char)((p[1] * (255 - a) + c.g * a + 127) / 255);
    p[2] = (unsigned char)((p[2] * (255 - a) + c.b * a + 127) / 255);
}

void font_draw(font *f, unsigned char *rgb, int width, int height, const char *text, double x,
               double y, plot_rgb color, int rotate90)
{
    double adv = font_width(f, text);
    int pad = (int)ceil(f->size_pt); /* room for overhangs (italic-free, but bearings) */
    coverage cv;
    cv.w = (int)ceil(adv) + 2 * pad;
    cv.h = (int)ceil(font_ascent(f) + font_descent(f)) + 2 * pad;
    cv.origin_x = pad;
    cv.baseline = pad + (int)ceil(font_ascent(f));
    cv.a = calloc((size_t)cv.w * cv.h, 1);
    if (!cv.a)
        return;
    layout(f, text, add_glyph, &cv);
    int ox = (int)lround(x), oy = (int)lround(y);
    for (int r = 0; r < cv.h; r++) {
        for (int col = 0; col < cv.w; col++) {
            unsigned a = cv.a[(size_t)r * cv.w + col];
            int u = col - cv.origin_x, v = r - cv.baseline; /* relative to the pen origin */
            if (rotate90) /* text direction (1,0) -> (0,-1), down (0,1) -> (1,0) */
                blend(rgb, width, height, ox + v, oy - u, color, a);
            else
                blend(rgb, width, height, ox + u, oy + v, color, a);
        }
    }
    free(cv.a);
}
