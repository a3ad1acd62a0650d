/* samples_test.h — what the two files of test_samples share: the scratch
 * folder, recordings generated into it, truth.json's accessors, and the
 * parts of test_samples_truth.c that main runs. */
#ifndef SMALAB_TESTS_SAMPLES_TEST_H
#define SMALAB_TESTS_SAMPLES_TEST_H

#include "samples.h"

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdint.h>

/* This run's scratch folder (main creates and removes it). */
extern char root[4096];

/* Generates sample `name` (320 x 256 px, 2 s) into root/sub, written to
 * `dir`; post_fps > 0 films the last 60 % at that second rate. 0, or -1
 * with the error printed. */
int generate_at(const char *name, const char *sub, uint64_t seed, samples_log_format log,
                int standin, double post_fps, char *dir, size_t dir_size);
int generate(const char *name, const char *sub, uint64_t seed, samples_log_format log,
             int standin, char *dir, size_t dir_size);
/* dir/truth.json parsed (NULL when unreadable); the caller deletes it. */
cJSON *truth_of(const char *dir);
/* Number `key` of `o`, element `j` of array `key` of `frame`; NaN when absent. */
double num(const cJSON *o, const char *key);
double at(const cJSON *frame, const char *key, int j);
/* The video, sidecar and manifests of a generated recording read back. */
void check_recording(const char *dir, long want_frames);

void test_truth(void);
void test_multirate(void);
void test_linear(void);
void test_as_built(void);

#endif
