#include "storage/database.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <cstring>
#include <fstream>

namespace autogyro::storage {
namespace {

std::filesystem::path temporary_path(const std::string& name) {
  auto path = std::filesystem::temp_directory_path() / ("autogyro-test-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove(path);
  std::filesystem::remove(path.string() + "-wal");
  std::filesystem::remove(path.string() + "-shm");
  return path;
}

TEST(Database, OpensWithWalAndNormalSynchronous) {
  const auto path = temporary_path("pragmas.db");
  Database database(path.string());
  EXPECT_EQ(database.pragma_text("journal_mode"), "wal");
  EXPECT_EQ(database.pragma_text("synchronous"), "1");  // NORMAL
  EXPECT_EQ(database.pragma_text("foreign_keys"), "1");
}

TEST(Database, MigratesOnceAndKeepsData) {
  const auto path = temporary_path("migrate.db");
  const std::vector<std::string> migrations = {
      "CREATE TABLE item(id INTEGER PRIMARY KEY, name TEXT NOT NULL) STRICT",
      "ALTER TABLE item ADD COLUMN weight REAL",
  };
  {
    Database database(path.string());
    database.migrate({migrations[0]});
    EXPECT_EQ(database.user_version(), 1);
    Statement insert(database, "INSERT INTO item(name) VALUES (?)");
    insert.bind(1, std::string_view("rotor")).run();
  }
  Database database(path.string());
  database.migrate(migrations);
  EXPECT_EQ(database.user_version(), 2);
  Statement select(database, "SELECT name, weight FROM item");
  ASSERT_TRUE(select.step());
  EXPECT_EQ(select.column_text(0), "rotor");
  EXPECT_TRUE(select.column_is_null(1));
}

TEST(Database, RefusesANewerSchema) {
  const auto path = temporary_path("newer.db");
  Database database(path.string());
  database.execute("PRAGMA user_version=7");
  EXPECT_THROW(database.migrate({"CREATE TABLE a(x)"}), StorageError);
}

TEST(Database, TransactionRollsBackUnlessCommitted) {
  Database database(":memory:");
  database.execute("CREATE TABLE t(x INTEGER)");
  {
    ImmediateTransaction transaction(database);
    database.execute("INSERT INTO t VALUES (1)");
  }
  {
    ImmediateTransaction transaction(database);
    database.execute("INSERT INTO t VALUES (2)");
    transaction.commit();
  }
  Statement count(database, "SELECT group_concat(x) FROM t");
  ASSERT_TRUE(count.step());
  EXPECT_EQ(count.column_text(0), "2");
}

TEST(Database, ACorruptFileGivesAClearErrorAndIsLeftAlone) {
  const auto path = temporary_path("corrupt.db");
  {
    std::ofstream out(path, std::ios::binary);
    out << std::string(4096, 'x');
  }
  const auto size_before = std::filesystem::file_size(path);
  try {
    Database database(path.string());
    FAIL() << "opened a corrupt file";
  } catch (const StorageError& error) {
    EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
  }
  EXPECT_EQ(std::filesystem::file_size(path), size_before);
}

TEST(Database, BlobsRoundTrip) {
  Database database(":memory:");
  database.execute("CREATE TABLE series(data BLOB)");
  const std::vector<double> samples = {1.0, -2.5, 3.25};
  Statement insert(database, "INSERT INTO series VALUES (?)");
  insert.bind_blob(1, samples.data(), samples.size() * sizeof(double)).run();
  Statement select(database, "SELECT data FROM series");
  ASSERT_TRUE(select.step());
  const auto bytes = select.column_blob(0);
  ASSERT_EQ(bytes.size(), samples.size() * sizeof(double));
  std::vector<double> back(samples.size());
  std::memcpy(back.data(), bytes.data(), bytes.size());
  EXPECT_EQ(back, samples);
}

}  // namespace
}  // namespace autogyro::storage
