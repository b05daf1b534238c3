// Opening an evaluation store (SQLite) made of arbitrary bytes, then reading it: a foreign,
// corrupt or truncated file is InputError naming it, never a crash or a wrong record.
#include "fleetrhc/io/input_error.h"
#include "fleetrhc/io/sqlite_store.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fleetrhc::fuzz::InputFile("store.sqlite", fleetrhc::fuzz::Text(data, size));
  std::filesystem::remove(path + "-wal");  // the last input's journal must not replay here
  std::filesystem::remove(path + "-shm");
  try {
    fleetrhc::SqliteEvaluationStore store(path, "fuzz", "fuzz store");
    fleetrhc::Phi3Record record;
    // The keys of the seed store (fuzz/corpus/store: four evaluations at r = 23 m).
    for (const char* key : {"691b7a41b3a118999b8846e497b62602",
                            "confirm:5a117b402321cdc9ef3facaae1187e1c",
                            "9febfc2ea97dd679da1a4ec16868afad",
                            "confirm:9febfc2ea97dd679da1a4ec16868afad", "absent"}) {
      store.Find(key, &record);
    }
    store.Count();
  } catch (const fleetrhc::InputError&) {
  }
  return 0;
}
