// advise_huge_pages (huge_pages.h): the kernel takes the advice for the whole 2 MB pages inside a buffer,
// and nothing is advised when the buffer holds none.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

#include "huge_pages.h"

namespace arap {
namespace {

TEST(HugePages, TheWholePagesInsideABufferAreAdvised) {
  if (!std::filesystem::exists("/sys/kernel/mm/transparent_hugepage")) GTEST_SKIP() << "no transparent huge pages";
  const std::size_t bytes = 8 * huge_page_bytes;
  const std::unique_ptr<char[]> buffer(new char[bytes]);
  // An odd start too: the pages advised must begin on a 2 MB boundary, or the kernel refuses them.
  EXPECT_TRUE(advise_huge_pages(buffer.get(), bytes));
  EXPECT_TRUE(advise_huge_pages(buffer.get() + 12345, bytes - 12345));
  EXPECT_FALSE(advise_huge_pages(buffer.get(), huge_page_bytes - 1)) << "no whole page inside";
  EXPECT_FALSE(advise_huge_pages(buffer.get(), 0));
}

TEST(HugePages, ResizeForWritesSizesOnce) {
  std::vector<double> v;
  resize_for_writes(v, std::size_t{5});
  EXPECT_EQ(v.size(), 5u);
  v[2] = 7;
  resize_for_writes(v, std::size_t{5});
  EXPECT_EQ(v[2], 7) << "the same size keeps the contents";
}

}  // namespace
}  // namespace arap
