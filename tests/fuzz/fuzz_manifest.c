/* libFuzzer target: recording.yaml and actuator.yaml reading (core), from
 * memory (no file system in the loop). Any input must load or fail with a
 * status-2 message naming the file, never crash or leak. Seeds in
 * tests/fuzz/seeds/manifest/. */
#include "manifest_internal.h"

#include <stdint.h>
#include <string.h>

static void expect_named(const core_error *err, const char *name)
{
    if (err->status != CORE_EXIT_USAGE || !strstr(err->message, name))
        __builtin_trap(); /* every manifest error is status 2 and names a file */
}

static void fuzz_recording(const char *text, size_t size)
{
    core_error err;
    core_error_clear(&err);
    core_recording rec;
    manifest_recording_defaults(&rec);
    snprintf(rec.dir, sizeof rec.dir, "/nonexistent-smalab-fuzz");
    snprintf(rec.name, sizeof rec.name, "fuzz");
    manifest_doc d;
    if (manifest_doc_open_text(&d, text, size, "recording.yaml", &err) == 0 &&
        manifest_recording_parse(&d, &rec) == 0)
        core_recording_free(&rec);
    else
        expect_named(&err, ".yaml");
}

static void fuzz_actuator(const char *text, size_t size)
{
    core_error err;
    core_error_clear(&err);
    manifest_doc d;
    if (manifest_doc_open_text(&d, text, size, "actuator.yaml", &err)) {
        expect_named(&err, "actuator.yaml");
        return;
    }
    core_actuator a;
    memset(&a, 0, sizeof a);
    int rc = manifest_actuator_parse_map(&d, yaml_document_get_root_node(&d.yaml), &a);
    yaml_document_delete(&d.yaml);
    if (rc == 0)
        core_actuator_free(&a);
    else
        expect_named(&err, "actuator.yaml");
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_recording((const char *)data, size);
    fuzz_actuator((const char *)data, size);
    return 0;
}
