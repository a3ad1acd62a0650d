/* libFuzzer target: the .dlog power-log reader (sync), with its seeds in
 * tests/fuzz/seeds/dlog/. */
#include "fuzz_sync_log.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_sync_log("dlog", data, size);
}
