/* libFuzzer target: the 14585A CSV power-log reader (sync), with its seeds in
 * tests/fuzz/seeds/14585a_csv/. */
#include "fuzz_sync_log.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    return fuzz_sync_log("14585a_csv", data, size);
}
