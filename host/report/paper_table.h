#pragma once
// The paper's Table 1 (Nishino, Sato, Ikeuchi, ICCV 1999 / TPAMI 2001), T = 0.999, float32
// storage. PSNR was not reported.
namespace er {

struct PaperTableRow {
  const char* name;
  double avg_dims;
  double compression_ratio;  // Eq. 14
  double essential_ratio;    // real bytes (357:42 MB, 319:96 MB)
  double error_per_pixel;    // 0..255
};

inline constexpr PaperTableRow kPaperCat{"paper: cat", 6.56, 15.3, 8.34, 1.46};
inline constexpr PaperTableRow kPaperRaccoon{"paper: raccoon", 18.2, 5.54, 3.32, 1.34};

}  // namespace er
