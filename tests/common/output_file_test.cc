// The output rules of common/output_file.h, each case in a temporary directory (never on the
// machine's own /dev nodes): what a path names decides how it is written, and a failed write
// never leaves anything half-written in place of an earlier file.
#include "fleetrhc/common/output_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/socket.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

namespace fleetrhc {
namespace {

namespace fs = std::filesystem;

class OutputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("fleetrhc_output_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string Read(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  static void Put(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
  // Every entry of the directory: a staging file left behind would show here.
  int Entries() const {
    int n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++n;
    return n;
  }
  static ino_t Inode(const std::string& path) {
    struct stat st{};
    EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
    return st.st_ino;
  }

  fs::path dir_;
};

TEST_F(OutputFileTest, NewFileIsCreatedWithTheWholeContent) {
  std::string error;
  ASSERT_TRUE(WriteOutputFile(Path("new.json"), "{\"a\": 1}\n", &error)) << error;
  EXPECT_EQ(Read(Path("new.json")), "{\"a\": 1}\n");
  EXPECT_EQ(Entries(), 1);
}

TEST_F(OutputFileTest, ExistingFileIsReplacedByANewInodeKeepingItsPermissions) {
  const std::string p = Path("old.json");
  Put(p, "old");
  ASSERT_EQ(::chmod(p.c_str(), 0640), 0);
  const ino_t before = Inode(p);
  std::string error;
  ASSERT_TRUE(WriteOutputFile(p, "new", &error)) << error;
  EXPECT_EQ(Read(p), "new");
  EXPECT_NE(Inode(p), before);  // renamed over, not rewritten in place: atomic for readers
  struct stat st{};
  ASSERT_EQ(::stat(p.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_EQ(Entries(), 1);
}

TEST_F(OutputFileTest, SymbolicLinkIsFollowedAndItsTargetReplaced) {
  Put(Path("target.json"), "old");
  fs::create_symlink("target.json", Path("link.json"));
  std::string error;
  ASSERT_TRUE(WriteOutputFile(Path("link.json"), "new", &error)) << error;
  EXPECT_TRUE(fs::is_symlink(Path("link.json")));
  EXPECT_EQ(Read(Path("target.json")), "new");
  EXPECT_EQ(Entries(), 2);
}

TEST_F(OutputFileTest, RefusesWhatMustNotBeWrittenNamingThePath) {
  fs::create_directories(Path("sub"));
  fs::create_symlink("missing.json", Path("dangling.json"));
  const struct {
    std::string path, says;
  } cases[] = {
      {Path("sub"), "is a directory"},
      {Path("nowhere/out.json"), "does not exist"},
      {Path("dangling.json"), "symbolic link to a missing file"},
      {"", "empty"},
  };
  for (const auto& c : cases) {
    OutputTarget target;
    std::string error;
    EXPECT_FALSE(ResolveOutput(c.path, &target, &error)) << c.path;
    EXPECT_NE(error.find(c.says), std::string::npos) << error;
    if (!c.path.empty()) {
      EXPECT_NE(error.find(c.path), std::string::npos) << error;
    }
    EXPECT_FALSE(WriteOutputFile(c.path, "x", &error)) << c.path;
  }
  EXPECT_TRUE(fs::is_directory(Path("sub")));
  EXPECT_FALSE(fs::exists(Path("nowhere")));
  EXPECT_FALSE(fs::exists(Path("missing.json")));
}

TEST_F(OutputFileTest, FifoIsWrittenInPlaceAndStaysAFifo) {
  const std::string p = Path("pipe");
  ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
  OutputTarget target;
  std::string error;
  ASSERT_TRUE(ResolveOutput(p, &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputKind::kStream);
  EXPECT_FALSE(AcceptsCheckpoints(p));  // a stream gets the final result once
  std::string received;
  std::thread reader([&] { received = Read(p); });
  const bool ok = WriteOutputFile(p, "through the pipe", &error);
  if (!ok) ::close(::open(p.c_str(), O_WRONLY));  // release the reader: no hang on failure
  reader.join();
  ASSERT_TRUE(ok) << error;
  EXPECT_EQ(received, "through the pipe");
  struct stat st{};
  ASSERT_EQ(::lstat(p.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

// A character device of our own (the null device, made in the temporary directory): written
// in place, never replaced by a regular file. Needs the right to mknod (root, as in CI).
TEST_F(OutputFileTest, CharacterDeviceIsWrittenInPlaceNotReplaced) {
  const std::string p = Path("null");
  if (::mknod(p.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) {
    GTEST_SKIP() << "mknod not permitted here";
  }
  std::string error;
  ASSERT_TRUE(WriteOutputFile(p, "discarded", &error)) << error;
  struct stat st{};
  ASSERT_EQ(::lstat(p.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_EQ(st.st_rdev, makedev(1, 3));
  EXPECT_EQ(Entries(), 1);
}

// /proc/self/fd/N (like /dev/stdout) names a descriptor of the process: written through it,
// never created or renamed over.
TEST_F(OutputFileTest, ProcessDescriptorPathIsWrittenThroughTheDescriptor) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const std::string p = "/proc/self/fd/" + std::to_string(fds[1]);
  std::string error;
  ASSERT_TRUE(WriteOutputFile(p, "via the descriptor", &error)) << error;
  ::close(fds[1]);
  char buffer[64] = {};
  const ssize_t n = ::read(fds[0], buffer, sizeof(buffer) - 1);
  ::close(fds[0]);
  EXPECT_EQ(std::string(buffer, n > 0 ? n : 0), "via the descriptor");
  OutputTarget target;
  EXPECT_FALSE(ResolveOutput("/proc/self/fd/987654", &target, &error));  // never created
  EXPECT_NE(error.find("names no open descriptor"), std::string::npos) << error;
}

// The rule for descriptors' names: a regular file behind /proc/self/fd/N (or a link to it, as
// `ln -s /dev/stdout out.json` would be) is written through the descriptor, after what it
// holds, and keeps its inode: never renamed over.
TEST_F(OutputFileTest, DescriptorAliasOfAFileAppendsAndKeepsItsInode) {
  const std::string file = Path("log.txt");
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::write(fd, "printed;", 8), 8);
  const ino_t inode = Inode(file);
  const std::string alias = "/proc/self/fd/" + std::to_string(fd);
  OutputTarget target;
  std::string error;
  ASSERT_TRUE(ResolveOutput(alias, &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputKind::kStream);
  ASSERT_TRUE(WriteOutputFile(alias, "data;", &error)) << error;
  fs::create_symlink(alias, Path("out.json"));
  ASSERT_TRUE(ResolveOutput(Path("out.json"), &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputKind::kStream) << "a link through a descriptor's name";
  ASSERT_TRUE(WriteOutputFile(Path("out.json"), "more;", &error)) << error;
  ::close(fd);
  EXPECT_EQ(Read(file), "printed;data;more;");
  EXPECT_EQ(Inode(file), inode);
  EXPECT_TRUE(fs::is_symlink(Path("out.json")));
  EXPECT_EQ(Entries(), 2);
}

TEST_F(OutputFileTest, StandardOutputNamesAreStandardOutput) {
  for (const std::string& name : {std::string("-"), std::string("/dev/stdout"),
                                  std::string("/proc/self/fd/1"), std::string("/dev/fd/1")}) {
    OutputTarget target;
    std::string error;
    ASSERT_TRUE(ResolveOutput(name, &target, &error)) << name << ": " << error;
    EXPECT_EQ(target.kind, OutputKind::kStandardOutput) << name;
  }
  fs::create_symlink("/dev/stdout", Path("stdout.json"));
  OutputTarget target;
  std::string error;
  ASSERT_TRUE(ResolveOutput(Path("stdout.json"), &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputKind::kStandardOutput);
}

TEST_F(OutputFileTest, SocketIsRefused) {
  const std::string p = Path("sock");
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  ASSERT_LT(p.size(), sizeof(address.sun_path));
  std::strncpy(address.sun_path, p.c_str(), sizeof(address.sun_path) - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  OutputTarget target;
  std::string error;
  EXPECT_FALSE(ResolveOutput(p, &target, &error));
  EXPECT_NE(error.find("is a socket"), std::string::npos) << error;
  ::close(fd);
}

// A write that fails part-way (the file-size limit stands in for a full disk) reports the
// system's reason, leaves the earlier file as it was and no staging file behind.
TEST_F(OutputFileTest, FailedWriteLeavesTheEarlierFileIntact) {
  const std::string p = Path("result.json");
  Put(p, "the earlier good result");
  struct rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  struct sigaction ignore{}, previous{};
  ignore.sa_handler = SIG_IGN;
  ASSERT_EQ(::sigaction(SIGXFSZ, &ignore, &previous), 0);
  struct rlimit small = saved;
  small.rlim_cur = 16;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  const bool ok = WriteOutputFile(p, std::string(4096, 'x'), &error);
  ::setrlimit(RLIMIT_FSIZE, &saved);
  ::sigaction(SIGXFSZ, &previous, nullptr);
  EXPECT_FALSE(ok);
  EXPECT_NE(error.find(p), std::string::npos) << error;
  EXPECT_NE(error.find("too large"), std::string::npos) << error;  // EFBIG's message
  EXPECT_EQ(Read(p), "the earlier good result");
  EXPECT_EQ(Entries(), 1);
}

TEST_F(OutputFileTest, StagedOutputReplacesOnlyOnCommit) {
  const std::string p = Path("animation.gif");
  Put(p, "old animation");
  {
    StagedOutput staged;
    std::string error;
    ASSERT_TRUE(staged.Open(p, &error)) << error;
    EXPECT_NE(staged.staging_path(), p);
    EXPECT_EQ(fs::path(staged.staging_path()).extension(), ".gif");  // the encoder's format
    EXPECT_EQ(fs::path(staged.staging_path()).parent_path(), dir_);  // rename stays atomic
    Put(staged.staging_path(), "half an animation");
  }  // abandoned, e.g. the encoder failed
  EXPECT_EQ(Read(p), "old animation");
  EXPECT_EQ(Entries(), 1);
  StagedOutput staged;
  std::string error;
  ASSERT_TRUE(staged.Open(p, &error)) << error;
  Put(staged.staging_path(), "new animation");
  ASSERT_TRUE(staged.Commit(&error)) << error;
  EXPECT_EQ(Read(p), "new animation");
  EXPECT_EQ(Entries(), 1);
  StagedOutput to_stdout;
  EXPECT_FALSE(to_stdout.Open("-", &error));
}

TEST_F(OutputFileTest, DashIsStandardOutputAndTakesNoCheckpoints) {
  OutputTarget target;
  std::string error;
  ASSERT_TRUE(ResolveOutput("-", &target, &error)) << error;
  EXPECT_EQ(target.kind, OutputKind::kStandardOutput);
  EXPECT_FALSE(AcceptsCheckpoints("-"));
  EXPECT_TRUE(AcceptsCheckpoints(Path("a.json")));
  EXPECT_FALSE(fs::exists(fs::current_path() / "-"));
}

}  // namespace
}  // namespace fleetrhc
