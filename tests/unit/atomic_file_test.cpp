// Outputs appear whole or not at all: failed, abandoned and interrupted writes leave neither a
// partial file nor a temporary behind, and never clobber an existing good file.
#include "probe/core/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include "probe/core/error.h"
#include "probe/core/image_io.h"
#include "support/synthetic.h"
#include "support/temp_dir.h"

namespace probe {
namespace {

using test::TempDir;

TEST(AtomicFile, CommitReplacesTheTargetAndLeavesNoTemporary) {
  TempDir dir;
  test::writeBytes(dir / "out.txt", "old");
  {
    AtomicFile file(dir / "out.txt");
    EXPECT_EQ(file.tempPath().parent_path(), dir.path()) << "beside the target";
    test::writeBytes(file.tempPath(), "new");
    EXPECT_EQ(test::readBytes(dir / "out.txt"), "old") << "target untouched until commit";
    file.commit();
  }
  EXPECT_EQ(test::readBytes(dir / "out.txt"), "new");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.txt"});
}

TEST(AtomicFile, AbandonedWriteRemovesTheTemporaryAndKeepsTheOldFile) {
  TempDir dir;
  test::writeBytes(dir / "out.txt", "old");
  {
    AtomicFile file(dir / "out.txt");
    test::writeBytes(file.tempPath(), "half-writ");
  }  // no commit: as when an exception unwinds
  EXPECT_EQ(test::readBytes(dir / "out.txt"), "old");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.txt"});
}

TEST(AtomicFile, FailedRenameThrowsAndCleansUp) {
  TempDir dir;
  std::filesystem::create_directories(dir / "taken.exr" / "inside");  // a non-empty directory
  try {
    writeImage(dir / "taken.exr", test::randomImage(8, 8, 3, 1));
    FAIL() << "wrote over a directory";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("taken.exr"), std::string::npos) << e.what();
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"taken.exr"}) << "no temporary left";
  EXPECT_TRUE(std::filesystem::is_directory(dir / "taken.exr" / "inside"));
}

TEST(AtomicFile, UnwritableFolderGivesOneErrorAndNoFile) {
  TempDir dir;
  try {
    writeImage(dir / "missing" / "out.exr", test::randomImage(8, 8, 3, 1));
    FAIL() << "wrote into a folder that does not exist";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind((dir / "missing" / "out.exr").string() + ": ", 0), 0u) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_TRUE(dir.entries().empty());
}

TEST(AtomicFile, FailedImageWriteKeepsTheExistingGoodFile) {
  TempDir dir;
  writeImage(dir / "good.exr", test::randomImage(8, 8, 3, 1));
  const std::string before = test::readBytes(dir / "good.exr");
  WriteOptions bad;
  bad.exrCompression = "nonsense";
  EXPECT_THROW(writeImage(dir / "good.exr", test::randomImage(16, 16, 3, 2), bad), Error);
  EXPECT_EQ(test::readBytes(dir / "good.exr"), before);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"good.exr"});
}

TEST(AtomicFile, InterruptedProcessLeavesNoPartialFile) {
  TempDir dir;
  test::writeBytes(dir / "out.exr", "old");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    AtomicFile file(dir / "out.exr");
    test::writeBytes(file.tempPath(), "partial");
    std::raise(SIGTERM);  // killed mid-write
    _exit(0);             // not reached
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child should die of SIGTERM";
  EXPECT_EQ(WTERMSIG(status), SIGTERM) << "the handler re-raises the signal";
  EXPECT_EQ(test::readBytes(dir / "out.exr"), "old");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.exr"}) << "temporary removed";
}

}  // namespace
}  // namespace probe
