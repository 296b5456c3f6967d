#include "fingertrack/learn/plot.h"

#include <gtest/gtest.h>

#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::TempDir;

const char* kLog =
    "epoch,train_loss,val_loss,val_rmse_m,val_rmse_cm,lr,seconds\n"
    "1,0.5,0.6,0.02,2.0,0.001,1.0\n"
    "2,0.3,0.4,0.015,1.5,0.001,1.0\n"
    "3,0.2,0.35,0.012,1.2,0.0005,1.0\n";

TEST(Plot, WritesAPngFromATrainingLog) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("log.csv"), kLog);
  OutputOptions o;
  ASSERT_TRUE(core::path_exists(default_plot_script()));
  EXPECT_TRUE(plot_training_curve(o, dir.file("log.csv"), dir.file("curve.png"), "test"));
  const std::string png = core::read_text_file(dir.file("curve.png"));
  EXPECT_EQ(png.substr(0, 4), "\x89PNG");
}

TEST(Plot, FailsSoftWithoutPythonOrWithABadLog) {
  TempDir dir;
  core::write_text_file_atomic(dir.file("log.csv"), kLog);
  const core::LogLevel level = core::log_level();
  core::set_log_level(core::LogLevel::kError);  // the warnings are expected
  OutputOptions o;
  o.python = "/nonexistent/python3";
  EXPECT_FALSE(plot_training_curve(o, dir.file("log.csv"), dir.file("a.png"), "t"));
  o = OutputOptions();
  core::write_text_file_atomic(dir.file("bad.csv"), "epoch\n");
  EXPECT_FALSE(plot_training_curve(o, dir.file("bad.csv"), dir.file("b.png"), "t"));
  o.plot_script = dir.file("missing.py");
  EXPECT_FALSE(plot_training_curve(o, dir.file("log.csv"), dir.file("c.png"), "t"));
  core::set_log_level(level);
  for (const char* f : {"a.png", "b.png", "c.png"}) EXPECT_FALSE(core::path_exists(dir.file(f))) << f;
}

TEST(Plot, DefaultConfigExists) { EXPECT_TRUE(core::path_exists(default_train_config())); }

}  // namespace
}  // namespace fingertrack::learn
