// The output rule (storage/output_files.h): what a plan refuses, and how files are written
// together. Quick tier.
#include "storage/output_files.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace autogyro::storage {
namespace {

namespace fs = std::filesystem;

std::string fresh(const std::string& name) {
  const fs::path path = fs::path(::testing::TempDir()) / ("output-files-" + name);
  fs::remove_all(path);
  fs::create_directories(path);
  return path.string();
}

void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The message of the plan's refusal ("" when it passes).
std::string refusal(const OutputPlan& plan) {
  try {
    plan.check();
  } catch (const OutputRefused& error) {
    return error.what();
  }
  return "";
}

// Only the files the test made: no temporary file is left behind.
std::size_t entries(const std::string& dir) {
  std::size_t count = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++count;
  return count;
}

TEST(OutputPlan, RefusesAnInputByIdentityAndByCanonicalPath) {
  const std::string dir = fresh("inputs");
  write(dir + "/S.toml", "name = \"s\"\n");
  fs::create_hard_link(dir + "/S.toml", dir + "/hard.html");
  fs::create_symlink("S.toml", dir + "/link.html");
  fs::create_directories(dir + "/sub");
  for (const std::string& output : {dir + "/S.toml", dir + "/hard.html", dir + "/link.html", dir + "/sub/../S.toml",
                                    dir + "/./S.toml"}) {
    OutputPlan plan;
    plan.input("the scenario file", dir + "/S.toml");
    plan.page("--report", output);
    const std::string message = refusal(plan);
    EXPECT_NE(message.find("--report '" + output + "' is the scenario file"), std::string::npos) << output << ": " << message;
    EXPECT_NE(message.find("refusing to overwrite it"), std::string::npos) << message;
  }
  OutputPlan fine;
  fine.input("the scenario file", dir + "/S.toml");
  fine.page("--report", dir + "/page.html");
  EXPECT_EQ(refusal(fine), "");
  EXPECT_EQ(read(dir + "/S.toml"), "name = \"s\"\n");
}

TEST(OutputPlan, RefusesTheDatabaseAndItsCompanionFiles) {
  const std::string dir = fresh("database");
  write(dir + "/R.db", "x");
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    OutputPlan plan;
    plan.database("--db", dir + "/R.db");
    plan.file("--csv", dir + "/R.db" + suffix);
    EXPECT_NE(refusal(plan).find("is the results database file '" + dir + "/R.db" + suffix + "'"), std::string::npos)
        << suffix;
  }
  // A database that is one of the inputs.
  OutputPlan plan;
  plan.input("the job spec", dir + "/R.db");
  plan.database("--db", dir + "/R.db");
  EXPECT_NE(refusal(plan).find("--db '" + dir + "/R.db' is the job spec"), std::string::npos);
}

TEST(OutputPlan, RefusesTwoOutputsThatAreOneFile) {
  const std::string dir = fresh("twice");
  OutputPlan plan;
  plan.file("--csv", dir + "/x.csv");
  plan.file("--json", dir + "/./x.csv");  // not created yet: by canonical path
  EXPECT_NE(refusal(plan).find("--json '" + dir + "/./x.csv' is also the output of --csv"), std::string::npos);
  OutputPlan folder;
  folder.folder("--out", dir + "/D", {"timeseries.csv", "metrics.json"});
  folder.page("--report", dir + "/D/metrics.json");
  EXPECT_NE(refusal(folder).find("is also the output of --out"), std::string::npos);
}

TEST(OutputPlan, RefusesADirectoryAndAPathUnderAFile) {
  const std::string dir = fresh("directory");
  write(dir + "/file", "keep");
  OutputPlan directory;
  directory.page("--out", dir);
  EXPECT_NE(refusal(directory).find("is a directory"), std::string::npos);
  OutputPlan under;
  under.file("--csv", dir + "/file/x.csv");
  EXPECT_NE(refusal(under).find("'" + dir + "/file' is not a directory"), std::string::npos);
  OutputPlan folder;
  folder.folder("--out", dir + "/file", {"timeseries.csv"});
  EXPECT_NE(refusal(folder).find("is a file, not a folder"), std::string::npos);
  EXPECT_EQ(read(dir + "/file"), "keep");
  // A folder that does not exist: a typo, unless the option creates it.
  OutputPlan missing;
  missing.file("--csv", dir + "/typo/x.csv");
  EXPECT_NE(refusal(missing).find("its folder '" + dir + "/typo' does not exist"), std::string::npos) << refusal(missing);
  OutputPlan created;
  created.page("--report", dir + "/new/page.html", OutputPlan::Folder::kCreate);
  EXPECT_EQ(refusal(created), "");
  EXPECT_FALSE(fs::exists(dir + "/new")) << "a check creates nothing";
}

TEST(OutputPlan, APagesTablesArePlannedWithIt) {
  const std::string dir = fresh("tables");
  write(dir + "/R.db", "x");
  // An input named like one of the page's tables.
  OutputPlan named;
  named.input("the suite file", dir + "/page-suite.csv");
  named.page("--out", dir + "/page.html");
  EXPECT_NE(refusal(named).find("its tables are written beside it as"), std::string::npos);
  // An existing table name that is the database under another name, or a directory.
  fs::create_symlink("R.db", dir + "/page-runs.csv");
  OutputPlan linked;
  linked.database("--db", dir + "/R.db");
  linked.page("--out", dir + "/page.html");
  EXPECT_NE(refusal(linked).find("is --db '" + dir + "/R.db' under another name"), std::string::npos);
  fs::remove(dir + "/page-runs.csv");
  fs::create_directory(dir + "/page-kpi.csv");
  EXPECT_NE(refusal(linked).find("page-kpi.csv' is a directory"), std::string::npos);
  fs::remove(dir + "/page-kpi.csv");
  EXPECT_EQ(refusal(linked), "");
  // Two pages whose tables share names.
  OutputPlan two;
  two.page("--out", dir + "/page.html");
  two.page("--report", dir + "/page.htm");
  EXPECT_NE(refusal(two).find("writes its tables under the same names"), std::string::npos);
}

TEST(OutputFiles, StagedFilesAppearTogetherAtCommitAndNotAtAllOnFailure) {
  const std::string dir = fresh("together");
  write(dir + "/a.csv", "old a");
  write(dir + "/b.csv", "old b");
  {
    OutputFiles files;
    files.add_text("--a", dir + "/a.csv", "new a");
    files.add_text("--b", dir + "/b.csv", "new b");
    EXPECT_EQ(read(dir + "/a.csv"), "old a");  // staged, not yet in place
    EXPECT_THROW(files.add("--c", dir + "/c.csv", [](std::ostream& out) {
      out << "half";
      throw std::runtime_error("the database went away");
    }),
                 std::runtime_error);
  }  // destroyed without commit
  EXPECT_EQ(read(dir + "/a.csv"), "old a");
  EXPECT_EQ(read(dir + "/b.csv"), "old b");
  EXPECT_FALSE(fs::exists(dir + "/c.csv"));
  EXPECT_EQ(entries(dir), 2u) << "a temporary file was left behind";

  OutputFiles files;
  files.add_text("--a", dir + "/a.csv", "new a");
  files.add_text("--c", dir + "/sub/c.csv", "new c");  // its folder is created
  files.commit();
  EXPECT_EQ(read(dir + "/a.csv"), "new a");
  EXPECT_EQ(read(dir + "/sub/c.csv"), "new c");
  EXPECT_EQ(entries(dir), 3u);
}

TEST(OutputFiles, ALinkIsWrittenThroughAndKeepsItsTargetsModeAndAFifoIsWrittenDirectly) {
  const std::string dir = fresh("links");
  write(dir + "/target.csv", "old");
  ::chmod((dir + "/target.csv").c_str(), 0640);
  fs::create_symlink("target.csv", dir + "/link.csv");
  write_output_file("--csv", dir + "/link.csv", [](std::ostream& out) { out << "new"; });
  EXPECT_TRUE(fs::is_symlink(dir + "/link.csv"));
  EXPECT_EQ(read(dir + "/target.csv"), "new");
  struct stat info {};
  ASSERT_EQ(::stat((dir + "/target.csv").c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0640u);

  const std::string fifo = dir + "/pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  const pid_t reader = ::fork();
  if (reader == 0) {
    const std::string text = read(fifo);
    _exit(text == "through the pipe" ? 0 : 1);
  }
  write_output_file("--csv", fifo, [](std::ostream& out) { out << "through the pipe"; });
  int status = 0;
  ::waitpid(reader, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_THROW(write_output_file("--csv", dir, [](std::ostream& out) { out << "x"; }), OutputRefused);
}

// A child writes a file larger than its file-size limit (RLIMIT_FSIZE: what a full disk does to
// a write) over a whole one; `die` leaves SIGXFSZ at its default, so the child is killed mid-write.
int write_past_the_limit(const std::string& path, bool die) {
  const pid_t child = ::fork();
  if (child == 0) {
    ::signal(SIGXFSZ, die ? SIG_DFL : SIG_IGN);
    const rlimit limit{64 * 1024, 64 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    try {
      write_output_file("--out", path, [](std::ostream& out) {
        const std::string line(1000, 'n');
        for (int k = 0; k < 1000; ++k) out << line << "\n";
      });
    } catch (const OutputRefused&) {
      _exit(2);
    }
    _exit(0);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  return status;
}

TEST(OutputFiles, AFullDiskOrAKillMidWriteLeavesThePreviousFileWhole) {
  const std::string dir = fresh("full");
  const std::string page = dir + "/page.html";
  const std::string whole(100000, 'o');
  write(page, whole);
  const int refused = write_past_the_limit(page, false);
  EXPECT_TRUE(WIFEXITED(refused) && WEXITSTATUS(refused) == 2) << "the write should fail and say so";
  EXPECT_EQ(read(page), whole);
  EXPECT_EQ(entries(dir), 1u) << "a failed write left its temporary file";
  const int killed = write_past_the_limit(page, true);
  EXPECT_TRUE(WIFSIGNALED(killed) && WTERMSIG(killed) == SIGXFSZ);
  EXPECT_EQ(read(page), whole);
}

}  // namespace
}  // namespace autogyro::storage
