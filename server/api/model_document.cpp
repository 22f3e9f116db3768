#include "api/model_document.hpp"

#include <algorithm>
#include <cmath>

#include "api/errors.hpp"
#include "api/json_fields.hpp"
#include "api/model_source.hpp"
#include "model/urdf_loader.hpp"
#include "model/visuals.hpp"

namespace appell::api {
namespace {

using nlohmann::json;

json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json finiteOrNull(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

// URDF's convention: R = Rz(yaw) Ry(pitch) Rx(roll).
json pose(const Eigen::Isometry3d& t) {
  const Eigen::Vector3d ypr = t.linear().eulerAngles(2, 1, 0);
  return {{"xyz", vec(t.translation())}, {"rpy", {ypr(2), ypr(1), ypr(0)}}};
}

json inertia(const Eigen::Matrix3d& i) {
  return {{"ixx", i(0, 0)}, {"iyy", i(1, 1)}, {"izz", i(2, 2)}, {"ixy", i(0, 1)}, {"ixz", i(0, 2)}, {"iyz", i(1, 2)}};
}

}  // namespace

json modelList(const model::ModelCatalog& catalog) {
  json list = json::array();
  for (const auto& e : catalog.entries())
    list.push_back({{"id", e.id}, {"name", e.name}, {"dof", e.dof}, {"source", e.source}});
  return list;
}

json mimicDocument(const engine::Model& model) {
  json out = json::array();
  for (const engine::MimicJoint& m : engine::mimicJoints(model))
    out.push_back({{"joint", m.joint}, {"leader", m.leader}, {"multiplier", m.multiplier}, {"offset", m.offset}});
  return out;
}

json modelWarnings(const engine::Model& model) {
  json out = json::array();
  for (const engine::ModelWarning& w : model.warnings) {
    json warning = {{"kind", w.kind}};
    if (!w.link.empty()) warning["link"] = w.link;
    if (!w.joint.empty()) warning["joint"] = w.joint;
    warning["message"] = w.message;
    if (w.kind == "inertia_not_physical") warning["principal_moments"] = vec(w.principalMoments);
    out.push_back(std::move(warning));
  }
  // A joint whose links (and those beyond) have no mass moves nothing: descriptions without
  // <inertial> (ROS-Industrial's support packages, a gripper's fingers) give zeros, said here.
  std::vector<bool> subtreeMovesNothing(model.nq, true);
  for (int i = model.nq - 1; i >= 0; --i) {  // parent[i] < i
    subtreeMovesNothing[i] = subtreeMovesNothing[i] && engine::movesNothing(model.body[i]);
    if (model.parent[i] >= 0 && !subtreeMovesNothing[i]) subtreeMovesNothing[model.parent[i]] = false;
  }
  if (model.nq > 0 && engine::movesNothing(model)) {
    out.push_back({{"kind", "no_mass"},
                   {"message", "no link the joints move has mass (the description has no <inertial>, or none beyond the "
                               "base): every energy, force and mass-matrix entry is 0; use a description with the "
                               "robot's dynamics, or give a payload"}});
    return out;
  }
  for (int i = 0; i < model.nq; ++i)
    if (subtreeMovesNothing[i])
      out.push_back({{"kind", "joint_moves_no_mass"},
                     {"joint", model.jointNames[i]},
                     {"message", "joint " + model.jointNames[i] + " moves no mass (" + model.bodyNames[i] +
                                     " and the links beyond it have no <inertial>): its generalized force is 0, and it "
                                     "cannot be simulated"}});
  return out;
}

namespace {

// What both documents hold: dof, gravity, units, conventions, joints, mimic, links, warnings.
json robotDocument(const engine::Model& m) {
  std::vector<json> joints(m.dof), inModelOrder(m.nq);
  for (int i = 0; i < m.nq; ++i) {
    const bool revolute = m.jointType[i] == engine::JointType::kRevolute;
    const engine::Vector6& xi = m.jointTwist[i];
    const engine::JointLimits& l = m.limits[i];
    inModelOrder[i] = {
        {"name", m.jointNames[i]},
        {"type", revolute ? "revolute" : "prismatic"},
        {"link", m.bodyNames[i]},
        {"parent_link", m.parent[i] < 0 ? json(nullptr) : json(m.bodyNames[m.parent[i]])},
        {"axis", vec(revolute ? Eigen::Vector3d(xi.head<3>()) : Eigen::Vector3d(xi.tail<3>()))},
        {"origin", pose(m.pose0[i])},
        {"limits", {{"lower", finiteOrNull(l.lower)}, {"upper", finiteOrNull(l.upper)},
                    {"velocity", finiteOrNull(l.velocity)}, {"effort", finiteOrNull(l.effort)}}}};
  }
  // The coordinates as `joints`; each mimic joint in full under `mimic`, with its leader.
  engine::toCoordinateOrder(m, inModelOrder, joints);
  json mimic = json::array();
  for (const engine::MimicJoint& follower : engine::mimicJoints(m)) {
    json entry = *std::find_if(inModelOrder.begin(), inModelOrder.end(), [&](const json& j) { return j["name"] == follower.joint; });
    entry["leader"] = follower.leader;
    entry["multiplier"] = follower.multiplier;
    entry["offset"] = follower.offset;
    mimic.push_back(std::move(entry));
  }
  json links = json::array();
  for (const engine::Frame& f : m.frames) {
    json link = {{"name", f.name},
                 {"moved_by", f.body < 0 ? json(nullptr) : json(m.jointNames[f.body])},
                 {"placement", pose(f.placement)}};
    if (f.body >= 0 && m.bodyNames[f.body] == f.name) {
      const engine::MassProperties& b = m.body[f.body];
      link["mass"] = b.mass;
      link["com"] = vec(b.com);
      link["inertia"] = inertia(b.inertia);
    }
    links.push_back(std::move(link));
  }
  return {{"dof", m.dof},
          {"gravity", vec(m.gravity)},
          {"units", {{"length", "m"}, {"angle", "rad"}, {"mass", "kg"}, {"inertia", "kg·m² about the centre of mass"},
                     {"velocity", "rad/s or m/s"}, {"effort", "N·m or N"}}},
          {"conventions", "joint axis and origin: base frame at q = 0; link placement: in the frame of the link that moves it (base frame if fixed); visual origin: in its link's frame; mass properties: merged with fixed children, in the link's frame"},
          {"joints", joints},
          {"mimic", mimic},
          {"links", links},
          {"warnings", modelWarnings(m)}};
}

}  // namespace

json modelDocument(const model::ModelCatalog& catalog, const std::string& id) {
  const model::CatalogEntry* entry = catalog.find(id);
  if (entry == nullptr) throw ApiError(404, "unknown_model", "", "no bundled model \"" + id + "\"");
  json document = robotDocument(*catalog.model(id));
  json visuals = json::array(), visualErrors = json::array();
  if (const model::VisualSet* set = catalog.visuals(id)) {
    for (const model::Visual& v : set->visuals)
      visuals.push_back({{"name", v.name},
                         {"link", v.link},
                         {"origin", pose(v.origin)},
                         {"rgba", {v.rgba(0), v.rgba(1), v.rgba(2), v.rgba(3)}},
                         {"triangles", v.mesh.triangles.size()},
                         {"mesh", "/api/v1/models/" + id + "/meshes/" + v.name}});
    visualErrors = set->errors;
  }
  document["id"] = entry->id;
  document["name"] = entry->name;
  document["source"] = entry->source;
  document["visuals"] = std::move(visuals);
  document["visual_errors"] = std::move(visualErrors);
  return document;
}

json urdfDocument(const json& request, UrdfCache* urdfCache) {
  expectKeys(request, "", {"urdf", "chain", "locked", "strict_inertia"});
  const std::string& text = readString(required(request, "", "urdf"), "/urdf");
  const std::shared_ptr<const engine::Model> model = parseUrdf(text, readLoadOptions(request), urdfCache, "/urdf");
  json document = robotDocument(*model);
  json visuals = json::array();
  for (const model::VisualGeometry& v : model::visualGeometries(text)) {
    json geometry = {{"type", v.type}};
    if (v.type == "box") geometry["size"] = vec(v.size);
    if (v.type == "cylinder") geometry["radius"] = v.size.x(), geometry["length"] = v.size.y();
    if (v.type == "sphere") geometry["radius"] = v.size.x();
    if (v.type == "mesh") geometry["uri"] = v.uri, geometry["scale"] = vec(v.size);
    json visual = {{"name", v.name}, {"link", v.link}, {"origin", pose(v.origin)}, {"geometry", std::move(geometry)}};
    visual["rgba"] = v.rgba ? json{(*v.rgba)(0), (*v.rgba)(1), (*v.rgba)(2), (*v.rgba)(3)} : json(nullptr);
    visuals.push_back(std::move(visual));
  }
  document["id"] = nullptr;
  document["name"] = model::robotName(text);
  document["source"] = "URDF text";
  document["visuals"] = std::move(visuals);
  return document;
}

}  // namespace appell::api
