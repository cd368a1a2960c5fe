#include "cad2sg/render/image.h"

#include <stb_image.h>
#include <stb_image_write.h>  // implementation lives in libstb (do not define STB_IMAGE_WRITE_IMPLEMENTATION)

#include <algorithm>
#include <cstdlib>

#include "cad2sg/graph/atomic_file.h"
#include "cad2sg/graph/errors.h"

namespace cad2sg::render {

void write_png(const Image& img, const std::filesystem::path& file) {
    if (img.width <= 0 || img.height <= 0 || img.rgba.size() != size_t(img.width) * img.height * 4)
        throw OutputError(file.string() + ": empty or inconsistent image");
    AtomicFile f(file);
    if (!stbi_write_png(f.temp_path().c_str(), img.width, img.height, 4, img.rgba.data(), img.width * 4))
        throw OutputError(file.string() + ": cannot write PNG");
    f.commit();
}

Image read_png(const std::filesystem::path& file) {
    int w = 0, h = 0, n = 0;
    unsigned char* data = stbi_load(file.c_str(), &w, &h, &n, 4);
    if (!data) throw InputError(file.string(), std::string("cannot read PNG: ") + stbi_failure_reason());
    Image img{w, h, std::vector<uint8_t>(data, data + size_t(w) * h * 4)};
    stbi_image_free(data);
    return img;
}

int64_t count_differing_pixels(const Image& a, const Image& b, int tolerance) {
    if (a.width != b.width || a.height != b.height)
        return int64_t(std::max(a.width, b.width)) * std::max(a.height, b.height);
    int64_t n = 0;
    const size_t px = size_t(a.width) * a.height;
    for (size_t i = 0; i < px; ++i) {
        const uint8_t* p = &a.rgba[i * 4];
        const uint8_t* q = &b.rgba[i * 4];
        for (int c = 0; c < 4; ++c) {
            if (std::abs(int(p[c]) - int(q[c])) > tolerance) {
                ++n;
                break;
            }
        }
    }
    return n;
}

int64_t count_differing_pixels_except_ties(const Image& img, const Image& ref, const Image& ref_ties_last,
                                           int64_t* ties) {
    if (img.width != ref.width || img.height != ref.height || ref.width != ref_ties_last.width ||
        ref.height != ref_ties_last.height)
        return int64_t(std::max(img.width, ref.width)) * std::max(img.height, ref.height);
    int64_t n = 0, t = 0;
    const size_t px = size_t(img.width) * img.height;
    for (size_t i = 0; i < px; ++i) {
        const bool tie = !std::equal(&ref.rgba[i * 4], &ref.rgba[i * 4 + 4], &ref_ties_last.rgba[i * 4]);
        t += tie;
        if (!tie && !std::equal(&img.rgba[i * 4], &img.rgba[i * 4 + 4], &ref.rgba[i * 4])) ++n;
    }
    if (ties) *ties = t;
    return n;
}

Image difference_image(const Image& a, const Image& b, int tolerance) {
    Image d{a.width, a.height, std::vector<uint8_t>(a.rgba.size())};
    if (a.width != b.width || a.height != b.height) return d;
    const size_t px = size_t(a.width) * a.height;
    for (size_t i = 0; i < px; ++i) {
        bool diff = false;
        for (int c = 0; c < 4; ++c) diff |= std::abs(int(a.rgba[i * 4 + c]) - int(b.rgba[i * 4 + c])) > tolerance;
        for (int c = 0; c < 3; ++c) d.rgba[i * 4 + c] = diff ? (c == 0 ? 255 : 0) : a.rgba[i * 4 + c] / 3;
        d.rgba[i * 4 + 3] = 255;
    }
    return d;
}

}  // namespace cad2sg::render
