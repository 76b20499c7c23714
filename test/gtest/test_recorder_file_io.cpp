// writeFileAtomic with WrittenFiles: the bytes are exactly written, and the descriptors it keeps
// for dropping pages from the cache are bounded by its lag and all closed in the end.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "surgsync/recorder/file_io.h"

using namespace surgsync::recorder;
namespace fs = std::filesystem;

namespace {

size_t openDescriptors() {
  size_t count = 0;
  for (const auto& entry : fs::directory_iterator("/proc/self/fd")) {
    (void)entry;
    ++count;
  }
  return count;
}

}  // namespace

TEST(WrittenFiles, FilesAreCompleteAndDescriptorsBoundedThenClosed) {
  const fs::path dir = fs::temp_directory_path() / ("surgsync_written_files_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const size_t before = openDescriptors();
  {
    WrittenFiles written(4);
    for (int i = 0; i < 20; ++i) {
      const std::vector<uint8_t> bytes(100'000 + i, static_cast<uint8_t>(i));
      std::string error;
      const fs::path path = dir / (std::to_string(i) + ".png");
      ASSERT_TRUE(writeFileAtomic(path.string(), bytes.data(), bytes.size(), &error, &written)) << error;
      EXPECT_LE(openDescriptors(), before + 4);
      std::ifstream in(path, std::ios::binary);
      const std::vector<uint8_t> back{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
      EXPECT_EQ(back, bytes) << i;
      EXPECT_FALSE(fs::exists(dir / ("." + path.filename().string() + ".tmp")));
    }
  }
  EXPECT_EQ(openDescriptors(), before);
  fs::remove_all(dir);
}

TEST(WrittenFiles, AFailedWriteKeepsNoDescriptor) {
  const size_t before = openDescriptors();
  WrittenFiles written(4);
  std::string error;
  EXPECT_FALSE(writeFileAtomic("/nonexistent_surgsync_dir/x.png", "x", 1, &error, &written));
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
  EXPECT_EQ(openDescriptors(), before);
}
