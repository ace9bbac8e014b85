// Heightfield files for the scenario key "terrain": {"kind": "heightfield", ...} (docs/terrain.md "Heightfield").
// PNG: 8- or 16-bit greyscale, value v of a pixel read as v / (2^bits - 1) in 0..1; CSV: one row of numbers per
// line, comma-separated. Either way height = offset + scale * value [m]. Columns run along earth +x; the first row
// (the top of the image) is the grid's largest y, as a map is drawn with +y up.
#pragma once

#include <stdexcept>
#include <string>

#include "asv/terrain.hpp"

namespace asv {

struct TerrainFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads the file (".png" or ".csv", by its extension) into a grid with the given spacing; origin 0, 0. Throws
// TerrainFileError naming the file (and for a CSV the line and column) and what is wrong.
HeightGrid load_height_grid(const std::string& path, double resolution, double scale, double offset);

// Lower-case hex SHA-256 of the file's bytes ("" when it cannot be read).
std::string file_sha256(const std::string& path);

}  // namespace asv
