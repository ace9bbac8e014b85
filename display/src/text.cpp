#include "asv/render/text.hpp"

#include <GL/gl.h>
#include <ft2build.h>
#include FT_FREETYPE_H
#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace asv::render {

namespace {
std::vector<char32_t> decode_utf8(const std::string& s) {
  std::vector<char32_t> out;
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = s[i];
    char32_t cp = '?';
    int n = 1;
    if (c < 0x80)
      cp = c;
    else if ((c >> 5) == 6 && i + 1 < s.size()) {
      cp = ((c & 0x1f) << 6) | (s[i + 1] & 0x3f);
      n = 2;
    } else if ((c >> 4) == 14 && i + 2 < s.size()) {
      cp = ((c & 0x0f) << 12) | ((s[i + 1] & 0x3f) << 6) | (s[i + 2] & 0x3f);
      n = 3;
    } else if ((c >> 3) == 30 && i + 3 < s.size()) {
      cp = ((c & 0x07) << 18) | ((s[i + 1] & 0x3f) << 12) | ((s[i + 2] & 0x3f) << 6) | (s[i + 3] & 0x3f);
      n = 4;
    }
    out.push_back(cp);
    i += n;
  }
  return out;
}
bool exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}
}  // namespace

std::string find_font(const std::string& name) {
  std::vector<std::string> dirs;
  if (const char* d = std::getenv("ASV_FONT_DIR")) dirs.emplace_back(d);
  dirs.emplace_back("/usr/share/fonts/truetype/dejavu");
  dirs.emplace_back("/usr/share/fonts/TTF");
  dirs.emplace_back("/usr/share/fonts/dejavu");
  for (const auto& d : dirs)
    if (exists(d + "/" + name)) return d + "/" + name;
  throw std::runtime_error("font " + name + " not found in /usr/share/fonts/truetype/dejavu " +
                           "(install Debian's fonts-dejavu-core, or set ASV_FONT_DIR)");
}

Font::Font(const std::string& path, int px) : size_(px) {
  FT_Library lib;
  if (FT_Init_FreeType(&lib)) throw std::runtime_error("FreeType failed to start");
  FT_Face face;
  if (FT_New_Face(lib, path.c_str(), 0, &face)) {
    FT_Done_FreeType(lib);
    throw std::runtime_error(path + ": FreeType cannot load this font");
  }
  FT_Set_Pixel_Sizes(face, 0, px);
  ascent_ = int(face->size->metrics.ascender >> 6);
  line_ = int(face->size->metrics.height >> 6);
  for (char32_t c = 32; c < 127; ++c) codes_.push_back(c);
  for (char32_t c : {U'°', U'∞', U'±', U'·', U'α', U'γ', U'θ', U'ψ', U'φ', U'ω', U'▲', U'■', U'●', U'→', U'—'})
    codes_.push_back(c);
  std::sort(codes_.begin(), codes_.end());
  // pack the glyphs in rows of a 1024-wide atlas
  const int W = 1024;
  struct Bmp {
    std::vector<unsigned char> px;
    int w, h, left, top;
    float adv;
    bool ok;
  };
  std::vector<Bmp> bmps;
  int x = 1, y = 1, row = 0;
  std::vector<std::array<int, 2>> pos;
  for (char32_t c : codes_) {
    Bmp b{{}, 0, 0, 0, 0, 0.f, false};
    if (FT_Get_Char_Index(face, c) != 0 && FT_Load_Char(face, c, FT_LOAD_RENDER) == 0) {
      const FT_GlyphSlot g = face->glyph;
      b.w = int(g->bitmap.width);
      b.h = int(g->bitmap.rows);
      b.left = g->bitmap_left;
      b.top = g->bitmap_top;
      b.adv = float(g->advance.x) / 64.f;
      b.ok = true;
      b.px.resize(size_t(b.w) * b.h);
      for (int r = 0; r < b.h; ++r)
        std::copy_n(g->bitmap.buffer + r * g->bitmap.pitch, b.w, b.px.begin() + size_t(r) * b.w);
    }
    if (x + b.w + 1 > W) {
      x = 1;
      y += row + 1;
      row = 0;
    }
    pos.push_back({x, y});
    x += b.w + 1;
    row = std::max(row, b.h);
    bmps.push_back(std::move(b));
  }
  int H = 1;
  while (H < y + row + 2) H *= 2;
  std::vector<unsigned char> atlas(size_t(W) * H, 0);
  glyphs_.resize(codes_.size());
  for (size_t i = 0; i < bmps.size(); ++i) {
    const Bmp& b = bmps[i];
    Glyph& gl = glyphs_[i];
    gl.ok = b.ok;
    if (!b.ok) continue;
    for (int r = 0; r < b.h; ++r)
      std::copy_n(b.px.begin() + size_t(r) * b.w, b.w, atlas.begin() + size_t(pos[i][1] + r) * W + pos[i][0]);
    gl.u0 = float(pos[i][0]) / W;
    gl.v0 = float(pos[i][1]) / H;
    gl.u1 = float(pos[i][0] + b.w) / W;
    gl.v1 = float(pos[i][1] + b.h) / H;
    gl.w = b.w;
    gl.h = b.h;
    gl.left = b.left;
    gl.top = b.top;
    gl.advance = b.adv;
  }
  FT_Done_Face(face);
  FT_Done_FreeType(lib);
  glGenTextures(1, &tex_);
  glBindTexture(GL_TEXTURE_2D, tex_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_ALPHA, W, H, 0, GL_ALPHA, GL_UNSIGNED_BYTE, atlas.data());
}

Font::~Font() {
  if (tex_) glDeleteTextures(1, &tex_);
}

const Font::Glyph* Font::glyph(char32_t c) const {
  auto it = std::lower_bound(codes_.begin(), codes_.end(), c);
  if (it == codes_.end() || *it != c) it = std::lower_bound(codes_.begin(), codes_.end(), U'?');
  const Glyph& g = glyphs_[size_t(it - codes_.begin())];
  return &g;
}

float Font::width(const std::string& s) const {
  float w = 0;
  for (char32_t c : decode_utf8(s)) w += glyph(c)->advance;
  return w;
}

float Font::draw(float x, float y, const std::string& s) const {
  glEnable(GL_TEXTURE_2D);
  glBindTexture(GL_TEXTURE_2D, tex_);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
  const float x0 = x;
  x = float(int(x + 0.5f));
  y = float(int(y + 0.5f));
  glBegin(GL_QUADS);
  for (char32_t c : decode_utf8(s)) {
    const Glyph* g = glyph(c);
    if (g->ok && g->w > 0) {
      const float gx = float(int(x + 0.5f)) + g->left, gy = y - g->top;
      glTexCoord2f(g->u0, g->v0);
      glVertex2f(gx, gy);
      glTexCoord2f(g->u0, g->v1);
      glVertex2f(gx, gy + g->h);
      glTexCoord2f(g->u1, g->v1);
      glVertex2f(gx + g->w, gy + g->h);
      glTexCoord2f(g->u1, g->v0);
      glVertex2f(gx + g->w, gy);
    }
    x += g->advance;
  }
  glEnd();
  glDisable(GL_TEXTURE_2D);
  return x - x0;
}

}  // namespace asv::render
