#include "fleetrhc/io/sqlite_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <thread>
#include <vector>

namespace fleetrhc {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class SqliteStoreTest : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(testing::TempDir()) /
           ("fleetrhc_store_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string PathOf(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

std::string InputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void ExecSql(const std::string& path, const char* sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, &error), SQLITE_OK) << (error ? error : "");
  sqlite3_free(error);
  sqlite3_close(db);
}

uint64_t Bits(double x) { return std::bit_cast<uint64_t>(x); }

void ExpectBitIdentical(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  ASSERT_EQ(a.size(), b.size());
  for (Eigen::Index i = 0; i < a.size(); ++i) EXPECT_EQ(Bits(a(i)), Bits(b(i))) << "entry " << i;
}

void ExpectBitIdentical(const Phi3Record& a, const Phi3Record& b) {
  EXPECT_EQ(Bits(a.r), Bits(b.r));
  ExpectBitIdentical(a.zeta, b.zeta);
  EXPECT_EQ(Bits(a.value), Bits(b.value));
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(Bits(a.min_distance_grid), Bits(b.min_distance_grid));
  EXPECT_EQ(Bits(a.min_distance_continuous), Bits(b.min_distance_continuous));
  ExpectBitIdentical(a.controls, b.controls);
  ExpectBitIdentical(a.zeta_gradient, b.zeta_gradient);
  EXPECT_EQ(Bits(a.time_s), Bits(b.time_s));
}

Phi3Record SimpleRecord(int i) {
  Phi3Record record;
  record.r = 20.0 + i / 7.0;
  record.zeta = Eigen::VectorXd::Constant(8, i * 0.1);
  record.value = i * i / 3.0;
  record.status = Phi3Status::kOptimal;
  record.controls = Eigen::VectorXd::LinSpaced(12, -1.0, i);
  record.time_s = 0.001 * i;
  return record;
}

TEST_F(SqliteStoreTest, RoundTripIsBitIdenticalAcrossReopen) {
  const double denormal = std::numeric_limits<double>::denorm_min();
  const double nan = std::bit_cast<double>(uint64_t{0x7ff8000000000123});  // NaN with payload
  std::vector<Phi3Record> records(3);
  records[0].r = 1.0 / 3.0;
  records[0].zeta = Eigen::VectorXd(5);
  records[0].zeta << 1e-300, -0.0, denormal, -denormal, std::numeric_limits<double>::max();
  records[0].value = -0.0;
  records[0].status = Phi3Status::kOptimal;
  records[0].min_distance_grid = 1e-300;
  records[0].min_distance_continuous = denormal;
  records[0].controls = Eigen::VectorXd::LinSpaced(37, -1.0 / 3.0, 2.0 / 7.0);
  records[0].zeta_gradient = Eigen::VectorXd::Constant(1, nan);
  records[0].time_s = 0.1 + 0.2;
  records[1].r = 23.0;  // integral: SQLite stores it as an integer
  records[1].zeta = Eigen::VectorXd::Constant(8, 3.0);
  records[1].value = 0.0;
  records[1].status = Phi3Status::kInfeasible;
  records[1].min_distance_grid = nan;
  records[1].min_distance_continuous = -std::numeric_limits<double>::infinity();
  records[1].time_s = -0.0;  // controls and zeta_gradient empty
  records[2].r = std::numeric_limits<double>::infinity();
  records[2].status = Phi3Status::kFailed;  // every vector empty
  records[2].value = -denormal;

  const std::string path = PathOf("store.db");
  {
    SqliteEvaluationStore store(path, "abc", "test");
    for (size_t i = 0; i < records.size(); ++i) store.Save("k" + std::to_string(i), records[i]);
    EXPECT_EQ(store.Count(), records.size());
  }
  SqliteEvaluationStore store(path, "abc", "test");
  EXPECT_EQ(store.Count(), records.size());
  for (size_t i = 0; i < records.size(); ++i) {
    SCOPED_TRACE("record " + std::to_string(i));
    Phi3Record back;
    ASSERT_TRUE(store.Find("k" + std::to_string(i), &back));
    ExpectBitIdentical(records[i], back);
  }
}

TEST_F(SqliteStoreTest, MissingKeyIsNotFoundAndSaveReplaces) {
  SqliteEvaluationStore store(PathOf("store.db"), "abc", "test");
  Phi3Record record = SimpleRecord(1);
  EXPECT_FALSE(store.Find("absent", &record));
  store.Save("k", SimpleRecord(1));
  EXPECT_FALSE(store.Find("k2", &record));
  EXPECT_FALSE(store.Find("", &record));
  store.Save("k", SimpleRecord(2));
  EXPECT_EQ(store.Count(), 1u);
  ASSERT_TRUE(store.Find("k", &record));
  ExpectBitIdentical(SimpleRecord(2), record);
}

TEST_F(SqliteStoreTest, KeysAreExactBytes) {
  SqliteEvaluationStore store(PathOf("store.db"), "abc", "test");
  const std::string with_nul("a\0b", 3);
  store.Save(with_nul, SimpleRecord(1));
  store.Save("a", SimpleRecord(2));
  Phi3Record back;
  ASSERT_TRUE(store.Find(with_nul, &back));
  ExpectBitIdentical(SimpleRecord(1), back);
  ASSERT_TRUE(store.Find("a", &back));
  ExpectBitIdentical(SimpleRecord(2), back);
  EXPECT_FALSE(store.Find(std::string("a\0", 2), &back));
}

TEST_F(SqliteStoreTest, AnotherFingerprintIsRejectedAndTheRowsSurvive) {
  const std::string path = PathOf("store.db");
  {
    SqliteEvaluationStore store(path, "1111aaaa", "configs/a.yaml");
    store.Save("k", SimpleRecord(3));
  }
  const std::string message =
      InputErrorOf([&] { SqliteEvaluationStore store(path, "2222bbbb", "configs/b.yaml"); });
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("1111aaaa"), std::string::npos) << message;
  EXPECT_NE(message.find("2222bbbb"), std::string::npos) << message;
  EXPECT_NE(message.find("configs/a.yaml"), std::string::npos) << message;
  SqliteEvaluationStore store(path, "1111aaaa", "configs/a.yaml");
  EXPECT_EQ(store.Count(), 1u);
  Phi3Record back;
  ASSERT_TRUE(store.Find("k", &back));
  ExpectBitIdentical(SimpleRecord(3), back);
}

TEST_F(SqliteStoreTest, GarbageFileIsRejectedAndLeftUnchanged) {
  for (const std::string& contents :
       {std::string("hello\n"), std::string(4096, 'x'),
        std::string("SQLite format 3") + '\0' + std::string(5000, '\x7f')}) {
    const std::string path = PathOf("garbage.db");
    {
      std::ofstream out(path, std::ios::binary);
      out << contents;
    }
    const std::string message = InputErrorOf([&] { SqliteEvaluationStore store(path, "a", "d"); });
    EXPECT_NE(message.find("database " + path), std::string::npos) << message;
    EXPECT_NE(message.find("fleetrhc result store"), std::string::npos) << message;
    EXPECT_EQ(ReadBytes(path), contents);
    EXPECT_FALSE(fs::exists(path + "-wal"));
  }
}

TEST_F(SqliteStoreTest, DatabaseOfAnotherToolIsRejectedAndLeftUnchanged) {
  const std::string path = PathOf("other.db");
  ExecSql(path, "CREATE TABLE users(id INTEGER, name TEXT); INSERT INTO users VALUES(1, 'x');");
  const std::string before = ReadBytes(path);
  const std::string message = InputErrorOf([&] { SqliteEvaluationStore store(path, "a", "d"); });
  EXPECT_NE(message.find("database " + path), std::string::npos) << message;
  EXPECT_NE(message.find("of another tool"), std::string::npos) << message;
  EXPECT_NE(message.find("users"), std::string::npos) << message;
  EXPECT_EQ(ReadBytes(path), before);

  // A table named meta is not enough.
  const std::string meta_only = PathOf("meta.db");
  ExecSql(meta_only, "CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT);");
  EXPECT_NE(InputErrorOf([&] {
              SqliteEvaluationStore store(meta_only, "a", "d");
            }).find("of another tool"),
            std::string::npos);
}

TEST_F(SqliteStoreTest, OtherSchemaVersionIsRejected) {
  const std::string path = PathOf("store.db");
  { SqliteEvaluationStore store(path, "a", "d"); }
  ExecSql(path, "UPDATE meta SET value = '1' WHERE key = 'schema_version';");
  const std::string message = InputErrorOf([&] { SqliteEvaluationStore store(path, "a", "d"); });
  EXPECT_NE(message.find("database " + path + ": schema version '1'"), std::string::npos)
      << message;
}

TEST_F(SqliteStoreTest, EmptyFileBecomesAStore) {
  const std::string path = PathOf("empty.db");
  { std::ofstream out(path); }
  {
    SqliteEvaluationStore store(path, "a", "d");
    store.Save("k", SimpleRecord(1));
  }
  SqliteEvaluationStore store(path, "a", "d");
  EXPECT_EQ(store.Count(), 1u);
}

TEST_F(SqliteStoreTest, UnusablePathsAreInputErrors) {
  EXPECT_NE(InputErrorOf([&] {
              SqliteEvaluationStore store(dir_.string(), "a", "d");
            }).find("is a directory"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([&] {
              SqliteEvaluationStore store(PathOf("no/such/dir.db"), "a", "d");
            }).find("cannot open"),
            std::string::npos);
  EXPECT_FALSE(InputErrorOf([&] { SqliteEvaluationStore store("", "a", "d"); }).empty());
}

TEST_F(SqliteStoreTest, CorruptRowNamesThePathAndKey) {
  const std::string path = PathOf("store.db");
  { SqliteEvaluationStore(path, "a", "d").Save("bad key", SimpleRecord(1)); }
  ExecSql(path, "UPDATE evaluations SET zeta = x'00112233445566778899aabbcc';");
  SqliteEvaluationStore store(path, "a", "d");
  Phi3Record back;
  const std::string message = InputErrorOf([&] { store.Find("bad key", &back); });
  EXPECT_NE(message.find("database " + path), std::string::npos) << message;
  EXPECT_NE(message.find("'bad key'"), std::string::npos) << message;
  EXPECT_NE(message.find("zeta"), std::string::npos) << message;
  EXPECT_NE(message.find("13 bytes"), std::string::npos) << message;

  ExecSql(path, "UPDATE evaluations SET zeta = x'', status = 'great';");
  EXPECT_NE(InputErrorOf([&] { store.Find("bad key", &back); }).find("status"), std::string::npos);
  ExecSql(path, "UPDATE evaluations SET status = 'optimal', value = NULL;");
  EXPECT_NE(InputErrorOf([&] { store.Find("bad key", &back); }).find("value"), std::string::npos);
}

TEST_F(SqliteStoreTest, CorruptPagesAreRejected) {
  const std::string path = PathOf("store.db");
  {
    SqliteEvaluationStore store(path, "a", "d");
    for (int i = 0; i < 300; ++i) store.Save("k" + std::to_string(i), SimpleRecord(i));
  }
  ASSERT_FALSE(fs::exists(path + "-wal"));  // checkpointed on close
  std::string bytes = ReadBytes(path);
  ASSERT_GT(bytes.size(), 4u * 4096);
  for (size_t i = 3 * 4096; i < 4 * 4096; ++i) bytes[i] = '\x5a';  // one whole page
  {
    std::ofstream out(path, std::ios::binary);
    out << bytes;
  }
  const std::string message = InputErrorOf([&] { SqliteEvaluationStore store(path, "a", "d"); });
  EXPECT_NE(message.find("database " + path + ": file is corrupt"), std::string::npos) << message;
  EXPECT_EQ(ReadBytes(path), bytes);
}

// Found by fuzz/store_fuzzer: a damaged file whose schema reads as empty. Opening it was an
// uncaught "creating the tables failed: database disk image is malformed" after writing the
// WAL flag into it; it is InputError, and the file is left as it was.
TEST_F(SqliteStoreTest, DamagedFileWithAnEmptySchemaIsRejectedUntouched) {
  const std::string bytes =
      ReadBytes(std::string(FLEETRHC_SOURCE_DIR) + "/tests/io/data/store_fuzz_empty_schema_corrupt.sqlite");
  ASSERT_GT(bytes.size(), 0u);
  const std::string path = PathOf("store.db");
  {
    std::ofstream out(path, std::ios::binary);
    out << bytes;
  }
  const std::string message = InputErrorOf([&] { SqliteEvaluationStore store(path, "fuzz", "d"); });
  EXPECT_NE(message.find("database " + path + ": file is corrupt"), std::string::npos) << message;
  EXPECT_EQ(ReadBytes(path), bytes);
}

TEST_F(SqliteStoreTest, ConcurrentSavesAndFindsKeepEveryRecord) {
  const std::string path = PathOf("store.db");
  constexpr int kThreads = 4, kPerThread = 200;
  {
    SqliteEvaluationStore store(path, "a", "d");
    std::vector<std::thread> threads;
    std::vector<int> mismatches(kThreads, 0);
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        for (int i = 0; i < kPerThread; ++i) {
          const int id = t * kPerThread + i;
          store.Save("k" + std::to_string(id), SimpleRecord(id));
          Phi3Record back;
          if (!store.Find("k" + std::to_string(id), &back) ||
              Bits(back.value) != Bits(SimpleRecord(id).value)) {
            ++mismatches[static_cast<size_t>(t)];
          }
          store.Find("k" + std::to_string((id * 7) % (kThreads * kPerThread)), &back);
        }
      });
    }
    for (std::thread& thread : threads) thread.join();
    for (int t = 0; t < kThreads; ++t) EXPECT_EQ(mismatches[static_cast<size_t>(t)], 0);
  }
  SqliteEvaluationStore store(path, "a", "d");
  EXPECT_EQ(store.Count(), static_cast<size_t>(kThreads * kPerThread));
  for (int id = 0; id < kThreads * kPerThread; ++id) {
    Phi3Record back;
    ASSERT_TRUE(store.Find("k" + std::to_string(id), &back)) << id;
    ExpectBitIdentical(SimpleRecord(id), back);
  }
}

TEST_F(SqliteStoreTest, SavedRecordsSurviveSigkill) {
  const std::string path = PathOf("store.db");
  constexpr int kRecords = 50;
  const pid_t pid = ::fork();
  ASSERT_NE(pid, -1);
  if (pid == 0) {
    // The child never returns into GoogleTest: it saves and kills itself without closing.
    try {
      SqliteEvaluationStore store(path, "a", "d");
      for (int i = 0; i < kRecords; ++i) store.Save("k" + std::to_string(i), SimpleRecord(i));
      std::raise(SIGKILL);
    } catch (...) {
    }
    ::_exit(3);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  EXPECT_TRUE(fs::exists(path + "-wal"));  // killed before it could checkpoint
  SqliteEvaluationStore store(path, "a", "d");
  EXPECT_EQ(store.Count(), static_cast<size_t>(kRecords));
  for (int i = 0; i < kRecords; ++i) {
    Phi3Record back;
    ASSERT_TRUE(store.Find("k" + std::to_string(i), &back)) << i;
    ExpectBitIdentical(SimpleRecord(i), back);
  }
}

TEST(SqliteStoreFingerprintTest, IsFnv1a64InHex) {
  EXPECT_EQ(SqliteEvaluationStore::Fingerprint(""), "cbf29ce484222325");
  EXPECT_EQ(SqliteEvaluationStore::Fingerprint("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(SqliteEvaluationStore::Fingerprint("foobar"), "85944171f73967e8");
  EXPECT_NE(SqliteEvaluationStore::Fingerprint("r: 23"),
            SqliteEvaluationStore::Fingerprint("r: 24"));
}

}  // namespace
}  // namespace fleetrhc
