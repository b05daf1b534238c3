#include "fleetrhc/io/sqlite_store.h"

#include "fleetrhc/common/hash.h"

#include <sqlite3.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

namespace fleetrhc {

namespace {

constexpr char kSchemaVersion[] = "2";  // 2: upper_bound; status "local"
constexpr char kCreatedBy[] = "fleetrhc";
constexpr int kBusyTimeoutMs = 5000;  // another process writing the same --db
constexpr char kAdvice[] = "expected a fleetrhc result store; delete it or pass another --db";

const std::vector<std::string> kMetaColumns = {"key", "value"};
const std::vector<std::string> kEvaluationColumns = {"key",
                                                     "r",
                                                     "zeta",
                                                     "value",
                                                     "status",
                                                     "min_distance_grid",
                                                     "min_distance_continuous",
                                                     "controls",
                                                     "zeta_gradient",
                                                     "upper_bound",
                                                     "time_s",
                                                     "saved_at"};

constexpr char kCreateSchema[] =
    "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT);"
    "CREATE TABLE evaluations(key TEXT PRIMARY KEY, r REAL, zeta BLOB, value REAL, status TEXT,"
    " min_distance_grid REAL, min_distance_continuous REAL, controls BLOB, zeta_gradient BLOB,"
    " upper_bound REAL, time_s REAL, saved_at TEXT);";
constexpr char kFindSql[] =
    "SELECT r, zeta, value, status, min_distance_grid, min_distance_continuous, controls,"
    " zeta_gradient, upper_bound, time_s FROM evaluations WHERE key = ?1";
constexpr char kSaveSql[] =
    "INSERT OR REPLACE INTO evaluations(key, r, zeta, value, status, min_distance_grid,"
    " min_distance_continuous, controls, zeta_gradient, upper_bound, time_s, saved_at)"
    " VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11,"
    " strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))";
constexpr char kCountSql[] = "SELECT count(*) FROM evaluations";

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

// An error while opening and checking the file: the file is the user's input.
[[noreturn]] void ThrowOpenError(int rc, const std::string& message, const std::string& path) {
  const std::string where = "database " + path + ": ";
  const std::string sqlite = "(sqlite: " + message + ")";
  switch (rc & 0xff) {
    case SQLITE_NOTADB:
      throw InputError(where + "file is not a database " + sqlite + ": " + kAdvice);
    case SQLITE_CORRUPT:
      throw InputError(where + "file is corrupt " + sqlite + ": " + kAdvice);
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      throw InputError(where + "locked by another process " + sqlite +
                       ": wait for it or pass another --db");
    default:
      throw InputError(where + "cannot read or write the file " + sqlite +
                       ": expected a writable fleetrhc result store");
  }
}

// Runs `sql` with text parameters `params`; returns every row, each column as text (NULL as
// ""). Throws InputError (ThrowOpenError) on failure.
std::vector<std::vector<std::string>> Query(sqlite3* db, const std::string& path, const char* sql,
                                            const std::vector<std::string>& params = {}) {
  sqlite3_stmt* stmt = nullptr;
  int rc = sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr);
  if (rc != SQLITE_OK) ThrowOpenError(rc, sqlite3_errmsg(db), path);
  for (size_t i = 0; i < params.size(); ++i) {
    sqlite3_bind_text(stmt, static_cast<int>(i) + 1, params[i].data(),
                      static_cast<int>(params[i].size()), SQLITE_TRANSIENT);
  }
  std::vector<std::vector<std::string>> rows;
  while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) {
    std::vector<std::string>& row = rows.emplace_back();
    for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
      const unsigned char* text = sqlite3_column_text(stmt, c);
      row.emplace_back(text == nullptr ? "" : reinterpret_cast<const char*>(text),
                       static_cast<size_t>(sqlite3_column_bytes(stmt, c)));
    }
  }
  if (rc != SQLITE_DONE) {
    const std::string message = sqlite3_errmsg(db);
    sqlite3_finalize(stmt);
    ThrowOpenError(rc, message, path);
  }
  sqlite3_finalize(stmt);
  return rows;
}

// Column names of `table`, in order.
std::vector<std::string> ColumnsOf(sqlite3* db, const std::string& path, const char* table) {
  std::vector<std::string> names;
  for (const auto& row : Query(db, path, "SELECT name FROM pragma_table_info(?1)", {table})) {
    names.push_back(row[0]);
  }
  return names;
}

// Doubles go into REAL columns as IEEE doubles, except -0.0 and NaN: SQLite stores an
// integral REAL as an integer (losing the sign of -0.0) and binds NaN as NULL, so those two
// are stored as an 8-byte BLOB of their bits (little-endian) instead.
void AppendBits(double x, std::string* out) {
  const uint64_t bits = std::bit_cast<uint64_t>(x);
  for (int b = 0; b < 8; ++b) out->push_back(static_cast<char>((bits >> (8 * b)) & 0xff));
}

double DoubleFromBits(const unsigned char* bytes) {
  uint64_t bits = 0;
  for (int b = 0; b < 8; ++b) bits |= static_cast<uint64_t>(bytes[b]) << (8 * b);
  return std::bit_cast<double>(bits);
}

void BindReal(sqlite3_stmt* stmt, int index, double x) {
  if (std::isnan(x) || (x == 0.0 && std::signbit(x))) {
    std::string bits;
    AppendBits(x, &bits);
    sqlite3_bind_blob(stmt, index, bits.data(), 8, SQLITE_TRANSIENT);
  } else {
    sqlite3_bind_double(stmt, index, x);
  }
}

void BindVector(sqlite3_stmt* stmt, int index, const Eigen::VectorXd& v) {
  if (v.size() == 0) {
    sqlite3_bind_zeroblob(stmt, index, 0);  // an empty BLOB, not NULL
    return;
  }
  std::string bytes;
  bytes.reserve(8 * static_cast<size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) AppendBits(v(i), &bytes);
  sqlite3_bind_blob64(stmt, index, bytes.data(), bytes.size(), SQLITE_TRANSIENT);
}

// False with `problem` set when the column does not hold what BindReal stored.
bool ColumnReal(sqlite3_stmt* stmt, int index, double* x, std::string* problem) {
  switch (sqlite3_column_type(stmt, index)) {
    case SQLITE_FLOAT:
    case SQLITE_INTEGER:  // an integral double; converts back exactly
      *x = sqlite3_column_double(stmt, index);
      return true;
    case SQLITE_BLOB:
      if (sqlite3_column_bytes(stmt, index) == 8) {
        *x = DoubleFromBits(static_cast<const unsigned char*>(sqlite3_column_blob(stmt, index)));
        return true;
      }
      *problem = "is a BLOB of " + std::to_string(sqlite3_column_bytes(stmt, index)) +
                 " bytes, expected a number";
      return false;
    default:
      *problem = "is NULL or text, expected a number";
      return false;
  }
}

bool ColumnVector(sqlite3_stmt* stmt, int index, Eigen::VectorXd* v, std::string* problem) {
  if (sqlite3_column_type(stmt, index) != SQLITE_BLOB) {
    *problem = "is not a BLOB, expected packed doubles";
    return false;
  }
  const auto* bytes = static_cast<const unsigned char*>(sqlite3_column_blob(stmt, index));
  const int size = sqlite3_column_bytes(stmt, index);
  if (size % 8 != 0) {
    *problem = "is a BLOB of " + std::to_string(size) + " bytes, expected a multiple of 8";
    return false;
  }
  v->resize(size / 8);
  for (int i = 0; i < size / 8; ++i) (*v)(i) = DoubleFromBits(bytes + 8 * i);
  return true;
}

bool ColumnStatus(sqlite3_stmt* stmt, int index, Phi3Status* status, std::string* problem) {
  const unsigned char* text = sqlite3_column_text(stmt, index);
  const std::string name = text == nullptr ? "" : reinterpret_cast<const char*>(text);
  if (FromString(name, status)) return true;
  *problem = "is '" + name + "', expected optimal, local, infeasible or failed";
  return false;
}

// Resets a reused statement when leaving the scope (releases its read/write lock).
class ResetOnExit {
 public:
  explicit ResetOnExit(sqlite3_stmt* stmt) : stmt_(stmt) {}
  ~ResetOnExit() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  ResetOnExit(const ResetOnExit&) = delete;
  ResetOnExit& operator=(const ResetOnExit&) = delete;

 private:
  sqlite3_stmt* stmt_;
};

}  // namespace

SqliteEvaluationStore::SqliteEvaluationStore(const std::string& path,
                                             const std::string& fingerprint,
                                             const std::string& description)
    : path_(path) {
  if (path.empty()) throw InputError("database path is empty: expected a file path for --db");
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError("database " + path + ": is a directory: expected a file path for --db");
  }
  // One connection shared under mutex_, so SQLite's own per-connection mutex is not needed.
  const int rc =
      sqlite3_open_v2(path.c_str(), &db_,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    Close();
    throw InputError("database " + path + ": cannot open the file (sqlite: " + message +
                     "): expected a writable file path for --db");
  }
  try {
    sqlite3_extended_result_codes(db_, 1);
    sqlite3_busy_timeout(db_, kBusyTimeoutMs);
    const bool read_only = sqlite3_db_readonly(db_, "main") == 1;
    const auto check_writable = [&] {
      if (read_only) {
        throw InputError("database " + path + ": the file is read-only: expected a writable file");
      }
    };

    const auto check_intact = [&] {
      const auto check = Query(db_, path, "PRAGMA quick_check");
      if (check.empty() || check[0][0] != "ok") {
        throw InputError("database " + path + ": file is corrupt (quick_check: " +
                         (check.empty() ? std::string("no answer") : check[0][0]) +
                         "): " + kAdvice);
      }
    };

    // Until the file has been checked, only read: a foreign or corrupt file stays untouched.
    // The first read fails with SQLITE_NOTADB when the file is not an SQLite database.
    bool created = false;
    if (Query(db_, path, "SELECT count(*) FROM sqlite_master")[0][0] == "0") {
      // No tables, yet bytes in the file: a damaged database whose schema page reads as
      // empty (found by fuzz/store_fuzzer) is refused before anything is written to it.
      std::error_code size_error;
      if (std::filesystem::file_size(path, size_error) > 0 && !size_error) check_intact();
      check_writable();
      Query(db_, path, "PRAGMA journal_mode=WAL");  // persistent; readers never block writers
      Query(db_, path, "BEGIN IMMEDIATE");
      // Another process may have created the store since the count above.
      if (Query(db_, path, "SELECT count(*) FROM sqlite_master")[0][0] == "0") {
        char* error = nullptr;
        const int created_rc = sqlite3_exec(db_, kCreateSchema, nullptr, nullptr, &error);
        if (created_rc != SQLITE_OK) {
          const std::string message = error != nullptr ? error : "unknown error";
          sqlite3_free(error);
          if ((created_rc & 0xff) == SQLITE_CORRUPT || (created_rc & 0xff) == SQLITE_NOTADB) {
            throw InputError("database " + path + ": file is corrupt (sqlite: " + message +
                             "): " + kAdvice);
          }
          throw OutputError("database " + path + ": creating the tables failed: " + message);
        }
        const char* insert = "INSERT INTO meta(key, value) VALUES(?1, ?2)";
        Query(db_, path, insert, {"schema_version", kSchemaVersion});
        Query(db_, path, insert, {"fingerprint", fingerprint});
        Query(db_, path, insert, {"description", description});
        Query(db_, path, insert, {"created_by", kCreatedBy});
        created = true;
      }
      Query(db_, path, "COMMIT");
    }

    if (!created) check_intact();
    std::vector<std::string> tables;
    for (const auto& row :
         Query(db_, path, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")) {
      tables.push_back(row[0]);
    }
    const std::vector<std::string> meta_columns = ColumnsOf(db_, path, "meta");
    const std::vector<std::string> evaluation_columns = ColumnsOf(db_, path, "evaluations");
    std::map<std::string, std::string> meta;
    if (meta_columns == kMetaColumns) {
      for (const auto& row : Query(db_, path, "SELECT key, value FROM meta")) {
        meta[row[0]] = row[1];
      }
    }
    if (meta_columns != kMetaColumns || meta["created_by"] != kCreatedBy) {
      throw InputError("database " + path +
                       ": file is an SQLite database of another tool (tables: " +
                       (tables.empty() ? std::string("none") : Join(tables)) + "): " + kAdvice);
    }
    if (meta["schema_version"] != kSchemaVersion) {
      throw InputError("database " + path + ": schema version '" + meta["schema_version"] +
                       "': this fleetrhc reads version " + kSchemaVersion +
                       "; delete it or pass another --db");
    }
    if (evaluation_columns != kEvaluationColumns) {
      throw InputError("database " + path + ": table evaluations has columns (" +
                       Join(evaluation_columns) + "), expected (" + Join(kEvaluationColumns) +
                       "): " + kAdvice);
    }
    if (meta["fingerprint"] != fingerprint) {
      throw InputError("database " + path + " holds evaluations for another problem (fingerprint " +
                       meta["fingerprint"] + ", description " + meta["description"] +
                       "): this run's fingerprint is " + fingerprint +
                       "; pass another --db or delete it");
    }
    check_writable();

    if (!created) Query(db_, path, "PRAGMA journal_mode=WAL");
    // WAL + synchronous=NORMAL: a commit has reached the WAL file (the OS page cache) when
    // Save returns, so it survives the process being killed (SIGKILL, crash), which is the
    // EvaluationStore contract; the last commits may be lost on power loss or an OS crash
    // (the file stays consistent). FULL would fsync on every evaluation.
    Query(db_, path, "PRAGMA synchronous=NORMAL");

    for (auto [sql, stmt] : {std::pair{kFindSql, &find_}, std::pair{kSaveSql, &save_},
                             std::pair{kCountSql, &count_}}) {
      const int prepared = sqlite3_prepare_v2(db_, sql, -1, stmt, nullptr);
      if (prepared != SQLITE_OK) ThrowOpenError(prepared, sqlite3_errmsg(db_), path);
    }
  } catch (...) {
    Close();
    throw;
  }
}

SqliteEvaluationStore::~SqliteEvaluationStore() { Close(); }

void SqliteEvaluationStore::Close() {
  for (sqlite3_stmt** stmt : {&find_, &save_, &count_}) {
    sqlite3_finalize(*stmt);
    *stmt = nullptr;
  }
  if (db_ != nullptr) {
    if (sqlite3_get_autocommit(db_) == 0) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
    db_ = nullptr;
  }
}

bool SqliteEvaluationStore::Find(const std::string& key, Phi3Record* record) {
  std::lock_guard<std::mutex> lock(mutex_);
  ResetOnExit reset(find_);
  sqlite3_bind_text(find_, 1, key.data(), static_cast<int>(key.size()), SQLITE_TRANSIENT);
  const int rc = sqlite3_step(find_);
  if (rc == SQLITE_DONE) return false;
  if (rc != SQLITE_ROW) {
    const std::string message = "database " + path_ + ": reading evaluation '" + key +
                                "' failed (sqlite: " + sqlite3_errmsg(db_) + ")";
    if ((rc & 0xff) == SQLITE_CORRUPT || (rc & 0xff) == SQLITE_NOTADB) {
      throw InputError(message + ": " + kAdvice);
    }
    throw std::runtime_error(message);
  }
  Phi3Record out;
  std::string problem;
  const char* column = "";
  // Each reader names its column (for the message) and decodes it.
  const auto read_real = [&](int index, const char* name, double* x) {
    column = name;
    return ColumnReal(find_, index, x, &problem);
  };
  const auto read_vector = [&](int index, const char* name, Eigen::VectorXd* v) {
    column = name;
    return ColumnVector(find_, index, v, &problem);
  };
  // No proven bound is stored as NULL (a REAL cannot hold infinity portably).
  const auto read_bound = [&](int index, const char* name, double* x) {
    column = name;
    if (sqlite3_column_type(find_, index) == SQLITE_NULL) {
      *x = std::numeric_limits<double>::infinity();
      return true;
    }
    return ColumnReal(find_, index, x, &problem);
  };
  const auto read_status = [&](int index, const char* name, Phi3Status* s) {
    column = name;
    return ColumnStatus(find_, index, s, &problem);
  };
  const bool ok = read_real(0, "r", &out.r) && read_vector(1, "zeta", &out.zeta) &&
                  read_real(2, "value", &out.value) && read_status(3, "status", &out.status) &&
                  read_real(4, "min_distance_grid", &out.min_distance_grid) &&
                  read_real(5, "min_distance_continuous", &out.min_distance_continuous) &&
                  read_vector(6, "controls", &out.controls) &&
                  read_vector(7, "zeta_gradient", &out.zeta_gradient) &&
                  read_bound(8, "upper_bound", &out.upper_bound) &&
                  read_real(9, "time_s", &out.time_s);
  if (!ok) {
    throw InputError("database " + path_ + ": evaluation '" + key + "' is corrupt (column " +
                     column + " " + problem + "): delete the database or pass another --db");
  }
  *record = std::move(out);
  return true;
}

void SqliteEvaluationStore::Save(const std::string& key, const Phi3Record& record) {
  std::lock_guard<std::mutex> lock(mutex_);
  ResetOnExit reset(save_);
  sqlite3_bind_text(save_, 1, key.data(), static_cast<int>(key.size()), SQLITE_TRANSIENT);
  BindReal(save_, 2, record.r);
  BindVector(save_, 3, record.zeta);
  BindReal(save_, 4, record.value);
  const std::string status = ToString(record.status);
  sqlite3_bind_text(save_, 5, status.data(), static_cast<int>(status.size()), SQLITE_TRANSIENT);
  BindReal(save_, 6, record.min_distance_grid);
  BindReal(save_, 7, record.min_distance_continuous);
  BindVector(save_, 8, record.controls);
  BindVector(save_, 9, record.zeta_gradient);
  if (std::isfinite(record.upper_bound)) {
    BindReal(save_, 10, record.upper_bound);
  } else {
    sqlite3_bind_null(save_, 10);
  }
  BindReal(save_, 11, record.time_s);
  // Autocommit: the row is committed when step returns SQLITE_DONE.
  if (sqlite3_step(save_) != SQLITE_DONE) {
    // E.g. a full disk: the finished evaluations before this one are committed and kept.
    throw OutputError("database " + path_ + ": saving evaluation '" + key + "' failed (sqlite: " +
                      sqlite3_errmsg(db_) + ")");
  }
}

size_t SqliteEvaluationStore::Count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  ResetOnExit reset(count_);
  if (sqlite3_step(count_) != SQLITE_ROW) {
    throw std::runtime_error("database " + path_ + ": counting the evaluations failed (sqlite: " +
                             sqlite3_errmsg(db_) + ")");
  }
  return static_cast<size_t>(sqlite3_column_int64(count_, 0));
}

std::string SqliteEvaluationStore::Fingerprint(const std::string& text) { return HashHex(text); }

}  // namespace fleetrhc
