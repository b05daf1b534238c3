// Reading back what the figure writers wrote: file bytes, and 0xRRGGBB pixels of a PNG
// decoded by Cairo.
#ifndef FLEETRHC_TESTS_VIZ_PNG_PIXELS_H_
#define FLEETRHC_TESTS_VIZ_PNG_PIXELS_H_

#include <cairo.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include <Eigen/Core>

namespace fleetrhc::test {

inline std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Channel `shift` (0 blue, 8 green, 16 red) of 0xRRGGBB.
inline int Channel(uint32_t rgb, int shift) { return static_cast<int>((rgb >> shift) & 0xFF); }
// Every channel within `tolerance`.
inline bool Near(uint32_t a, uint32_t b, int tolerance) {
  for (int shift : {0, 8, 16}) {
    if (std::abs(Channel(a, shift) - Channel(b, shift)) > tolerance) return false;
  }
  return true;
}

class LoadedPng {
 public:
  explicit LoadedPng(const std::string& path)
      : surface_(cairo_image_surface_create_from_png(path.c_str())) {}
  ~LoadedPng() { cairo_surface_destroy(surface_); }
  LoadedPng(const LoadedPng&) = delete;
  LoadedPng& operator=(const LoadedPng&) = delete;
  bool ok() const { return cairo_surface_status(surface_) == CAIRO_STATUS_SUCCESS; }
  int width() const { return cairo_image_surface_get_width(surface_); }
  int height() const { return cairo_image_surface_get_height(surface_); }
  // Pixel (x, y) of the ARGB32/RGB24 surface as 0xRRGGBB.
  uint32_t Rgb(int x, int y) const {
    const unsigned char* row =
        cairo_image_surface_get_data(surface_) + y * cairo_image_surface_get_stride(surface_);
    uint32_t pixel;
    std::memcpy(&pixel, row + 4 * x, 4);
    return pixel & 0xFFFFFFu;
  }
  // The pixel holding p (pixel coordinates).
  uint32_t Rgb(const Eigen::Vector2d& p) const {
    return Rgb(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())));
  }

 private:
  cairo_surface_t* surface_;
};

}  // namespace fleetrhc::test

#endif  // FLEETRHC_TESTS_VIZ_PNG_PIXELS_H_
