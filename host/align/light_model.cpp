#include "host/align/light_model.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/status.h"
#include "host/align/align_stage.h"

namespace er {

std::map<int, Vec3> ReadLightCalibration(const nlohmann::json& calibration) {
  std::map<int, Vec3> out;
  const nlohmann::json& c = CalibrationRoot(calibration);
  if (!c.is_object() || !c.contains("lights")) return out;
  const nlohmann::json& lights = c["lights"];
  if (!lights.is_array()) throw Error("calibration.json: $.lights: expected an array of {id, position_table}");
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const std::string where = "calibration.json: $.lights[" + std::to_string(i) + "]";
    const nlohmann::json& l = lights[i];
    if (!l.is_object() || !l.contains("id") || !l["id"].is_number_integer())
      throw Error(where + ".id: expected an integer light id");
    const nlohmann::json* p = l.contains("position_table") ? &l["position_table"] : nullptr;
    bool ok = p && p->is_array() && p->size() == 3;
    for (std::size_t d = 0; ok && d < 3; ++d) ok = (*p)[d].is_number() && std::isfinite((*p)[d].get<double>());
    if (!ok) throw Error(where + ".position_table: expected 3 finite numbers (metres, table frame)");
    const int id = l["id"].get<int>();
    if (out.count(id)) throw Error(where + ".id: light id " + std::to_string(id) + " appears twice");
    out[id] = Vec3((*p)[0].get<double>(), (*p)[1].get<double>(), (*p)[2].get<double>());
  }
  return out;
}

Vec3 LightInWorld(const Vec3& position_table, const Pose3& table_from_world) {
  return table_from_world.inverse() * position_table;
}

double PredictedShading(const SurfacePoint& s, bool has_reflectance, const Vec3& light_world,
                        double light_dist2_at_centre, const Vec3& eye_world, const AlignOptions& o, bool shadowed) {
  const double albedo = has_reflectance ? s.reflectance : 1.0;
  double c = albedo * o.shading_ambient;
  if (shadowed) return c;
  const Vec3 p = s.p.cast<double>(), n = s.n.cast<double>();
  Vec3 to = light_world - p;
  const double d2 = to.squaredNorm();
  to /= std::sqrt(d2);
  const double ndl = n.dot(to);
  if (ndl <= 0) return c;
  const double e = light_dist2_at_centre / d2;
  c += albedo * e * ndl;
  if (o.shading_specular > 0) {
    const Vec3 h = (to + (eye_world - p).normalized()).normalized();
    c += o.shading_specular * e * std::pow(std::max(0.0, n.dot(h)), o.shading_shininess);
  }
  return c;
}

}  // namespace er
