/* Training data: waveform groups, the grouped split, and the dataset of every
 * usable frame of the training recordings. */
#include "model_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* ---------------------------------------------------------- waveforms */

static int contains_ci(const char *text, const char *word)
{
    size_t n = strlen(word);
    for (const char *p = text; *p; p++)
        if (!strncasecmp(p, word, n))
            return 1;
    return 0;
}

void sensing_waveform_label(const char *name, char *label, size_t size)
{
    const char *l = contains_ci(name, "step")   ? "step"
                    : contains_ci(name, "sin")  ? "sine"
                    : contains_ci(name, "trap") ? "trapezoid"
                                                : name;
    snprintf(label, size, "%s", l);
}

void sensing_recording_group(const sensing_recording_ref *rec, char *label, size_t size)
{
    if (rec->group && rec->group[0])
        snprintf(label, size, "%s", rec->group);
    else
        sensing_waveform_label(rec->name, label, size);
}

void sensing_grouped_split(const int *group_of_row, size_t n_rows, int held_out, size_t *train,
                           size_t *n_train, size_t *test, size_t *n_test)
{
    *n_train = *n_test = 0;
    for (size_t i = 0; i < n_rows; i++) {
        if (group_of_row[i] == held_out)
            test[(*n_test)++] = i;
        else
            train[(*n_train)++] = i;
    }
}

/* ------------------------------------------------------------ dataset */

static void drive_free(struct dataset_drive *r)
{
    free(r->time_s), free(r->current_A), free(r->r_ohm), free(r->frame);
}

void sensing_dataset_free(dataset *d)
{
    for (size_t i = 0; i < d->n_drives; i++)
        drive_free(&d->drives[i]);
    free(d->drives);
    free(d->X), free(d->tip), free(d->cfg), free(d->group), free(d->for_training);
    free(d->features), free(d->voltages);
    memset(d, 0, sizeof *d);
}

static int dataset_reserve(dataset *d, size_t more, core_error *err)
{
    if (d->n + more <= d->capacity)
        return 0;
    size_t cap = d->capacity ? d->capacity : 4096;
    while (cap < d->n + more)
        cap *= 2;
    size_t c2 = 2 * d->n_markers;
    double *X = realloc(d->X, cap * d->n_features * sizeof *X);
    if (X)
        d->X = X;
    double *tip = realloc(d->tip, cap * 3 * sizeof *tip);
    if (tip)
        d->tip = tip;
    double *cfg = realloc(d->cfg, cap * c2 * sizeof *cfg);
    if (cfg)
        d->cfg = cfg;
    int *group = realloc(d->group, cap * sizeof *group);
    if (group)
        d->group = group;
    unsigned char *ft = realloc(d->for_training, cap);
    if (ft)
        d->for_training = ft;
    if (!X || !tip || !cfg || !group || !ft)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory (%zu rows)", cap);
    d->capacity = cap;
    return 0;
}

static int group_index(dataset *d, const char *label)
{
    for (size_t g = 0; g < d->n_groups; g++)
        if (!strcmp(d->groups[g], label))
            return (int)g;
    if (d->n_groups == sizeof d->groups / sizeof d->groups[0])
        return -1;
    snprintf(d->groups[d->n_groups], NAME_SIZE, "%s", label);
    return (int)d->n_groups++;
}

/* The first recording fixes the voltage columns, V_tot and the features;
 * every later one must match them. */
static int dataset_columns(dataset *d, const sensing_table *s, const sensing_features *f,
                           const char *source, core_error *err)
{
    long c_cur = sensing_table_column(s, "current_A");
    size_t n_v = s->n_cols - (size_t)c_cur - 1;
    if (!d->features) {
        d->n_features = f->n_features;
        d->phys_first = f->n_features - (d->actuator ? SENSING_N_PHYSICS : 0);
        d->features = malloc(f->n_features * sizeof *d->features);
        d->voltages = malloc(n_v * sizeof *d->voltages);
        if (!d->features || !d->voltages)
            return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        memcpy(d->features, f->names, f->n_features * sizeof *d->features);
        d->n_voltages = n_v;
        for (size_t i = 0; i < n_v; i++)
            snprintf(d->voltages[i], NAME_SIZE, "%s", s->names[(size_t)c_cur + 1 + i]);
        snprintf(d->total, NAME_SIZE, "%s", f->total_column);
        return 0;
    }
    int same = n_v == d->n_voltages && f->n_features == d->n_features;
    for (size_t i = 0; same && i < n_v; i++)
        same = !strcmp(d->voltages[i], s->names[(size_t)c_cur + 1 + i]);
    if (!same)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: voltage columns differ from the first recording's (expected "
                              "%zu columns starting with '%s' after current_A)",
                              source, d->n_voltages, d->voltages[0]);
    return 0;
}

/* A new recording's drive: the time, current and R_tot of every frame of `f`
 * (before its physics columns), and room for its rows' frame indices. */
static struct dataset_drive *drive_add(dataset *d, const sensing_features *f, core_error *err)
{
    struct dataset_drive *all = realloc(d->drives, (d->n_drives + 1) * sizeof *all);
    if (!all) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        return NULL;
    }
    d->drives = all;
    struct dataset_drive *r = &all[d->n_drives++];
    memset(r, 0, sizeof *r);
    size_t n = f->n_frames ? f->n_frames : 1;
    r->time_s = malloc(n * sizeof *r->time_s);
    r->current_A = malloc(n * sizeof *r->current_A);
    r->r_ohm = malloc(n * sizeof *r->r_ohm);
    r->frame = malloc(n * sizeof *r->frame);
    if (!r->time_s || !r->current_A || !r->r_ohm || !r->frame) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        return NULL;
    }
    char total[80];
    snprintf(total, sizeof total, "R:%s", f->total_column);
    long c_r = -1;
    for (size_t j = 0; j < f->n_features; j++)
        if (!strcmp(f->names[j], total))
            c_r = (long)j;
    r->n_frames = f->n_frames;
    r->row0 = d->n;
    for (size_t k = 0; k < f->n_frames; k++) {
        r->time_s[k] = f->time_s[k];
        r->current_A[k] = f->X[k * f->n_features];
        r->r_ohm[k] = c_r >= 0 ? f->X[k * f->n_features + (size_t)c_r] : NAN;
    }
    return r;
}

int sensing_dataset_physics(dataset *d, const core_actuator *a, double moment_fab_Nm,
                            core_error *err)
{
    size_t p = d->n_features, q = SENSING_N_PHYSICS;
    for (size_t i = 0; i < d->n_drives; i++) {
        const struct dataset_drive *r = &d->drives[i];
        double *cols = malloc((r->n_frames ? r->n_frames : 1) * q * sizeof *cols);
        if (!cols)
            return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        int driven = sensing_physics_drive(a, d->ambient_C, moment_fab_Nm, r->n_frames,
                                           r->time_s, r->current_A, r->r_ohm, cols, q, err);
        for (size_t k = 0; driven >= 0 && k < r->n_rows; k++) {
            double *x = d->X + (r->row0 + k) * p + d->phys_first;
            memcpy(x, cols + r->frame[k] * q, q * sizeof *x);
            for (size_t j = 0; driven >= 0 && j < q; j++)
                if (!isfinite(x[j]))
                    driven = core_error_set(err, CORE_EXIT_FAILURE, "sensing: the physics "
                                            "feature %s is not finite at time %g s",
                                            SENSING_PHYSICS_NAMES[j], r->time_s[r->frame[k]]);
        }
        free(cols);
        if (driven < 0)
            return -1;
    }
    d->actuator = a;
    d->moment_fab_Nm = moment_fab_Nm;
    return 0;
}

/* The rows of one recording: its frames with finite features and every
 * marker tracked, in group g, marked for training at most at rate_hz. */
static size_t append_rows(dataset *d, const sensing_features *f, const sensing_targets *t, int g,
                          struct dataset_drive *drive, double rate_hz)
{
    size_t nm = d->n_markers, used = 0;
    double last_kept = -INFINITY;
    for (size_t k = 0; k < f->n_frames; k++) {
        long i = f->frame[k] - t->frame[0];
        if (!f->valid[k] || i < 0 || (size_t)i >= t->n_frames)
            continue;
        const double *x = t->x_mm + (size_t)i * nm, *y = t->y_mm + (size_t)i * nm;
        int ok = !d->has_angle || isfinite(t->tip_angle_deg[i]);
        for (size_t j = 0; j < nm; j++)
            ok &= isfinite(x[j]) && isfinite(y[j]);
        if (!ok)
            continue;
        size_t r = d->n++;
        memcpy(d->X + r * d->n_features, f->X + k * f->n_features, f->n_features * sizeof(double));
        d->tip[r * 3] = t->tip_x_mm[i];
        d->tip[r * 3 + 1] = t->tip_y_mm[i];
        d->tip[r * 3 + 2] = d->has_angle ? t->tip_angle_deg[i] : 0.0;
        for (size_t j = 0; j < nm; j++) {
            d->cfg[r * 2 * nm + 2 * j] = x[j];
            d->cfg[r * 2 * nm + 2 * j + 1] = y[j];
        }
        d->group[r] = g;
        drive->frame[drive->n_rows++] = k;
        d->for_training[r] = f->time_s[k] >= last_kept + 1.0 / rate_hz;
        if (d->for_training[r])
            last_kept = f->time_s[k];
        used++;
    }
    return used;
}

int sensing_dataset_append(dataset *d, const sensing_recording_ref *rec, double rate_hz,
                           size_t *frames_used, core_error *err)
{
    sensing_measured ms;
    sensing_features f;
    if (sensing_measured_read(rec->out_dir, &ms, err))
        return -1;
    const char *sig_path = ms.signals_path, *mk_path = ms.markers_path;
    const sensing_targets *t = &ms.targets;
    int rc = sensing_features_compute(&ms.signals, sig_path, d->features ? d->total : NULL, &f,
                                      err);
    if (rc) {
        sensing_measured_free(&ms);
        return -1;
    }
    struct dataset_drive *drive = drive_add(d, &f, err);
    if (!drive)
        rc = -1;
    if (!rc && d->actuator)
        rc = sensing_features_add_physics(&f, d->actuator, d->ambient_C, d->moment_fab_Nm,
                                          sig_path, err);
    if (!rc)
        rc = dataset_columns(d, &ms.signals, &f, sig_path, err);
    if (!rc && !d->n_markers) {
        d->n_markers = t->n_markers;
        d->has_angle = t->n_markers >= 2;
    } else if (!rc && d->n_markers != t->n_markers) {
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: %zu markers, the first recording has %zu",
                            mk_path, t->n_markers, d->n_markers);
    }
    char label[NAME_SIZE];
    sensing_recording_group(rec, label, sizeof label);
    int g = rc ? -1 : group_index(d, label);
    if (!rc && g < 0)
        rc = core_error_set(err, CORE_EXIT_FAILURE, "sensing: more than 64 waveform groups");
    if (!rc)
        rc = dataset_reserve(d, f.n_frames, err);
    size_t used = rc ? 0 : append_rows(d, &f, t, g, drive, rate_hz);
    if (!rc && used == 0)
        rc = core_error_set(err, CORE_EXIT_FAILURE,
                            "%s: no frame has both finite features (current >= 1 mA) and every "
                            "marker tracked in %s", sig_path, mk_path);
    *frames_used = used;
    sensing_features_free(&f);
    sensing_measured_free(&ms);
    return rc;
}
