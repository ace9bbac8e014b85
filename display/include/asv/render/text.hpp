// Text for the panels: FreeType renders the glyphs of a TrueType font once into an OpenGL alpha
// texture (an atlas); a string is then a row of textured quads. Needs a current GL context.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace asv::render {

// A DejaVu font of Debian's fonts-dejavu-core: "DejaVuSansMono.ttf", "DejaVuSans-Bold.ttf", ...
// Returns the first existing path (also tries $ASV_FONT_DIR) or throws std::runtime_error.
std::string find_font(const std::string& file_name);

class Font {
 public:
  Font(const std::string& path, int pixel_size);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;
  // Draws UTF-8 text with its baseline at y (pixel coordinates, y down), colour from glColor.
  // Returns the advance in pixels.
  float draw(float x, float y, const std::string& utf8) const;
  float width(const std::string& utf8) const;
  int ascent() const { return ascent_; }
  int line_height() const { return line_; }
  int pixel_size() const { return size_; }

 private:
  struct Glyph {
    bool ok = false;
    float u0, v0, u1, v1;  // texture coordinates
    int w, h, left, top;   // bitmap size and bearing
    float advance;
  };
  const Glyph* glyph(char32_t c) const;
  std::vector<char32_t> codes_;
  std::vector<Glyph> glyphs_;
  unsigned tex_ = 0;
  int size_, ascent_ = 0, line_ = 0;
};

}  // namespace asv::render
