// Atomic outputs and output directories.
#include <gmock/gmock.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "test_support.h"

namespace fingertrack::core {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

size_t entries(const std::string& dir) {
  return size_t(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(AtomicOutput, TempBesideTheFinalNameAndRenamedOnCommit) {
  TempDir dir;
  const std::string path = dir.file("out.csv");
  {
    AtomicOutput out(path);
    EXPECT_EQ(out.final_path(), path);
    EXPECT_EQ(fs::path(out.temp_path()).parent_path(), fs::path(dir.path()));
    EXPECT_NE(out.temp_path(), path);
    std::ofstream(out.temp_path()) << "a,b\n";
    EXPECT_FALSE(fs::exists(path));
    out.commit();
    EXPECT_FALSE(fs::exists(out.temp_path()));
  }
  EXPECT_EQ(read_text_file(path), "a,b\n");
  EXPECT_EQ(entries(dir.path()), 1u);
}

TEST(AtomicOutput, AbandonedOutputLeavesNoFile) {
  TempDir dir;
  write_text_file_atomic(dir.file("keep.txt"), "old");
  {
    AtomicOutput out(dir.file("keep.txt"));
    std::ofstream(out.temp_path()) << "half writ";
    // no commit: as if the command failed
  }
  EXPECT_EQ(read_text_file(dir.file("keep.txt")), "old");
  EXPECT_EQ(entries(dir.path()), 1u);
}

TEST(AtomicOutput, FailedCommitIsAnInputError) {
  TempDir dir;
  fs::create_directories(dir.file("occupied"));
  std::ofstream(dir.file("occupied/x")) << "x";
  AtomicOutput out(dir.file("occupied"));
  std::ofstream(out.temp_path()) << "data";
  try {
    out.commit();
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(dir.file("occupied")));
  }
}

TEST(WriteTextFileAtomic, ReplacesAndReportsErrors) {
  TempDir dir;
  const std::string path = dir.file("a.txt");
  write_text_file_atomic(path, "one");
  write_text_file_atomic(path, std::string("two\0three", 9));
  EXPECT_EQ(read_text_file(path), std::string("two\0three", 9));
  try {
    write_text_file_atomic(dir.file("missing/a.txt"), "x");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(dir.file("missing/a.txt")));
    EXPECT_THAT(e.what(), HasSubstr("cannot open for writing"));
  }
  EXPECT_EQ(entries(dir.path()), 1u);
}

TEST(ReadTextFile, MissingFileNamesIt) {
  TempDir dir;
  try {
    read_text_file(dir.file("nope.toml"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), dir.file("nope.toml"));
    EXPECT_THAT(e.what(), HasSubstr("cannot open"));
  }
}

TEST(ReadTextFile, DevicesAndDirectoriesAreRefused) {
  TempDir dir;
  for (const std::string& p : {std::string("/dev/zero"), dir.path()}) {
    try {
      read_text_file(p);
      ADD_FAILURE() << p;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("is not a regular file")) << p;
    }
  }
}

TEST(SamePath, ResolvesDotsAndMissingFiles) {
  TempDir dir;
  EXPECT_TRUE(same_path(dir.file("a.h5"), dir.path() + "/sub/../a.h5"));
  EXPECT_TRUE(same_path(dir.file("a.h5"), dir.path() + "/./a.h5"));
  EXPECT_FALSE(same_path(dir.file("a.h5"), dir.file("b.h5")));
  write_text_file_atomic(dir.file("a.h5"), "");
  fs::create_symlink(dir.file("a.h5"), dir.file("link.h5"));
  EXPECT_TRUE(same_path(dir.file("link.h5"), dir.file("a.h5")));
}

TEST(PrepareOutputDir, CreatesAcceptsEmptyRefusesFullUnlessForced) {
  TempDir dir;
  const std::string out = dir.file("run/a/b");
  prepare_output_dir(out, false);  // created, with parents
  EXPECT_TRUE(fs::is_directory(out));
  prepare_output_dir(out, false);  // existing and empty: fine
  std::ofstream(out + "/model.pt") << "x";
  try {
    prepare_output_dir(out, false);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), out);
    EXPECT_THAT(e.what(), HasSubstr("--force"));
  }
  EXPECT_NO_THROW(prepare_output_dir(out, true));
  EXPECT_TRUE(fs::exists(out + "/model.pt"));  // force does not delete anything
  std::ofstream(dir.file("plain")) << "x";
  EXPECT_THROW(prepare_output_dir(dir.file("plain"), true), InputError);
}

TEST(CheckOutputFile, RefusesExistingDirectoriesAndMissingFolders) {
  TempDir dir;
  EXPECT_NO_THROW(check_output_file(dir.file("new.h5"), false));
  write_text_file_atomic(dir.file("old.h5"), "x");
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(message([&] { check_output_file(dir.file("old.h5"), false); }), HasSubstr("exists already"));
  EXPECT_NO_THROW(check_output_file(dir.file("old.h5"), true));
  EXPECT_THAT(message([&] { check_output_file(dir.path(), true); }), HasSubstr("is a directory"));
  EXPECT_THAT(message([&] { check_output_file(dir.file("no/x.h5"), true); }), HasSubstr("does not exist"));
  // A file where its folder should be; a folder nothing can be created in (checked before
  // the work; /proc refuses new files even for root, whom permission bits do not stop).
  EXPECT_THAT(message([&] { check_output_file(dir.file("old.h5/x.h5"), true); }),
              HasSubstr("its folder " + dir.file("old.h5") + " is a file"));
  EXPECT_THAT(message([&] { check_output_file("/proc/x.pt", false); }), HasSubstr("cannot write in its folder /proc: "));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);  // no probe left behind
}

TEST(PathExists, FilesAndDirectories) {
  TempDir dir;
  EXPECT_TRUE(path_exists(dir.path()));
  EXPECT_FALSE(path_exists(dir.file("x")));
  write_text_file_atomic(dir.file("x"), "");
  EXPECT_TRUE(path_exists(dir.file("x")));
}

}  // namespace
}  // namespace fingertrack::core
