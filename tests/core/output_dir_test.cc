// SPDX-License-Identifier: MIT
// StagingDir is all-or-nothing: an uncommitted run leaves nothing behind, an
// existing output is refused, Commit() moves the whole tree into place.
#include "core/output_dir.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "core/error.h"
#include "tests/testutil/testutil.h"

namespace irtrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Every entry directly under `dir`, so a test can assert that nothing
// (no *.partial-*, no *.tmp-*) was left beside the output.
std::vector<std::string> Entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(StagingDir, LeavesNothingBehindWhenNotCommitted) {
  const testutil::TempDir tmp;
  const fs::path out = tmp.path() / "run";
  {
    StagingDir staging(out);
    EXPECT_NE(staging.path(), out);
    EXPECT_EQ(staging.final_path(), out);
    EXPECT_EQ(staging.path().parent_path(), out.parent_path());  // same filesystem: rename works
    fs::create_directories(staging.path() / "truth");
    std::ofstream(staging.path() / "truth" / "trajectory.csv") << "t_s\n0\n";
    EXPECT_FALSE(fs::exists(out));
  }  // e.g. an exception unwound the command before Commit()
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(Entries(tmp.path()).empty());
}

TEST(StagingDir, LeavesNoParentDirectoriesItCreated) {
  const testutil::TempDir tmp;
  const fs::path out = tmp.path() / "a" / "b" / "run";
  {
    StagingDir staging(out);
    EXPECT_TRUE(fs::is_directory(staging.path()));
  }
  EXPECT_TRUE(Entries(tmp.path()).empty()) << "created parents were left behind";
  // A parent that existed before is kept (with what else is in it).
  fs::create_directories(tmp.path() / "keep");
  std::ofstream(tmp.path() / "keep" / "other.txt") << "x";
  { StagingDir staging(tmp.path() / "keep" / "new" / "run"); }
  EXPECT_EQ(Entries(tmp.path() / "keep"), std::vector<std::string>{"other.txt"});
}

TEST(StagingDir, CommitRenamesTheWholeTree) {
  const testutil::TempDir tmp;
  const fs::path out = tmp.path() / "nested" / "run";
  {
    StagingDir staging(out);
    fs::create_directories(staging.path() / "sat1");
    WriteFileAtomically(staging.path() / "sat1" / "track.csv", "frame\n0\n");
    staging.Commit();
    EXPECT_FALSE(fs::exists(staging.path()));
  }  // the destructor after Commit() must not remove the result
  EXPECT_EQ(ReadFile(out / "sat1" / "track.csv"), "frame\n0\n");
  EXPECT_EQ(Entries(tmp.path() / "nested"), std::vector<std::string>{"run"});
}

TEST(StagingDir, RefusesAnExistingOutput) {
  const testutil::TempDir tmp;
  const fs::path out = tmp.path() / "run";
  fs::create_directories(out);
  std::ofstream(out / "precious.txt") << "keep me";
  try {
    StagingDir staging(out);
    FAIL() << "an existing output directory was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(out.string()));
    EXPECT_THAT(e.what(), HasSubstr("already exists"));
  }
  EXPECT_EQ(ReadFile(out / "precious.txt"), "keep me");
  EXPECT_EQ(Entries(tmp.path()), std::vector<std::string>{"run"});
  // A plain file in the way is refused too.
  std::ofstream(tmp.path() / "file") << "x";
  EXPECT_THROW(StagingDir(tmp.path() / "file"), InputError);
}

TEST(StagingDir, OverwriteReplacesOnlyOnCommit) {
  const testutil::TempDir tmp;
  const fs::path out = tmp.path() / "run";
  fs::create_directories(out);
  std::ofstream(out / "old.txt") << "old";
  {
    StagingDir staging(out, /*overwrite=*/true);
    std::ofstream(staging.path() / "new.txt") << "new";
  }  // not committed: the old output is untouched
  EXPECT_EQ(Entries(out), std::vector<std::string>{"old.txt"});
  {
    StagingDir staging(out, /*overwrite=*/true);
    std::ofstream(staging.path() / "new.txt") << "new";
    staging.Commit();
  }
  EXPECT_EQ(Entries(out), std::vector<std::string>{"new.txt"});
}

TEST(StagingDir, EmptyPathIsAnInputError) { EXPECT_THROW(StagingDir(""), InputError); }

TEST(WriteFileAtomically, WritesAndLeavesNoTemporary) {
  const testutil::TempDir tmp;
  WriteFileAtomically(tmp.path() / "a.txt", "first");
  WriteFileAtomically(tmp.path() / "a.txt", "second");  // replaces
  EXPECT_EQ(ReadFile(tmp.path() / "a.txt"), "second");
  EXPECT_EQ(Entries(tmp.path()), std::vector<std::string>{"a.txt"});
  EXPECT_THROW(WriteFileAtomically(tmp.path() / "no_dir" / "a.txt", "x"), InputError);
}

TEST(ReadFile, NamesAMissingFile) {
  const testutil::TempDir tmp;
  try {
    ReadFile(tmp.path() / "missing.txt");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.txt"));
  }
}

}  // namespace
}  // namespace irtrack
