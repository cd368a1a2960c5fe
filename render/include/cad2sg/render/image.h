#pragma once
/// RGBA8 images: read back from a Framebuffer, written and read as PNG, compared.
#include <cstdint>
#include <filesystem>
#include <vector>

namespace cad2sg::render {

/// Rows top to bottom (as in PNG files), 4 bytes per pixel.
struct Image {
    int width = 0;
    int height = 0;
    std::vector<uint8_t> rgba;
};

/// Writes `img` as PNG. Throws OutputError.
void write_png(const Image& img, const std::filesystem::path& file);
/// Reads a PNG as RGBA8. Throws InputError.
[[nodiscard]] Image read_png(const std::filesystem::path& file);

/// Pixels where any channel differs by more than `tolerance` (0 = exact); images of different
/// sizes differ in every pixel of the larger.
[[nodiscard]] int64_t count_differing_pixels(const Image& a, const Image& b, int tolerance = 0);
/// Pixels where `img` differs from `ref`, not counting the tie pixels: those where `ref`
/// (depth test GL_LESS: the first drawn of equally deep fragments wins) and `ref_ties_last`
/// (GL_LEQUAL: the last wins) differ, whose colour depends only on the draw order. `ties`
/// receives their number. Exact comparison (no tolerance).
[[nodiscard]] int64_t count_differing_pixels_except_ties(const Image& img, const Image& ref, const Image& ref_ties_last,
                                                         int64_t* ties = nullptr);
/// Per pixel: differing pixels red, equal ones the darkened `a` (for failure reports).
[[nodiscard]] Image difference_image(const Image& a, const Image& b, int tolerance = 0);

}  // namespace cad2sg::render
