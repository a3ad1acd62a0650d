/* libFuzzer target: recording.yaml and actuator.yaml reading (core), from
 * memory (no file system in the loop). Any input must load or fail with a
 * status-2 message naming the file, never crash or leak. The document is
 * parsed once (libyaml's parse is most of the cost) and read as both: as
 * an actuator first (that leaves the document), then as a recording (that
 * deletes it). Seeds in tests/fuzz/seeds/manifest/. */
#include "manifest_internal.h"

#include <stdint.h>
#include <string.h>

static void expect_named(const core_error *err, const char *name)
{
    if (err->status != CORE_EXIT_USAGE || !strstr(err->message, name))
        __builtin_trap(); /* every manifest error is status 2 and names a file */
}

static void fuzz_actuator(manifest_doc *d)
{
    core_error err;
    core_error_clear(&err);
    d->file = "actuator.yaml";
    d->err = &err;
    core_actuator a;
    memset(&a, 0, sizeof a);
    if (manifest_actuator_parse_map(d, yaml_document_get_root_node(&d->yaml), &a) == 0)
        core_actuator_free(&a);
    else
        expect_named(&err, "actuator.yaml");
}

static void fuzz_recording(manifest_doc *d)
{
    core_error err;
    core_error_clear(&err);
    d->file = "recording.yaml";
    d->err = &err;
    core_recording rec;
    manifest_recording_defaults(&rec);
    snprintf(rec.dir, sizeof rec.dir, "/nonexistent-smalab-fuzz");
    snprintf(rec.name, sizeof rec.name, "fuzz");
    if (manifest_recording_parse(d, &rec) == 0)
        core_recording_free(&rec);
    else
        expect_named(&err, "recording.yaml");
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    core_error err;
    core_error_clear(&err);
    manifest_doc d;
    if (manifest_doc_open_text(&d, (const char *)data, size, "recording.yaml", &err)) {
        expect_named(&err, "recording.yaml");
        return 0;
    }
    fuzz_actuator(&d);
    fuzz_recording(&d);
    return 0;
}
