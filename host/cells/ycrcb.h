#pragma once
// YCrCb, ITU-R BT.601 full range (JPEG's): Y, Cr and Cb all on 0..255, chroma centred at 128.
// Linear, so converting before or after a (bilinear / box) filter gives the same values.
namespace er {

struct YCrCb {
  float y, cr, cb;
};

inline YCrCb RgbToYCrCb(float r, float g, float b) {
  return {0.299f * r + 0.587f * g + 0.114f * b,
          128.0f + 0.5f * r - 0.418688f * g - 0.081312f * b,
          128.0f - 0.168736f * r - 0.331264f * g + 0.5f * b};
}

inline void YCrCbToRgb(float y, float cr, float cb, float rgb[3]) {
  const float dr = cr - 128.0f, db = cb - 128.0f;
  rgb[0] = y + 1.402f * dr;
  rgb[1] = y - 0.344136f * db - 0.714136f * dr;
  rgb[2] = y + 1.772f * db;
}

}  // namespace er
