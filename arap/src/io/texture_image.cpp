// A mesh's texture, decoded by stb_image (PNG, JPEG, TGA, BMP, ...) into RGBA8.
#include <fmt/format.h>
#include <stb_image.h>

#include <fstream>
#include <limits>
#include <sstream>

#include "raw_mesh.h"

namespace arap::io {

std::string read_texture(const std::filesystem::path& file, TextureImage& image) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) return "a folder, not an image";
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::filesystem::exists(file, ec) ? "not a readable file" : "missing";
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const std::string data = std::move(bytes).str();
  if (data.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) return "over 2 GB";
  int width = 0, height = 0, channels = 0;
  if (stbi_info_from_memory(reinterpret_cast<const stbi_uc*>(data.data()), static_cast<int>(data.size()), &width, &height,
                            &channels) == 0)
    return fmt::format("not an image stb_image reads: {}", stbi_failure_reason());
  if (width > max_texture_side || height > max_texture_side)
    return fmt::format("{}x{} pixels, over the {} a side arap draws", width, height, max_texture_side);
  stbi_uc* pixels = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(data.data()), static_cast<int>(data.size()), &width,
                                          &height, &channels, 4);
  if (pixels == nullptr) return fmt::format("not an image stb_image reads: {}", stbi_failure_reason());
  image.width = width;
  image.height = height;
  image.rgba.assign(pixels, pixels + static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
  stbi_image_free(pixels);
  return {};
}

}  // namespace arap::io
