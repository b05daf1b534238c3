// An EvaluationStore in an SQLite database file (--db), so that a worst-case search killed
// at any point and restarted with the same arguments reuses every finished evaluation.
//
// The file holds two tables: meta (schema_version, fingerprint, description, created_by) and
// evaluations (one row per key). The fingerprint identifies the problem (a hash of the
// config's contents); a store is only reopened by a run with the same fingerprint. Opening
// never modifies an existing file that is not a matching fleetrhc store: it is checked first
// and the tables are only created in a new or empty file.
#ifndef FLEETRHC_IO_SQLITE_STORE_H_
#define FLEETRHC_IO_SQLITE_STORE_H_

#include <cstddef>
#include <mutex>
#include <string>

#include "fleetrhc/io/input_error.h"
#include "fleetrhc/safety/evaluation_store.h"

struct sqlite3;
struct sqlite3_stmt;

namespace fleetrhc {

class SqliteEvaluationStore : public EvaluationStore {
 public:
  // Opens the store at `path`, creating the file if absent. Throws InputError naming the path
  // when the file is not an SQLite database, is corrupt, was written by another tool or
  // schema version, holds another fingerprint, or cannot be opened for writing.
  SqliteEvaluationStore(const std::string& path, const std::string& fingerprint,
                        const std::string& description);
  ~SqliteEvaluationStore() override;
  SqliteEvaluationStore(const SqliteEvaluationStore&) = delete;
  SqliteEvaluationStore& operator=(const SqliteEvaluationStore&) = delete;

  // Thread-safe. Every double comes back bit-identical to the one saved. Find throws
  // InputError naming the path and key when the row is corrupt; Save commits the record (its
  // own transaction) before returning and throws std::runtime_error when SQLite fails (disk
  // full, I/O error, lock held too long by another process).
  bool Find(const std::string& key, Phi3Record* record) override;
  void Save(const std::string& key, const Phi3Record& record) override;

  // Number of stored evaluations.
  size_t Count() const;
  const std::string& path() const { return path_; }

  // HashHex (common/hash.h) of `text`: fingerprints a config.
  static std::string Fingerprint(const std::string& text);

 private:
  void Close();

  std::string path_;
  mutable std::mutex mutex_;  // guards db_ and the prepared statements
  sqlite3* db_ = nullptr;
  sqlite3_stmt* find_ = nullptr;
  sqlite3_stmt* save_ = nullptr;
  sqlite3_stmt* count_ = nullptr;
};

}  // namespace fleetrhc

#endif  // FLEETRHC_IO_SQLITE_STORE_H_
