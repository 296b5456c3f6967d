// Hand model config reader (TOML, format documented in configs/hand/README.md). Every
// user mistake becomes one InputError "<file>:<line>: <table> '<name>': key '<key>': <rule>".
#include <toml++/toml.h>

#include <cctype>
#include <cmath>
#include <initializer_list>
#include <map>
#include <set>
#include <string_view>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/strings.h"
#include "fingertrack/core/units.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/hand/kinematics.h"
#include "hand_builder.h"

namespace fingertrack::hand {
namespace {

constexpr int kFormatVersion = 1;
const std::set<std::string> kFingers = {"", "thumb", "index", "middle", "ring", "pinky"};

class ConfigReader {
 public:
  explicit ConfigReader(std::string source) : source_(std::move(source)) {}

  HandModel read(const std::string& text);

 private:
  // Where a node sits, "file:line" (just the file when the node has no position).
  std::string at(const toml::node* n) const {
    if (n && n->source().begin.line > 0)
      return source_ + ":" + std::to_string(n->source().begin.line);
    return source_;
  }
  [[noreturn]] void fail(const toml::node* n, const std::string& ctx,
                         const std::string& what) const {
    throw core::InputError(at(n), ctx + ": " + what);
  }

  void check_keys(const toml::table& t, const std::string& ctx,
                  std::initializer_list<std::string_view> allowed) const;
  const toml::node* require(const toml::table& t, std::string_view key,
                            const std::string& ctx) const;
  std::string string_value(const toml::node& n, std::string_view key,
                           const std::string& ctx) const;
  double number(const toml::node& n, std::string_view key, const std::string& ctx) const;
  Eigen::Vector3d vec3(const toml::node& n, std::string_view key, const std::string& ctx) const;
  bool bool_value(const toml::node& n, std::string_view key, const std::string& ctx) const;
  const toml::array& array(const toml::node& n, std::string_view key,
                           const std::string& ctx) const;
  // One of `rad_key` / `deg_key` (or neither); returns the node and whether it is degrees.
  const toml::node* angle_key(const toml::table& t, std::string_view rad_key,
                              std::string_view deg_key, const std::string& ctx,
                              bool* degrees) const;
  // Optional Euler rotation: <base>_deg or <base> (radians) with <base>_order.
  Eigen::Quaterniond rotation(const toml::table& t, const std::string& base,
                              const std::string& ctx) const;
  void check_name(const toml::node& n, const std::string& name, const std::string& ctx,
                  bool allow_dot) const;

  void read_model(const toml::table& root, HandModelBuilder* b) const;
  void read_shape(const toml::table& root, HandModelBuilder* b) const;
  void read_bones(const toml::table& root, HandModelBuilder* b);
  // A bone's 'dofs' axes (0 = x), and their 'limits' / 'limits_deg' appended to b->dofs.
  std::vector<int> read_dof_axes(const toml::table& t, const std::string& ctx) const;
  void read_dof_limits(const toml::table& t, const std::string& ctx, const BoneSpec& bone, int b_idx,
                       const std::vector<int>& axes, HandModelBuilder* b) const;
  void read_markers(const toml::table& root, HandModelBuilder* b) const;
  void read_sensors(const toml::table& root, HandModelBuilder* b) const;
  const toml::array* entries(const toml::table& root, std::string_view key) const;

  std::string source_;
  // Rest pose of every bone in H, filled while reading bones (for position_H keys).
  std::vector<Eigen::Matrix3d> R_HB_;
  std::vector<Eigen::Vector3d> p_HB_;
};

void ConfigReader::check_keys(const toml::table& t, const std::string& ctx,
                              std::initializer_list<std::string_view> allowed) const {
  for (auto&& [key, value] : t) {
    bool ok = false;
    for (std::string_view a : allowed) ok = ok || key.str() == a;
    if (!ok)
      fail(&value, ctx,
           "unknown key '" + std::string(key.str()) + "' (allowed: " + core::join(allowed) + ")");
  }
}

const toml::node* ConfigReader::require(const toml::table& t, std::string_view key,
                                        const std::string& ctx) const {
  const toml::node* n = t.get(key);
  if (!n) fail(&t, ctx, "missing required key '" + std::string(key) + "'");
  return n;
}

std::string ConfigReader::string_value(const toml::node& n, std::string_view key,
                                       const std::string& ctx) const {
  const auto* s = n.as_string();
  if (!s) fail(&n, ctx, "key '" + std::string(key) + "' must be a string");
  return s->get();
}

double ConfigReader::number(const toml::node& n, std::string_view key,
                            const std::string& ctx) const {
  double v = 0.0;
  if (const auto* i = n.as_integer()) {
    v = double(i->get());
  } else if (const auto* f = n.as_floating_point()) {
    v = f->get();
  } else {
    fail(&n, ctx, "key '" + std::string(key) + "' must be a number");
  }
  if (!std::isfinite(v)) fail(&n, ctx, "key '" + std::string(key) + "' must be finite");
  return v;
}

const toml::array& ConfigReader::array(const toml::node& n, std::string_view key,
                                       const std::string& ctx) const {
  const auto* a = n.as_array();
  if (!a) fail(&n, ctx, "key '" + std::string(key) + "' must be an array");
  return *a;
}

Eigen::Vector3d ConfigReader::vec3(const toml::node& n, std::string_view key,
                                   const std::string& ctx) const {
  const toml::array& a = array(n, key, ctx);
  if (a.size() != 3)
    fail(&n, ctx, "key '" + std::string(key) + "' must have 3 numbers, has " +
                      std::to_string(a.size()));
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = number(*a.get(i), key, ctx);
  return v;
}

bool ConfigReader::bool_value(const toml::node& n, std::string_view key,
                              const std::string& ctx) const {
  const auto* b = n.as_boolean();
  if (!b) fail(&n, ctx, "key '" + std::string(key) + "' must be true or false");
  return b->get();
}

const toml::node* ConfigReader::angle_key(const toml::table& t, std::string_view rad_key,
                                          std::string_view deg_key, const std::string& ctx,
                                          bool* degrees) const {
  const toml::node* rad = t.get(rad_key);
  const toml::node* deg = t.get(deg_key);
  if (rad && deg)
    fail(deg, ctx, "keys '" + std::string(rad_key) + "' and '" + std::string(deg_key) +
                       "' are exclusive (give one)");
  *degrees = deg != nullptr;
  return deg ? deg : rad;
}

Eigen::Quaterniond ConfigReader::rotation(const toml::table& t, const std::string& base,
                                          const std::string& ctx) const {
  bool degrees = false;
  const std::string deg_key = base + "_deg", order_key = base + "_order";
  const toml::node* n = angle_key(t, base, deg_key, ctx, &degrees);
  const toml::node* order_node = t.get(order_key);
  if (!n) {
    if (order_node) fail(order_node, ctx, "key '" + order_key + "' needs '" + deg_key + "'");
    return Eigen::Quaterniond::Identity();
  }
  core::EulerOrder order = core::EulerOrder::XYZ;
  if (order_node)
    order = core::parse_euler_order(string_value(*order_node, order_key, ctx),
                              at(order_node) + ": " + ctx + ": key '" + order_key + "'");
  Eigen::Vector3d e = vec3(*n, degrees ? deg_key : base, ctx);
  if (degrees) e *= core::kRadPerDeg;
  return Eigen::Quaterniond(core::euler_to_matrix(e, order)).normalized();
}

void ConfigReader::check_name(const toml::node& n, const std::string& name,
                              const std::string& ctx, bool allow_dot) const {
  if (name.empty()) fail(&n, ctx, "key 'name' must not be empty");
  for (unsigned char c : name) {
    if (std::isspace(c) || std::iscntrl(c) || c == ',' || (!allow_dot && c == '.'))
      fail(&n, ctx, "key 'name' '" + name + "' may not contain spaces, commas" +
                        (allow_dot ? "" : " or dots") + " (names go into file headers)");
  }
}

const toml::array* ConfigReader::entries(const toml::table& root, std::string_view key) const {
  const toml::node* n = root.get(key);
  if (!n) return nullptr;
  const auto* a = n->as_array();
  if (!a || !a->is_array_of_tables())
    fail(n, "key '" + std::string(key) + "'",
         "must be an array of tables, written [[" + std::string(key) + "]]");
  return a;
}

void ConfigReader::read_model(const toml::table& root, HandModelBuilder* b) const {
  const toml::node* n = root.get("model");
  if (!n) fail(&root, "[model]", "missing required table [model]");
  const auto* t = n->as_table();
  if (!t) fail(n, "[model]", "'model' must be a table");
  const std::string ctx = "[model]";
  check_keys(*t, ctx, {"name", "hand", "format_version", "description"});
  b->name = string_value(*require(*t, "name", ctx), "name", ctx);
  check_name(*t->get("name"), b->name, ctx, true);
  const toml::node* hand = require(*t, "hand", ctx);
  b->hand_side = string_value(*hand, "hand", ctx);
  if (b->hand_side != "left" && b->hand_side != "right")
    fail(hand, ctx, "key 'hand' is '" + b->hand_side + "', expected 'left' or 'right'");
  if (const toml::node* v = t->get("format_version")) {
    const double fv = number(*v, "format_version", ctx);
    if (fv != kFormatVersion)
      fail(v, ctx, "key 'format_version' is " + std::to_string(fv) + ", this build reads " +
                       std::to_string(kFormatVersion));
  }
  if (const toml::node* v = t->get("description")) string_value(*v, "description", ctx);
}

void ConfigReader::read_shape(const toml::table& root, HandModelBuilder* b) const {
  const toml::node* n = root.get("shape");
  if (!n) return;
  const auto* t = n->as_table();
  const std::string ctx = "[shape]";
  if (!t) fail(n, ctx, "'shape' must be a table");
  check_keys(*t, ctx, {"length_axis", "width_axis"});
  for (auto [key, axis] : {std::pair<const char*, Eigen::Vector3d*>{"length_axis",
                                                                    &b->length_axis_H},
                           {"width_axis", &b->width_axis_H}}) {
    if (const toml::node* v = t->get(key)) {
      const Eigen::Vector3d a = vec3(*v, key, ctx);
      if (a.norm() < 1e-9) fail(v, ctx, std::string("key '") + key + "' must not be zero");
      *axis = a.normalized();
    }
  }
  if (std::abs(b->length_axis_H.dot(b->width_axis_H)) > 1e-3)
    fail(t, ctx, "keys 'length_axis' and 'width_axis' must be perpendicular");
}

std::vector<int> ConfigReader::read_dof_axes(const toml::table& t, const std::string& ctx) const {
  std::vector<int> axes;
  if (const toml::node* v = t.get("dofs")) {
    for (const toml::node& a : array(*v, "dofs", ctx)) {
      const std::string ax = string_value(a, "dofs", ctx);
      if (ax != "x" && ax != "y" && ax != "z")
        fail(&a, ctx, "key 'dofs': axis '" + ax + "' is not one of x, y, z");
      const int axis = ax[0] - 'x';
      for (int prev : axes)
        if (prev == axis) fail(&a, ctx, "key 'dofs': axis '" + ax + "' is listed twice");
      axes.push_back(axis);
    }
  }
  return axes;
}

void ConfigReader::read_dof_limits(const toml::table& t, const std::string& ctx, const BoneSpec& bone, int b_idx,
                                   const std::vector<int>& axes, HandModelBuilder* b) const {
  bool degrees = false;
  const toml::node* lim = angle_key(t, "limits", "limits_deg", ctx, &degrees);
  const std::string lim_key = degrees ? "limits_deg" : "limits";
  if (!axes.empty() && !lim)
    fail(&t, ctx, "missing required key 'limits_deg' (or 'limits'): one [min, max] per dof");
  if (axes.empty() && lim) fail(lim, ctx, "key '" + lim_key + "' given but the bone has no dofs");
  if (lim) {
    const toml::array& la = array(*lim, lim_key, ctx);
    if (la.size() != axes.size())
      fail(lim, ctx, "key '" + lim_key + "' has " + std::to_string(la.size()) +
                         " entries, expected one [min, max] per dof (" +
                         std::to_string(axes.size()) + ")");
    for (size_t d = 0; d < axes.size(); ++d) {
      const toml::node& pair_node = *la.get(d);
      const toml::array* pr = pair_node.as_array();
      if (!pr || pr->size() != 2)
        fail(&pair_node, ctx, "key '" + lim_key + "' entry " + std::to_string(d + 1) +
                                  " must be [min, max]");
      DofSpec dof;
      dof.name = bone.name + "." + char('x' + axes[d]);
      dof.bone = b_idx;
      dof.axis = axes[d];
      const double lo = number(*pr->get(0), lim_key, ctx);
      const double hi = number(*pr->get(1), lim_key, ctx);
      const std::string what = "key '" + lim_key + "' for " + dof.name + ": [" +
                               core::detail::concat(lo) + ", " + core::detail::concat(hi) + "]";
      if (lo > hi) fail(&pair_node, ctx, what + " has min > max (a limit needs min <= max)");
      if (lo > 0 || hi < 0)
        fail(&pair_node, ctx, what + " excludes 0, the rest pose (a limit needs min <= 0 <= max)");
      const double f = degrees ? core::kRadPerDeg : 1.0;
      dof.lower = lo * f;
      dof.upper = hi * f;
      b->dofs.push_back(dof);
    }
  }
}

void ConfigReader::read_bones(const toml::table& root, HandModelBuilder* b) {
  const toml::array* bones = entries(root, "bone");
  if (!bones || bones->empty()) fail(&root, "[[bone]]", "the model needs at least one [[bone]]");
  if (int(bones->size()) > kMaxKinematicBones)
    fail(bones, "[[bone]]", "the model has " + std::to_string(bones->size()) +
                                " bones, at most " + std::to_string(kMaxKinematicBones) +
                                " are supported (kinematics.h kMaxKinematicBones)");
  std::map<std::string, int> index;
  std::set<std::string> all_names;
  for (const toml::node& n : *bones)
    if (const toml::node* nm = n.as_table()->get("name"))
      if (const auto* s = nm->as_string()) all_names.insert(s->get());

  for (size_t i = 0; i < bones->size(); ++i) {
    const toml::table& t = *bones->get(i)->as_table();
    const std::string pos = "[[bone]] #" + std::to_string(i + 1);
    BoneSpec bone;
    bone.name = string_value(*require(t, "name", pos), "name", pos);
    const std::string ctx = "[[bone]] '" + bone.name + "'";
    check_name(*t.get("name"), bone.name, ctx, false);
    if (index.count(bone.name)) fail(t.get("name"), ctx, "key 'name': duplicate bone name '" + bone.name + "'");
    check_keys(t, ctx,
               {"name", "parent", "finger", "offset", "position_H", "rest_euler",
                "rest_euler_deg", "rest_euler_order", "dofs", "limits", "limits_deg",
                "radius"});
    const int b_idx = int(i);
    if (i == 0) {
      // The root is the hand frame itself: nothing may move or place it.
      for (const char* k : {"parent", "offset", "position_H", "rest_euler", "rest_euler_deg",
                            "dofs", "limits", "limits_deg", "radius", "finger"})
        if (const toml::node* v = t.get(k))
          fail(v, ctx, std::string("key '") + k +
                           "' is not allowed on the root (the first bone is the hand frame H)");
      R_HB_.push_back(Eigen::Matrix3d::Identity());
      p_HB_.push_back(Eigen::Vector3d::Zero());
      index[bone.name] = b_idx;
      b->bones.push_back(bone);
      continue;
    }
    const toml::node* parent_node = require(t, "parent", ctx);
    const std::string parent = string_value(*parent_node, "parent", ctx);
    auto it = index.find(parent);
    if (it == index.end()) {
      if (all_names.count(parent))
        fail(parent_node, ctx, "key 'parent': bone '" + parent +
                                   "' is defined after its child (parents must come first)");
      fail(parent_node, ctx, "key 'parent': no bone named '" + parent + "'");
    }
    bone.parent = it->second;
    const BoneSpec& pb = b->bones[bone.parent];
    bone.finger = pb.finger;  // phalanges inherit their finger
    if (const toml::node* v = t.get("finger")) {
      bone.finger = string_value(*v, "finger", ctx);
      if (!kFingers.count(bone.finger))
        fail(v, ctx, "key 'finger' is '" + bone.finger +
                         "', expected one of thumb, index, middle, ring, pinky or \"\"");
    }
    const toml::node* off = t.get("offset");
    const toml::node* posH = t.get("position_H");
    if (off && posH) fail(posH, ctx, "keys 'offset' and 'position_H' are exclusive (give one)");
    if (!off && !posH) fail(&t, ctx, "missing required key 'offset' (or 'position_H')");
    const Eigen::Matrix3d& R_HP = R_HB_[bone.parent];
    const Eigen::Vector3d& p_HP = p_HB_[bone.parent];
    bone.offset_P = off ? vec3(*off, "offset", ctx)
                        : Eigen::Vector3d(R_HP.transpose() * (vec3(*posH, "position_H", ctx) - p_HP));
    bone.R_PB_rest = rotation(t, "rest_euler", ctx);
    if (const toml::node* v = t.get("radius")) {
      bone.radius = number(*v, "radius", ctx);
      if (bone.radius < 0) fail(v, ctx, "key 'radius' must be >= 0 (metres)");
    }

    bone.first_dof = int(b->dofs.size());
    const std::vector<int> axes = read_dof_axes(t, ctx);
    read_dof_limits(t, ctx, bone, b_idx, axes, b);
    bone.num_dofs = int(axes.size());
    // Evaluated before push_back: R_HP and p_HP refer into the vectors being grown.
    const Eigen::Matrix3d R_HB = R_HP * bone.R_PB_rest.toRotationMatrix();
    const Eigen::Vector3d p_HB = p_HP + R_HP * bone.offset_P;
    R_HB_.push_back(R_HB);
    p_HB_.push_back(p_HB);
    index[bone.name] = b_idx;
    b->bones.push_back(bone);
  }
}

void ConfigReader::read_markers(const toml::table& root, HandModelBuilder* b) const {
  const toml::array* markers = entries(root, "marker");
  if (!markers) return;
  std::set<std::string> seen;
  for (size_t i = 0; i < markers->size(); ++i) {
    const toml::table& t = *markers->get(i)->as_table();
    const std::string pos = "[[marker]] #" + std::to_string(i + 1);
    MarkerSpec m;
    m.name = string_value(*require(t, "name", pos), "name", pos);
    const std::string ctx = "[[marker]] '" + m.name + "'";
    check_name(*t.get("name"), m.name, ctx, true);
    if (!seen.insert(m.name).second)
      fail(t.get("name"), ctx, "key 'name': duplicate marker name '" + m.name + "'");
    check_keys(t, ctx, {"name", "bone", "position", "position_H", "alignment"});
    const toml::node* bn = require(t, "bone", ctx);
    const std::string bone = string_value(*bn, "bone", ctx);
    for (int k = 0; k < int(b->bones.size()); ++k)
      if (b->bones[k].name == bone) m.bone = k;
    if (m.bone < 0) fail(bn, ctx, "key 'bone': no bone named '" + bone + "'");
    const toml::node* p = t.get("position");
    const toml::node* pH = t.get("position_H");
    if (p && pH) fail(pH, ctx, "keys 'position' and 'position_H' are exclusive (give one)");
    if (!p && !pH) fail(&t, ctx, "missing required key 'position' (or 'position_H')");
    m.p_BM = p ? vec3(*p, "position", ctx)
               : Eigen::Vector3d(R_HB_[m.bone].transpose() *
                                 (vec3(*pH, "position_H", ctx) - p_HB_[m.bone]));
    if (const toml::node* a = t.get("alignment")) {
      m.alignment = bool_value(*a, "alignment", ctx);
      if (m.alignment && m.bone != 0)
        fail(a, ctx, "key 'alignment': alignment markers must ride on the root bone '" +
                         b->bones[0].name + "' (they define the rigid hand frame)");
    }
    b->markers.push_back(m);
  }
  int n_align = 0;
  for (const MarkerSpec& m : b->markers) n_align += m.alignment;
  if (n_align > 0 && n_align < 3)
    fail(markers, "[[marker]]", "key 'alignment': " + std::to_string(n_align) +
                                    " alignment markers, a rigid alignment needs at least 3");
}

void ConfigReader::read_sensors(const toml::table& root, HandModelBuilder* b) const {
  const toml::array* sensors = entries(root, "sensor");
  if (!sensors) return;
  std::set<std::string> seen;
  for (size_t i = 0; i < sensors->size(); ++i) {
    const toml::table& t = *sensors->get(i)->as_table();
    const std::string pos = "[[sensor]] #" + std::to_string(i + 1);
    SensorSpec s;
    s.name = string_value(*require(t, "name", pos), "name", pos);
    const std::string ctx = "[[sensor]] '" + s.name + "'";
    check_name(*t.get("name"), s.name, ctx, true);
    if (!seen.insert(s.name).second)
      fail(t.get("name"), ctx, "key 'name': duplicate sensor name '" + s.name + "'");
    check_keys(t, ctx, {"name", "bone", "mount_euler", "mount_euler_deg", "mount_euler_order"});
    const toml::node* bn = require(t, "bone", ctx);
    const std::string bone = string_value(*bn, "bone", ctx);
    for (int k = 0; k < int(b->bones.size()); ++k)
      if (b->bones[k].name == bone) s.bone = k;
    if (s.bone < 0) fail(bn, ctx, "key 'bone': no bone named '" + bone + "'");
    s.R_BS = rotation(t, "mount_euler", ctx);
    b->sensors.push_back(s);
  }
}

HandModel ConfigReader::read(const std::string& text) {
  toml::table root;
  try {
    root = toml::parse(text, source_);
  } catch (const toml::parse_error& e) {
    throw core::InputError(source_ + ":" + std::to_string(e.source().begin.line),
                     std::string("TOML syntax error: ") + std::string(e.description()));
  }
  check_keys(root, "top level", {"model", "shape", "bone", "marker", "sensor"});
  HandModelBuilder b;
  b.config_text = text;
  read_model(root, &b);
  read_shape(root, &b);
  read_bones(root, &b);
  read_markers(root, &b);
  read_sensors(root, &b);
  if (b.markers.empty()) fail(&root, "[[marker]]", "the model needs at least one [[marker]]");
  return b.build();
}

}  // namespace

HandModel HandModel::parse(const std::string& toml_text, const std::string& source) {
  return ConfigReader(source).read(toml_text);
}

HandModel HandModel::load(const std::string& path) {
  return parse(core::read_text_file(path), path);
}

}  // namespace fingertrack::hand
