#include "foxglove/scene.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "physics/geo.h"

namespace updraft::foxglove {
namespace {

using nlohmann::json;

json stamp(std::uint64_t time_ns) { return {{"sec", time_ns / 1000000000ull}, {"nsec", time_ns % 1000000000ull}}; }
json color_of_verdict(int verdict) {
  if (verdict == 2) return {{"r", 1.0}, {"g", 0.35}, {"b", 0.1}, {"a", 1.0}};   // rising
  if (verdict == 0) return {{"r", 0.2}, {"g", 0.45}, {"b", 1.0}, {"a", 1.0}};   // sinking
  return {{"r", 0.65}, {"g", 0.65}, {"b", 0.65}, {"a", 1.0}};                   // uncertain
}
json pose(double x, double y, double z) {
  return {{"position", {{"x", x}, {"y", y}, {"z", z}}}, {"orientation", {{"x", 0}, {"y", 0}, {"z", 0}, {"w", 1}}}};
}
json entity(const std::string& id, std::uint64_t time_ns) {
  return {{"timestamp", stamp(time_ns)}, {"frame_id", kFrameId}, {"id", id}, {"lifetime", {{"sec", 0}, {"nsec", 0}}},
          {"frame_locked", false}, {"metadata", json::array()}, {"arrows", json::array()}, {"cubes", json::array()},
          {"spheres", json::array()}, {"cylinders", json::array()}, {"lines", json::array()},
          {"triangles", json::array()}, {"texts", json::array()}, {"models", json::array()}};
}
bool finite(double a, double b, double c) { return std::isfinite(a) && std::isfinite(b) && std::isfinite(c); }

}  // namespace

const std::string& location_fix_schema() {
  static const std::string schema = json{
      {"title", "foxglove.LocationFix"},
      {"description", "A navigation satellite fix for any Global Navigation Satellite System"},
      {"type", "object"},
      {"properties",
       {{"timestamp",
         {{"type", "object"},
          {"properties", {{"sec", {{"type", "integer"}, {"minimum", 0}}}, {"nsec", {{"type", "integer"}, {"minimum", 0}}}}}}},
        {"frame_id", {{"type", "string"}}},
        {"latitude", {{"type", "number"}, {"description", "degrees"}}},
        {"longitude", {{"type", "number"}, {"description", "degrees"}}},
        {"altitude", {{"type", "number"}, {"description", "metres"}}},
        {"position_covariance", {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 9}, {"maxItems", 9}}},
        {"position_covariance_type", {{"type", "integer"}, {"minimum", 0}, {"maximum", 3}}}}}}
                                       .dump();
  return schema;
}

const std::string& scene_update_schema() {
  static const std::string schema = [] {
    const json time = {{"type", "object"}, {"properties", {{"sec", {{"type", "integer"}}}, {"nsec", {{"type", "integer"}}}}}};
    const json vec = {{"type", "object"},
                      {"properties", {{"x", {{"type", "number"}}}, {"y", {{"type", "number"}}}, {"z", {{"type", "number"}}}}}};
    const json quat = {{"type", "object"},
                       {"properties",
                        {{"x", {{"type", "number"}}}, {"y", {{"type", "number"}}}, {"z", {{"type", "number"}}}, {"w", {{"type", "number"}}}}}};
    const json color = {{"type", "object"},
                        {"properties",
                         {{"r", {{"type", "number"}}}, {"g", {{"type", "number"}}}, {"b", {{"type", "number"}}}, {"a", {{"type", "number"}}}}}};
    const json pose_s = {{"type", "object"}, {"properties", {{"position", vec}, {"orientation", quat}}}};
    const json shape = {{"type", "object"}, {"properties", {{"pose", pose_s}, {"size", vec}, {"color", color}}}};
    const json cylinder = {{"type", "object"},
                           {"properties",
                            {{"pose", pose_s}, {"size", vec}, {"bottom_scale", {{"type", "number"}}},
                             {"top_scale", {{"type", "number"}}}, {"color", color}}}};
    const json line = {{"type", "object"},
                       {"properties",
                        {{"type", {{"type", "integer"}}}, {"pose", pose_s}, {"thickness", {{"type", "number"}}},
                         {"scale_invariant", {{"type", "boolean"}}}, {"points", {{"type", "array"}, {"items", vec}}},
                         {"color", color}, {"colors", {{"type", "array"}, {"items", color}}},
                         {"indices", {{"type", "array"}, {"items", {{"type", "integer"}}}}}}}};
    const json text = {{"type", "object"},
                       {"properties",
                        {{"pose", pose_s}, {"billboard", {{"type", "boolean"}}}, {"font_size", {{"type", "number"}}},
                         {"scale_invariant", {{"type", "boolean"}}}, {"color", color}, {"text", {{"type", "string"}}}}}};
    const json any_array = {{"type", "array"}};
    const json entity_s = {{"type", "object"},
                           {"properties",
                            {{"timestamp", time}, {"frame_id", {{"type", "string"}}}, {"id", {{"type", "string"}}},
                             {"lifetime", time}, {"frame_locked", {{"type", "boolean"}}}, {"metadata", any_array},
                             {"arrows", any_array}, {"cubes", {{"type", "array"}, {"items", shape}}},
                             {"spheres", {{"type", "array"}, {"items", shape}}},
                             {"cylinders", {{"type", "array"}, {"items", cylinder}}},
                             {"lines", {{"type", "array"}, {"items", line}}}, {"triangles", any_array},
                             {"texts", {{"type", "array"}, {"items", text}}}, {"models", any_array}}}};
    const json deletion = {{"type", "object"},
                           {"properties", {{"timestamp", time}, {"type", {{"type", "integer"}}}, {"id", {{"type", "string"}}}}}};
    return json{{"title", "foxglove.SceneUpdate"},
                {"description", "An update to the entities displayed in a 3D scene"},
                {"type", "object"},
                {"properties",
                 {{"deletions", {{"type", "array"}, {"items", deletion}}}, {"entities", {{"type", "array"}, {"items", entity_s}}}}}}
        .dump();
  }();
  return schema;
}

std::optional<std::string> location_fix(const GeoOrigin& origin, const std::string& aircraft_id, double x_m, double y_m,
                                        double z_m, std::uint64_t time_ns) {
  const physics::LocalFrame frame{origin.latitude_deg, origin.longitude_deg};
  const double latitude_deg = frame.latitude_deg(y_m);
  const double longitude_deg = frame.longitude_deg(x_m);
  if (!finite(latitude_deg, longitude_deg, z_m) || std::abs(latitude_deg) > 90.0 || std::abs(longitude_deg) > 180.0) {
    return std::nullopt;  // off the globe: a position no flat earth around the origin reaches
  }
  return json{{"timestamp", stamp(time_ns)},
              {"frame_id", aircraft_id},
              {"latitude", latitude_deg},
              {"longitude", longitude_deg},
              {"altitude", origin.altitude_m + z_m},
              {"position_covariance", {0, 0, 0, 0, 0, 0, 0, 0, 0}},
              {"position_covariance_type", 0}}
      .dump(-1, ' ', false, json::error_handler_t::replace);  // an id from a foreign writer may not be UTF-8
}

Scene::Scene(std::size_t track_points, double spacing_s, std::size_t max_aircraft)
    : track_points_(track_points), spacing_s_(spacing_s), max_aircraft_(max_aircraft) {}

Scene::Aircraft* Scene::find_or_add(const std::string& aircraft) {
  const auto it = aircraft_.find(aircraft);
  if (it != aircraft_.end()) return &it->second;
  if (aircraft_.size() >= max_aircraft_) return nullptr;
  return &aircraft_[aircraft];
}

void Scene::position(const std::string& aircraft, double t_s, double x_m, double y_m, double z_m) {
  if (!finite(x_m, y_m, z_m) || !std::isfinite(t_s)) return;
  Aircraft* a = find_or_add(aircraft);
  if (!a) return;
  if (t_s < a->last_t_s) a->track.clear();  // its time went back: a new flight under the same id
  if (!a->track.empty() && t_s - a->last_t_s < spacing_s_) {
    a->track.back() = {x_m, y_m, z_m, a->verdict};  // the newest point moves with the glider
    return;
  }
  a->track.push_back({x_m, y_m, z_m, a->verdict});
  a->last_t_s = t_s;
  while (a->track.size() > track_points_) a->track.pop_front();
}

void Scene::verdict(const std::string& aircraft, int verdict) {
  if (verdict < 0 || verdict > 2) return;
  if (Aircraft* a = find_or_add(aircraft)) a->verdict = verdict;
}

void Scene::thermals(const std::vector<ThermalTruth>& field, double reference_height_m) {
  thermals_.clear();
  for (const auto& t : field) {
    if (finite(t.x_m, t.y_m, t.radius_m) && std::isfinite(t.peak_m_s) && t.radius_m > 0) thermals_.push_back(t);
  }
  reference_height_m_ = std::isfinite(reference_height_m) && reference_height_m > 0 ? reference_height_m : 0.0;
}

void Scene::estimate(const std::string& aircraft, const std::string& method, double x_m, double y_m, double radius_m,
                     double strength_m_s) {
  if (!finite(x_m, y_m, radius_m) || !std::isfinite(strength_m_s) || radius_m <= 0) return;
  Aircraft* a = find_or_add(aircraft);
  if (!a) return;
  a->has_estimate = true;
  a->method = method;
  a->est_x_m = x_m;
  a->est_y_m = y_m;
  a->est_radius_m = radius_m;
  a->est_strength_m_s = strength_m_s;
}

std::string Scene::update(std::uint64_t time_ns) const {
  json entities = json::array();
  if (!thermals_.empty()) {
    json e = entity("thermals", time_ns);
    const double height_m = reference_height_m_ > 0 ? reference_height_m_ : 1000.0;
    for (const auto& t : thermals_) {
      // Orange, more opaque the stronger: the core (diameter 2R) from the ground up.
      const double alpha = std::clamp(0.1 + 0.08 * std::abs(t.peak_m_s), 0.1, 0.5);
      e["cylinders"].push_back({{"pose", pose(t.x_m, t.y_m, height_m / 2)},
                                {"size", {{"x", 2 * t.radius_m}, {"y", 2 * t.radius_m}, {"z", height_m}}},
                                {"bottom_scale", 1.0},
                                {"top_scale", 1.0},
                                {"color", {{"r", 1.0}, {"g", 0.6}, {"b", 0.1}, {"a", alpha}}}});
    }
    entities.push_back(std::move(e));
  }
  for (const auto& [id, a] : aircraft_) {
    if (a.track.empty()) continue;
    json e = entity("glider/" + id, time_ns);
    json points = json::array(), colors = json::array();
    for (const auto& p : a.track) {
      points.push_back({{"x", p.x_m}, {"y", p.y_m}, {"z", p.z_m}});
      colors.push_back(color_of_verdict(p.verdict));
    }
    const auto& head = a.track.back();
    e["lines"].push_back({{"type", 0}, {"pose", pose(0, 0, 0)}, {"thickness", 3}, {"scale_invariant", true},
                          {"points", points}, {"color", color_of_verdict(a.verdict)}, {"colors", colors},
                          {"indices", json::array()}});
    e["spheres"].push_back({{"pose", pose(head.x_m, head.y_m, head.z_m)},
                            {"size", {{"x", 15}, {"y", 15}, {"z", 15}}},
                            {"color", color_of_verdict(a.verdict)}});
    e["texts"].push_back({{"pose", pose(head.x_m, head.y_m, head.z_m + 25)}, {"billboard", true}, {"font_size", 14},
                          {"scale_invariant", true}, {"color", {{"r", 1}, {"g", 1}, {"b", 1}, {"a", 1}}}, {"text", id}});
    if (a.has_estimate) {
      e["spheres"].push_back({{"pose", pose(a.est_x_m, a.est_y_m, head.z_m)},
                              {"size", {{"x", 2 * a.est_radius_m}, {"y", 2 * a.est_radius_m}, {"z", 2 * a.est_radius_m}}},
                              {"color", {{"r", 1.0}, {"g", 0.9}, {"b", 0.2}, {"a", 0.3}}}});
    }
    entities.push_back(std::move(e));
  }
  return json{{"deletions", json::array()}, {"entities", entities}}.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace updraft::foxglove
