#include "asv/terrain_file.hpp"

#include <png.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "asv/scenario.hpp"

namespace asv {

namespace {

bool ends_with(const std::string& s, const std::string& tail) {
  if (s.size() < tail.size()) return false;
  for (std::size_t i = 0; i < tail.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - tail.size() + i])) != tail[i]) return false;
  return true;
}

std::string read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw TerrainFileError(path + ": cannot open the heightfield file: " + std::strerror(errno));
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// rows[r][c] with r = 0 the top row (largest y) -> the grid (j = 0 the smallest y)
HeightGrid to_grid(const std::vector<std::vector<double>>& rows, double resolution, double scale, double offset) {
  HeightGrid g;
  g.ny = static_cast<int>(rows.size());
  g.nx = g.ny ? static_cast<int>(rows[0].size()) : 0;
  g.resolution = resolution;
  g.heights.resize(static_cast<std::size_t>(g.nx) * g.ny);
  for (int r = 0; r < g.ny; ++r)
    for (int c = 0; c < g.nx; ++c)
      g.heights[static_cast<std::size_t>(g.ny - 1 - r) * g.nx + c] = static_cast<float>(offset + scale * rows[r][c]);
  return g;
}

HeightGrid load_csv(const std::string& path, double resolution, double scale, double offset) {
  const std::string text = read_all(path);
  std::vector<std::vector<double>> rows;
  std::size_t pos = 0;
  int line = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string l = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    if (!l.empty() && l.back() == '\r') l.pop_back();
    const std::string where = path + ":" + std::to_string(line);
    if (l.empty()) {
      if (pos >= text.size()) break;  // the file's last newline
      throw TerrainFileError(where + ": an empty line; every line is one row of the grid (numbers, comma-separated)");
    }
    std::vector<double> row;
    const char* p = l.c_str();
    for (int col = 1;; ++col) {
      char* e = nullptr;
      errno = 0;
      const double v = std::strtod(p, &e);
      if (e == p || !std::isfinite(v) || errno == ERANGE)
        throw TerrainFileError(where + ": column " + std::to_string(col) + ": expected a finite number, got \"" +
                               std::string(p).substr(0, 20) + "\"");
      row.push_back(v);
      while (*e == ' ' || *e == '\t') ++e;
      if (*e == '\0') break;
      if (*e != ',')
        throw TerrainFileError(where + ": column " + std::to_string(col) + ": expected ',' or the end of the line");
      p = e + 1;
    }
    if (!rows.empty() && row.size() != rows[0].size())
      throw TerrainFileError(where + ": " + std::to_string(row.size()) + " columns, but line 1 has " +
                             std::to_string(rows[0].size()) + "; every row needs the same number");
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw TerrainFileError(path + ": the heightfield file has no rows");
  return to_grid(rows, resolution, scale, offset);
}

HeightGrid load_png(const std::string& path, double resolution, double scale, double offset) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw TerrainFileError(path + ": cannot open the heightfield file: " + std::strerror(errno));
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(f, std::fclose);
  unsigned char sig[8];
  if (std::fread(sig, 1, 8, f) != 8 || png_sig_cmp(sig, 0, 8) != 0)
    throw TerrainFileError(path + ": not a PNG file (the signature does not match)");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw TerrainFileError(path + ": libpng could not start");
  }
  std::vector<std::vector<double>> rows;
  std::string problem;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw TerrainFileError(path + ": the PNG file is damaged or cut short");
  }
  png_init_io(png, f);
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  const int depth = png_get_bit_depth(png, info), type = png_get_color_type(png, info);
  if (type != PNG_COLOR_TYPE_GRAY || (depth != 8 && depth != 16)) {
    problem = "colour type " + std::to_string(type) + ", bit depth " + std::to_string(depth) +
              "; a heightfield PNG is greyscale without alpha, 8 or 16 bits";
  } else if (png_get_interlace_type(png, info) != PNG_INTERLACE_NONE) {
    problem = "an interlaced PNG; write it without interlacing";
  } else {
    const double full = depth == 16 ? 65535.0 : 255.0;
    std::vector<unsigned char> buf(png_get_rowbytes(png, info));
    rows.resize(h);
    for (png_uint_32 r = 0; r < h; ++r) {
      png_read_row(png, buf.data(), nullptr);
      rows[r].resize(w);
      for (png_uint_32 c = 0; c < w; ++c)
        rows[r][c] = (depth == 16 ? (buf[2 * c] << 8 | buf[2 * c + 1]) : buf[c]) / full;
    }
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (!problem.empty()) throw TerrainFileError(path + ": " + problem);
  return to_grid(rows, resolution, scale, offset);
}

}  // namespace

HeightGrid load_height_grid(const std::string& path, double resolution, double scale, double offset) {
  if (ends_with(path, ".png")) return load_png(path, resolution, scale, offset);
  if (ends_with(path, ".csv")) return load_csv(path, resolution, scale, offset);
  throw TerrainFileError(path + ": a heightfield file is a .png (greyscale, 8 or 16 bit) or a .csv");
}

std::string file_sha256(const std::string& path) {
  try {
    return sha256_hex(read_all(path));
  } catch (const TerrainFileError&) {
    return "";
  }
}

}  // namespace asv
