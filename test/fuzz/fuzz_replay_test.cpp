// Runs a fuzz harness (linked in) over its seed corpus and the inputs that once broke it, as a plain gtest
// in the normal build: test/fuzz/corpus/<harness>/ and test/fuzz/regressions/<harness>/. An input that still
// breaks the harness aborts this test.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size);

namespace
{

std::vector<std::filesystem::path> inputs(const std::string& kind)
{
  std::vector<std::filesystem::path> files;
  const std::filesystem::path dir = std::filesystem::path(FUZZ_INPUT_DIR) / kind / FUZZ_HARNESS;
  if (std::filesystem::is_directory(dir))
    for (const auto& entry : std::filesystem::directory_iterator(dir))
      if (entry.is_regular_file() && entry.path().filename() != "README.md")
        files.push_back(entry.path());
  return files;
}

void replay(const std::vector<std::filesystem::path>& files)
{
  for (const std::filesystem::path& file : files)
  {
    SCOPED_TRACE(file.string());
    std::ifstream in(file, std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(LLVMFuzzerTestOneInput(bytes.data(), bytes.size()), 0);
  }
}

}  // namespace

TEST(FuzzReplay, SeedCorpus)
{
  const auto files = inputs("corpus");
  EXPECT_FALSE(files.empty()) << "no seed inputs for " << FUZZ_HARNESS;
  replay(files);
}

TEST(FuzzReplay, Regressions) { replay(inputs("regressions")); }
